"""The cost law and the estimator: the fit, the step count, the error band, and
`runup bench accuracy --quick` end to end. No timing assertions: the figures are measured by
benchmarks/accuracy.py and benchmarks/estimator_check.py (docs/accuracy.md)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from engine.scene import load_scene
from engine.timestep import nominal_dt
from service.cost_model import CostModel, CostRow, error_band, fit, load_model
from service.estimates import estimate, expected_steps
from tests.service.harness import REPO

TRUE = CostModel(exponent=1.3, coefficients={
    "2": {"run": 0.4, "particle": 2e-5, "amg_setup": 3e-4, "step": 3e-3, "particle_step": 2e-6,
          "amg": 1e-6, "flow": 1e-7, "flow_amg": 2e-6, "effect:viscosity": 3e-7},
    "3": {"run": 1.5, "particle": 6e-5, "amg_setup": 5e-4, "step": 8e-3, "particle_step": 9e-6,
          "amg": 3e-6, "flow": 4e-7, "flow_amg": 5e-6, "effect:viscosity": 1e-6},
})


def _synthetic_rows(noise: float, seed: int = 1) -> list[CostRow]:
    rng = np.random.default_rng(seed)
    rows = []
    for dim in (2, 3):
        for n in (60, 400, 3000, 20000, 90000):
            for steps in (40, 300, 1500):
                for flowing, effects in ((False, ()), (True, ("viscosity",)), (False,
                                         ("viscosity",)), (True, ())):
                    amg = n >= 5000
                    wall = TRUE.predict(dim, n, steps, flowing=flowing, effects=effects, amg=amg)
                    wall *= math.exp(rng.normal(0, noise)) if noise else 1.0
                    rows.append(CostRow(dim, n, steps, wall, flowing, effects, amg))
    return rows


def test_fit_recovers_known_coefficients() -> None:
    model = fit(_synthetic_rows(noise=0.0))
    assert model.exponent == pytest.approx(1.3, abs=1e-9)
    for dim, coefs in TRUE.coefficients.items():
        for name, value in coefs.items():
            assert model.coefficients[dim][name] == pytest.approx(value, rel=1e-6), (dim, name)
    assert model.fit["predicted_over_measured"]["max"] == pytest.approx(1.0, abs=1e-9)


def test_fit_with_noise_stays_close() -> None:
    # 5 % log-normal scatter on every run, as on the shared VM: the exponent is then loosely
    # determined, but the predictions inside the data's range stay within 15 %.
    model = fit(_synthetic_rows(noise=0.05))
    for dim in (2, 3):
        for n, amg in ((3000, False), (20000, True)):
            for flowing in (False, True):
                want = TRUE.predict(dim, n, 300, flowing=flowing, amg=amg)
                got = model.predict(dim, n, 300, flowing=flowing, amg=amg)
                assert got == pytest.approx(want, rel=0.15), (dim, n, flowing)


def test_error_band_interpolates_in_log_log() -> None:
    band = {"case": "dam_break_2d", "metric": "front_rms", "resolution_label": "a / dx",
            "depth_per_resolution": 2.0, "points": [[5, 0.28], [10, 0.128], [20, 0.049]]}
    at10 = error_band(band, depth_cells=20.0)  # depth 2a: a/dx = 10
    assert at10["resolution"] == 10 and at10["value"] == pytest.approx(0.128)
    mid = error_band(band, depth_cells=2 * math.sqrt(200))  # a/dx = sqrt(10 * 20)
    assert mid["value"] == pytest.approx(math.sqrt(0.128 * 0.049))
    assert (mid["low"], mid["high"]) == (0.049, 0.128) and not mid["extrapolated"]
    fine = error_band(band, depth_cells=80.0)  # a/dx = 40: beyond the ladder
    assert fine["extrapolated"] and fine["value"] < 0.049 and fine["high"] == 0.049


def _dam(dx: float, **extra: object) -> dict:
    return {"version": 1, "dimensions": 2, "domain": {"min": [0, 0], "max": [0.3429, 0.17145]},
            "fluid": {"boxes": [{"min": [0, 0], "max": [0.05715, 0.1143]}]}, "dx": dx,
            "duration": 0.25, "time_step": {"cfl": 0.25, "max": 0.001}, "alpha": 0.0,
            "effects": {"viscosity": {"model": "laminar", "nu": 1e-6}}, **extra}


def test_estimate_returns_the_error_band_of_the_repo_model() -> None:
    model = load_model()  # service/cost_model.json, written by benchmarks/accuracy.py
    coarse = estimate(load_scene(_dam(0.05715 / 8)), model)
    fine = estimate(load_scene(_dam(0.05715 / 16)), model)
    for est in (coarse, fine):
        band = est.error_band
        assert band is not None and band["case"].startswith("dam_break")
        assert band["metric"] == "front_rms" and band["low"] <= band["value"] <= band["high"]
        assert est.flowing and est.wall_seconds > 0 and est.steps > 0
    assert coarse.error_band["resolution"] == pytest.approx(8.0)
    assert fine.error_band["value"] < coarse.error_band["value"]  # the ladder converges
    # Halving dx: at most twice the steps (the CFL bound halves, the force bound falls by
    # sqrt 2, the cap stays), more particles in a step, so more than the steps' ratio of time.
    assert coarse.steps < fine.steps <= 2 * coarse.steps + 1
    assert fine.active_particles > 2 * coarse.active_particles
    assert fine.wall_seconds > coarse.wall_seconds * fine.steps / coarse.steps
    still = {**_dam(0.005), "fluid": {"boxes": [{"min": [0, 0], "max": [0.3429, 0.1]}]}}
    band = estimate(load_scene(still), model).error_band
    assert band is not None and band["case"].startswith("still_tank")


def test_still_water_steps_follow_the_engine_time_step() -> None:
    scene = load_scene({**_dam(0.004), "fluid": {"boxes": [{"min": [0, 0],
                                                            "max": [0.3429, 0.1]}]}})
    assert expected_steps(scene, 0.0) == pytest.approx(scene.duration / nominal_dt(scene))
    # Moving water: the CFL bound at u_max takes over once the water is up to speed.
    dam = load_scene(_dam(0.002))
    u = 2.0
    n = expected_steps(dam, u)
    assert n < dam.duration * u / (0.25 * dam.h)  # below "at u_max all the time"
    assert n > 0.5 * dam.duration * u / (0.25 * dam.h)


def test_terrain_estimate_counts_what_the_first_step_holds(tmp_path: Path) -> None:
    # The demo terrain (small): the estimate's particles and particles in a step are the
    # engine's own, not the share estimate (which counted walls under the tank floor and
    # twice Monai's active set: 66,698 against 33,938 at dx 0.05 m).
    from engine.particles import build_particles
    from engine.simulation import Simulation, State
    from engine.terrain.demo import write_demo

    scene = load_scene(json.loads(write_demo(tmp_path, "small").read_text()))
    est = estimate(scene, load_model())
    particles = build_particles(scene)
    sim = Simulation(scene, State.at_rest(particles), alpha=0.0, particles=particles)
    assert est.particles == len(particles.kind)
    assert est.active_particles == sim.n_active


def test_wave_inflow_steps_at_the_speed_of_its_water_not_its_celerity(tmp_path: Path) -> None:
    # A 4 mm trough drawn through an inflow side: the water moves at 3.4 cm/s and the run
    # steps at the force bound. The estimate used the long-wave celerity (1.15 m/s) and
    # predicted 2.35x Monai's steps at dx 0.025 m.
    import engine

    scene = load_scene({
        "dimensions": 2, "domain": {"min": [0, 0], "max": [1.0, 0.3]},
        "fluid": {"boxes": [{"min": [0, 0], "max": [1.0, 0.135]}]}, "still_water_level": 0.135,
        "dx": 0.025, "duration": 1.5, "alpha": 0.0, "time_step": {"cfl": 0.25},
        "effects": {"inflow": {"side": "-x", "series": [[0, 0], [0.3, -0.004], [10, -0.004]]}},
        "outputs": {"frames": [], "images": False}})
    est = estimate(scene, load_model())
    trough_speed = 2 * (math.sqrt(9.81 * 0.135) - math.sqrt(9.81 * 0.131))  # long-wave theory
    assert est.flow_speed == pytest.approx(trough_speed, rel=1e-6)
    measured = engine.run(scene, tmp_path).report["steps"]
    assert est.steps == pytest.approx(measured, rel=0.1)


def test_cli_bench_accuracy_quick_writes_valid_json(tmp_path: Path) -> None:
    out = tmp_path / "acc"
    proc = subprocess.run([sys.executable, "-m", "service", "bench", "accuracy", "--quick",
                           "--out", str(out)], cwd=REPO, capture_output=True, text=True,
                          timeout=570)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    data = json.loads((out / "accuracy.json").read_text())
    assert data["quick"] is True and data["records"]
    cases = {r["case"] for r in data["records"]}
    assert {"still_tank_2d", "dam_break_2d"} <= cases
    for rec in data["records"]:
        assert rec["status"] in ("measured", "failed", "extrapolated")
        if rec["status"] == "measured":
            assert rec["timing"]["wall_s"] > 0 and rec["timing"]["steps"] > 0
            assert all(math.isfinite(v) for v in rec["errors"].values())
    model = CostModel.from_json(json.loads((out / "cost_model.json").read_text()))
    assert "2" in model.coefficients and model.error_bands["dam_break_2d"]["points"]
    assert (out / "accuracy.md").read_text().startswith("| case |")
    assert (out / "images" / "accuracy_dam_break_2d.png").stat().st_size > 1000
