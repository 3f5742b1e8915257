"""The accuracy ladder: each case at a ladder of settings, its error and its wall time.

A rung is one case at one setting (dx, PPE tolerance, alpha, h/dx, an effect on or off). For
each rung the error comes from the case's own measure (engine.validation.cases) and the wall
time from `report.json`'s `wall_s` of `engine.run` on the same scene (frames off, images off),
the median of `repeats` runs, interleaved across rungs (round 1 of every rung, then round 2...)
so that load from other work spreads over all rungs. Run `warm_up()` first: it takes the
Numba compile (or cache load) out of every timed run. A rung whose first timed run takes more
than `budget_s` is not repeated. Rungs marked `extrapolate` are not run here (too big for the
machine); service.accuracy predicts them with the fitted cost law. Rungs marked `cost_only`
(ladder "cost": bigger scenes for a few dozen steps) are timed but not measured for error.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

from engine.errors import SimulationError
from engine.scene import Scene
from engine.validation.cases import CASES, Case

BASE_2D_DAM = {"alpha": 0.0, "h_over_dx": 1.0, "rtol": 1e-6}


@dataclass(frozen=True)
class Rung:
    case: str
    ladder: str  # "dx", "rtol", "alpha", "h_over_dx", "viscosity", "cost"
    resolution: int  # the case's resolution number (cells across the depth, a / dx)
    params: dict = field(default_factory=dict)  # more keyword arguments of the case's scene()
    extrapolate: bool = False
    cost_only: bool = False  # timed only (short runs of big scenes for the cost law)

    @property
    def label(self) -> str:
        res = f"{CASES[self.case].resolution_label} = {self.resolution}"
        extra = ", ".join(f"{k} = {v}" for k, v in self.params.items()
                          if k != "duration" or self.cost_only)
        return f"{res}, {extra}" if extra else res

    def scene(self) -> Scene:
        return CASES[self.case].scene(self.resolution, **self.params)


def _settings(case: str, res: int, ladders: dict[str, list]) -> list[Rung]:
    rungs = []
    for key, values in ladders.items():
        rungs += [Rung(case, key, res, {key: v}) for v in values]
    return rungs


def full_ladder() -> list[Rung]:
    """About 10 minutes on the 2-core VM when idle (602 s at 5e694e7; 20-25 min when shared)."""
    rungs = [Rung("still_tank_2d", "dx", c) for c in (10, 20, 40, 80)]
    rungs += _settings("still_tank_2d", 20, {"rtol": [1e-3, 1e-4], "alpha": [0.1, 0.5],
                                             "h_over_dx": [1.2], "viscosity": [True]})
    rungs += [Rung("still_tank_3d", "dx", c) for c in (10, 14)]
    rungs += _settings("still_tank_3d", 10, {"viscosity": [True]})
    rungs += [Rung("dam_break_2d", "dx", r) for r in (5, 10, 20, 40)]
    rungs += _settings("dam_break_2d", 20, {"rtol": [1e-3, 1e-4], "alpha": [0.1, 0.5, "auto"],
                                            "h_over_dx": [1.2]})
    rungs += _settings("dam_break_2d", 40, {"h_over_dx": [1.2]})
    rungs += [Rung("dam_break_3d", "dx", r) for r in (6, 8, 10, 12)]
    rungs += [Rung("dam_break_3d", "dx", r, extrapolate=True) for r in (20, 40, 80)]
    # Not extrapolated: the estimator spreads the water over the whole dry beach (6,182 in a
    # step and 36.8 s predicted at depth/dx = 10; measured 2,043 and 11.4 s; docs/accuracy.md).
    rungs += [Rung("solitary_beach_2d", "dx", r) for r in (10, 20)]
    # Bigger scenes, a few dozen steps each, for the cost law only (no error measured).
    rungs += [Rung("still_tank_2d", "cost", 160, {"duration": 0.1}, cost_only=True),
              Rung("still_tank_3d", "cost", 24, {"duration": 0.06}, cost_only=True),
              Rung("dam_break_2d", "cost", 80, {"duration": 0.03}, cost_only=True),
              Rung("dam_break_3d", "cost", 16, {"duration": 0.04}, cost_only=True)]
    return rungs


def quick_ladder() -> list[Rung]:
    """Seconds: two rungs of each 2-D case, short runs (a smoke test, not a measurement)."""
    rungs = [Rung("still_tank_2d", "dx", c, {"duration": 0.02}) for c in (6, 8)]
    rungs += [Rung("dam_break_2d", "dx", r, {"duration": 0.03}) for r in (4, 5)]
    rungs += [Rung("dam_break_2d", "dx", 8, {"duration": 0.03}, extrapolate=True)]
    return rungs


def warm_up() -> float:
    """Tiny 2-D and 3-D runs, with and without viscosity: Numba compiles or loads its cache
    here."""
    import engine

    tic = time.perf_counter()
    for dim, viscosity in ((2, False), (2, True), (3, False), (3, True)):
        sc = CASES[f"still_tank_{dim}d"].scene(4, duration=0.004, viscosity=viscosity)
        with tempfile.TemporaryDirectory(prefix="runup-warm-") as out:
            engine.run(sc, out)
    return time.perf_counter() - tic


def timed_run(scene: Scene) -> dict:
    """engine.run with frames and images off; what report.json says it cost."""
    import engine

    data = scene.model_dump(mode="json")
    data["outputs"] = {"frames": [], "images": False}
    out = Path(tempfile.mkdtemp(prefix="runup-acc-"))
    tic = time.perf_counter()
    try:
        result = engine.run(data, out)
    except SimulationError as exc:
        shutil.rmtree(out, ignore_errors=True)
        return {"completed": False, "failure": str(exc), "elapsed_s": time.perf_counter() - tic}
    rep = result.report
    with h5py.File(result.files["result.h5"], "r") as f:
        active = np.asarray(f["diagnostics/n_active"])
        iterations = np.asarray(f["diagnostics/ppe_iterations"])
    shutil.rmtree(out, ignore_errors=True)
    return {
        "completed": True, "wall_s": rep["wall_s"], "compile_s": rep["compile_s"],
        "steps": rep["steps"], "particles": rep["particles"],
        "active_mean": float(active.mean()) if active.size else 0.0,
        "active_max": int(active.max()) if active.size else 0,
        "ppe_iterations_median": float(np.median(iterations)) if iterations.size else 0.0,
        "phases_s": rep["phases_s"], "effects": sorted(rep["effects"]),
        "dt_median": rep["dt"].get("median"), "max_speed": rep["max_speed"],
        "alpha": rep["alpha"]["value"], "rollbacks": rep["watchdog"]["rollbacks"],
    }


def _median_record(runs: list[dict]) -> dict:
    done = [r for r in runs if r["completed"]]
    if not done:
        return {"completed": False, "failure": runs[0]["failure"],
                "elapsed_s": runs[0]["elapsed_s"], "n_runs": len(runs)}
    walls = sorted(r["wall_s"] for r in done)
    mid = min(done, key=lambda r: abs(r["wall_s"] - float(np.median(walls))))
    rec = dict(mid)
    rec.update(wall_s=float(np.median(walls)), wall_s_runs=[r["wall_s"] for r in done],
               n_runs=len(done))
    return rec


def run_ladder(rungs: list[Rung], validation_dir: Path, *, repeats: int = 3,
               budget_s: float = 120.0, log: Callable[[str], None] = print) -> list[dict]:
    """Run every rung not marked `extrapolate`: the error once, the wall time `repeats`
    times. Returns one record per rung (extrapolated ones carry only their scene's data)."""
    cache = tempfile.mkdtemp(prefix="runup-alpha-")
    old_cache = os.environ.get("RUNUP_CACHE_DIR")
    os.environ["RUNUP_CACHE_DIR"] = cache  # alpha = "auto" calibrates afresh, once
    try:
        return _run(rungs, validation_dir, repeats, budget_s, log)
    finally:
        if old_cache is None:
            os.environ.pop("RUNUP_CACHE_DIR", None)
        else:
            os.environ["RUNUP_CACHE_DIR"] = old_cache
        shutil.rmtree(cache, ignore_errors=True)


def _run(rungs: list[Rung], validation_dir: Path, repeats: int, budget_s: float,
         log: Callable[[str], None]) -> list[dict]:
    records = []
    for rung in rungs:
        case: Case = CASES[rung.case]
        sc = rung.scene()
        rec = {"case": rung.case, "ladder": rung.ladder, "label": rung.label,
               "resolution": rung.resolution, "params": rung.params,
               "dimensions": case.dimensions, "dx": sc.dx, "h_over_dx": sc.h_over_dx,
               "alpha_setting": sc.alpha, "rtol": sc.solver.rtol, "duration": sc.duration,
               "scene": sc.model_dump(mode="json"),
               "status": "extrapolated" if rung.extrapolate else "measured"}
        if rung.cost_only:
            rec["errors"] = {}
        elif not rung.extrapolate:
            tic = time.perf_counter()
            rec["error_run"] = case.measure(sc, validation_dir)
            rec["errors"] = rec["error_run"].pop("errors")
            log(f"{rung.label:<44} error {rec['errors'].get(case.metric, math.nan):.4g} "
                f"({time.perf_counter() - tic:.1f} s)")
        records.append(rec)
    runs: list[list[dict]] = [[] for _ in rungs]
    for round_ in range(repeats):
        for rung, done in zip(rungs, runs, strict=True):
            if rung.extrapolate or (done and (not done[0]["completed"]
                                              or done[0]["wall_s"] > budget_s)):
                continue
            done.append(timed_run(rung.scene()))
            last = done[-1]
            what = (f"{last['wall_s']:.2f} s, {last['steps']} steps" if last["completed"]
                    else f"failed after {last['elapsed_s']:.1f} s: {last['failure']}")
            log(f"round {round_ + 1}: {rung.label:<44} {what}")
    for rec, done in zip(records, runs, strict=True):
        if done:
            rec["timing"] = _median_record(done)
            if not rec["timing"]["completed"]:
                rec["status"] = "failed"
        if rec.get("error_run") and not rec["error_run"]["completed"]:
            rec["status"] = "failed"
    return records
