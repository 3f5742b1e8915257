"""Monai Valley (1:400 laboratory model of the 1993 Okushiri tsunami run-up) as a ready scene.

The bathymetry file holds still-water DEPTH, positive down, on a 393 x 244 grid at 0.014 m
(x the slow index). Elevation = -depth, with the still-water level at z = 0. The file is read
from the shared validation data beside the checkout (../shared/validation/monai_valley/), or
from $RUNUP_VALIDATION_DIR.

The scene is still water for now: the input wave (MonaiValley_InputWave.txt, imposed at x = 0)
comes with the inflow effect; the validation issue compares gauges and run-up.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from engine.errors import TerrainError
from engine.terrain.delaunay import build_surface, write_stl
from engine.terrain.grid import Grid, write_sidecar

BATHYMETRY = "MonaiValley_Bathymetry.txt"
SHAPE = (393, 244)
CELL = 0.014
DEFAULT_DX = 0.025


def validation_dir() -> Path:
    """$RUNUP_VALIDATION_DIR, else ../shared/validation beside the checkout (as in CI)."""
    env = os.environ.get("RUNUP_VALIDATION_DIR")
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[2].parent / "shared" / "validation"


def bathymetry_path() -> Path:
    return validation_dir() / "monai_valley" / BATHYMETRY


def read_monai_grid(path: str | Path | None = None) -> Grid:
    """The Monai bathymetry as a Grid of ELEVATION (m, lab scale; = -depth)."""
    p = Path(path) if path is not None else bathymetry_path()
    if not p.is_file():
        raise TerrainError(
            f"Monai Valley bathymetry not found at {p}; set RUNUP_VALIDATION_DIR to the folder "
            "that holds monai_valley/"
        )
    data = np.loadtxt(p, skiprows=1)
    if data.shape != (SHAPE[0] * SHAPE[1], 3):
        raise TerrainError(
            f"{p.name}: expected {SHAPE[0]} x {SHAPE[1]} x y z rows, got {data.shape}"
        )
    x = data[:, 0].reshape(SHAPE)
    y = data[:, 1].reshape(SHAPE)
    if not (
        np.allclose(x[:, 0], np.arange(SHAPE[0]) * CELL)
        and np.allclose(y[0], np.arange(SHAPE[1]) * CELL)
    ):
        raise TerrainError(f"{p.name}: not the expected 0.014 m grid with x as the slow index")
    return Grid(0.0, 0.0, CELL, -data[:, 2].reshape(SHAPE))


def monai_domain(dx: float) -> dict[str, Any]:
    """Inside the bathymetry's footprint, whole cells of dx on every axis (so the lattice and
    the engine's box walls fit exactly); bottom below the deepest point, top above the land
    and open (the basin has no lid: a closed one put 22k wall particles 4 dx above the water
    at dx 0.05 m, within the active reach)."""
    nx = math.floor(CELL * (SHAPE[0] - 1) / dx + 1e-9)
    ny = math.floor(CELL * (SHAPE[1] - 1) / dx + 1e-9)
    z0 = -dx * math.ceil(0.13535 / dx - 1e-9)
    nz = math.ceil((0.15 - z0) / dx - 1e-9)
    r = lambda v: round(v, 10)  # noqa: E731 - keep 0.15, not 0.15000000000000002, in JSON
    return {"min": [0.0, 0.0, r(z0)], "max": [r(nx * dx), r(ny * dx), r(z0 + nz * dx)],
            "open_sides": ["+z"]}


def monai_scene_dict(dx: float, stl_ref: str) -> dict[str, Any]:
    return {
        "version": 1,
        "name": (
            "Monai Valley 1:400 (Okushiri 1993 benchmark), still water at z = 0; the input "
            "wave comes with the inflow effect"
        ),
        "dimensions": 3,
        "domain": monai_domain(dx),
        "terrain": {"stl": stl_ref},
        "still_water_level": 0.0,
        "dx": dx,
        "duration": 2.0,
        "time_step": {"cfl": 0.25},
        "outputs": {"frames": [0.0, 1.0, 2.0]},
    }


def write_monai(
    out_dir: str | Path,
    dx: float = DEFAULT_DX,
    cell: float | None = None,
    *,
    relative_to: str | Path | None = None,
    bathymetry: str | Path | None = None,
) -> Path:
    """Grid -> STL (out_dir/monai_valley/terrain.stl) -> scene JSON (out_dir/monai_valley.json).

    cell: terrain grid cell (default: the file's 0.014 m, or about dx/2 when that is coarser;
    finer than the lattice buys nothing). Returns the scene path.
    """
    grid = read_monai_grid(bathymetry)
    if cell is None:
        cell = CELL * max(1, math.floor(dx / 2 / CELL + 1e-9))
    mesh, meta = build_surface(None, grid, cell=cell)
    out = Path(out_dir)
    stl = write_stl(mesh, out / "monai_valley" / "terrain.stl")
    meta["source"] = str(bathymetry or bathymetry_path())
    meta["note"] = "elevation = -depth of MonaiValley_Bathymetry.txt; still water at z = 0"
    write_sidecar(stl, meta)
    if relative_to is not None:
        ref = str(stl.resolve().relative_to(Path(relative_to).resolve()))
    else:
        ref = str(stl.resolve())
    scene_path = out / "monai_valley.json"
    scene_path.write_text(json.dumps(monai_scene_dict(dx, ref), indent=2) + "\n")
    return scene_path
