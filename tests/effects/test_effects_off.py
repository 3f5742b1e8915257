"""An effect that is off costs nothing: not built, not imported, no phase, same results."""

from __future__ import annotations

import json
import subprocess
import sys

import h5py
import numpy as np

from engine.effects import build_effects
from engine.runner import run
from engine.scene import load_scene
from tests.engine.conftest import tank

CORE_PHASES = {"neighbours", "sums", "ppe_assembly", "ppe_solve", "shifting", "update", "output"}
EFFECT_MODULES = ("viscosity", "wall_friction", "inflow", "outflow", "levee_failure", "gauges",
                  "loads")


def _frames(path) -> list[dict[str, np.ndarray]]:
    with h5py.File(path) as f:
        return [{k: g[k][:] for k in g} for _, g in sorted(f["frames"].items())]


def test_a_scene_without_effects_builds_none_and_reports_only_core_phases(tmp_path):
    scene = tank(2, duration=0.05)
    assert build_effects(load_scene(scene)) == []
    report = run(scene, tmp_path).report
    assert set(report["phases_s"]) <= CORE_PHASES
    assert report["effects"] == {}


def test_effect_modules_are_not_even_imported_when_off(tmp_path):
    code = (
        "import json, sys\n"
        "from engine.runner import run\n"
        f"run(json.loads({json.dumps(json.dumps(tank(2, duration=0.02)))}), {str(tmp_path)!r})\n"
        f"print(json.dumps([m for m in {EFFECT_MODULES!r} if 'engine.effects.' + m in "
        "sys.modules]))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert json.loads(out.stdout.strip().splitlines()[-1]) == []


def test_off_equals_never_named(tmp_path):
    # The same scene three ways: no "effects" key, an empty one, viscosity null.
    plain = tank(2, duration=0.05)
    frames = []
    for k, effects in enumerate((None, {}, {"viscosity": None})):
        scene = dict(plain)
        if effects is not None:
            scene["effects"] = effects
        frames.append(_frames(run(scene, tmp_path / str(k)).files["result.h5"]))
    for other in frames[1:]:
        assert len(other) == len(frames[0])
        for a, b in zip(frames[0], other, strict=True):
            assert a.keys() == b.keys()
            assert all(np.array_equal(a[key], b[key]) for key in a)


def test_an_enabled_effect_reports_its_phase_and_share(tmp_path):
    scene = tank(2, duration=0.05, effects={"viscosity": {"nu": 1e-6}})
    report = run(scene, tmp_path).report
    assert set(report["phases_s"]) - CORE_PHASES == {"viscosity"}
    share = report["effects"]["viscosity"]["share"]
    assert 0 < share < 1
    assert share == report["phases_s"]["viscosity"] / sum(report["phases_s"].values())
