"""Still water over the small demo terrain (Taro-like valley with the X levee) and over a crop of
Monai Valley stays still: after the run no fluid particle is below the terrain, none got through
the levee, the surface stays at the still-water level. A few thousand fluid particles; 2 s
simulated over each (5-35 s of wall time each with a warm Numba cache,
depending on the machine's load; most of it the solver: marked slow).

"Below the terrain" allows 5 % of dx: a lattice particle may start just above the STL surface
(the model rounds each column to the nearest cell), while the SPH wall it rests on, the wall
particles' half-spacing envelope, lies up to dx/2 lower; settling by a fraction of a percent of
dx then crosses the STL surface without any leak. A leak would be a particle a spacing or more
into the ground."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest

import engine
from engine.scene import load_scene
from engine.terrain.demo import write_demo
from engine.terrain.model import build_terrain_model


def _last_frame(h5: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    with h5py.File(h5, "r") as f:
        frames = f["frames"]
        key = sorted(frames.keys(), key=lambda k: int(k) if k.isdigit() else k)[-1]
        g = frames[key]
        return g["position"][()], g["velocity"][()], g["kind"][()]


BELOW_TOL = 0.05  # of dx, see the module docstring


@pytest.mark.slow
def test_still_water_over_demo_terrain(tmp_path: Path) -> None:
    data = json.loads(write_demo(tmp_path, "small").read_text())
    # 2 s, as the issue asks (measured: speeds 0.06 m/s, no rollback, no particle below the
    # ground; before the last two steps to an output were evened out it failed at 2 s).
    data["duration"] = 2.0
    data["outputs"] = {"frames": [0.0, 2.0], "images": False}
    scene = load_scene(data)
    model = build_terrain_model(scene)
    result = engine.run(scene, tmp_path / "out")
    assert result.report["watchdog"]["rollbacks"] == 0
    pos, vel, kind = _last_frame(result.files["result.h5"])
    fluid = pos[kind == 0]
    u = vel[kind == 0]
    assert len(fluid) == len(model.fluid)
    ground = model.height_at(fluid[:, 0], fluid[:, 1])
    assert np.all(fluid[:, 2] > ground - BELOW_TOL * scene.dx), "fluid went below the terrain"
    levee_x = min(p[:, 0].min() for p in model.structure_walls.values())
    assert fluid[:, 0].max() < levee_x, "fluid got through (or onto) the levee"
    # Still: no particle rises more than a particle spacing, speeds stay small.
    assert fluid[:, 2].max() < scene.still_water_level + scene.dx
    assert np.abs(u).max() < 0.1 * np.sqrt(9.81 * 20.0)


@pytest.mark.slow
def test_still_water_over_monai(tmp_path: Path) -> None:
    from engine.terrain import monai

    if not monai.bathymetry_path().is_file():
        pytest.skip("shared validation data not beside the checkout")
    data = json.loads(monai.write_monai(tmp_path, dx=0.05, cell=0.056).read_text())
    # The shore and the valley only (a few thousand particles); box walls close the crop.
    data["domain"]["min"][:2] = [1.5, 0.8]
    data["domain"]["max"][:2] = [5.4, 2.6]
    # 2 s, as the issue asks. Measured: 0.0086 m/s (bound 0.115), no particle below the
    # ground, no rollback; before the walls above the water were dry (engine.walls) it held
    # only 1 s (at 2 s 0.28 m/s, a particle 0.22 dx below the ground).
    data["duration"] = 2.0
    data["outputs"] = {"frames": [0.0, 2.0], "images": False}
    scene = load_scene(data)
    model = build_terrain_model(scene)
    result = engine.run(scene, tmp_path / "out")
    pos, vel, kind = _last_frame(result.files["result.h5"])
    fluid = pos[kind == 0]
    assert len(fluid) == len(model.fluid)
    ground = model.height_at(fluid[:, 0], fluid[:, 1])
    assert np.all(fluid[:, 2] > ground - BELOW_TOL * scene.dx), "fluid went below the terrain"
    assert fluid[:, 2].max() < scene.still_water_level + scene.dx
    assert np.abs(vel[kind == 0]).max() < 0.1 * np.sqrt(9.81 * 0.135)
