"""Small synthetic result.h5 files written to the issue-2 contract, so the output modules can be
tested without running the solver."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest

DX = 0.05


def _lattice(lo: list[float], hi: list[float], dx: float) -> np.ndarray:
    axes = [np.arange(a + dx / 2, b, dx) for a, b in zip(lo, hi, strict=True)]
    return np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)


def write_result(path: Path, dim: int, n_frames: int = 2, inundation: bool = False) -> Path:
    """A dam-break-like tank: fluid block at the left, a floor and a left wall of wall
    particles, a small structure block (kind 2). Frames shift the water to the right."""
    if dim == 3:
        lo, hi = [0.0, 0.0, 0.0], [2.0, 0.5, 0.6]
        fluid0 = _lattice([0.0, 0.0, 0.0], [0.6, 0.5, 0.4], DX)
        floor = _lattice([0.0, 0.0, -3 * DX], [2.0, 0.5, 0.0], DX)
        struct = _lattice([1.5, 0.2, 0.0], [1.6, 0.3, 0.1], DX)
    else:
        lo, hi = [0.0, 0.0], [2.0, 0.6]
        fluid0 = _lattice([0.0, 0.0], [0.6, 0.4], DX)
        floor = _lattice([0.0, -3 * DX], [2.0, 0.0], DX)
        struct = _lattice([1.5, 0.0], [1.6, 0.1], DX)
    scene = {
        "version": 1,
        "name": f"synthetic-{dim}d",
        "dimensions": dim,
        "domain": {"min": lo, "max": hi},
        "fluid": {"boxes": [{"min": lo, "max": [0.6] + hi[1:-1] + [0.4]}]},
        "dx": DX,
        "duration": 1.0,
        "outputs": {"frames": [0.5 * k for k in range(n_frames)], "images": True},
    }
    with h5py.File(path, "w") as f:
        f.attrs["scene"] = json.dumps(scene)
        f.attrs["engine_version"] = "0.1.0"
        f.attrs["dimensions"] = dim
        f.attrs["dx"] = DX
        frames = f.create_group("frames")
        for k in range(n_frames):
            fluid = fluid0.copy()
            fluid[:, 0] += 0.3 * k
            vel = np.zeros_like(fluid)
            vel[:, 0] = 1.0 + fluid[:, 0]  # speed varies so the colour map is exercised
            pos = np.concatenate([fluid, floor, struct])
            kind = np.concatenate(
                [np.zeros(len(fluid)), np.ones(len(floor)), np.full(len(struct), 2)]
            ).astype(np.int8)
            velocity = np.concatenate([vel, np.zeros_like(floor), np.zeros_like(struct)])
            g = frames.create_group(str(k))
            g.attrs["time"] = 0.5 * k
            g["position"] = pos
            g["velocity"] = velocity
            g["pressure"] = np.where(kind == 0, 1000 * 9.81 * (0.4 - pos[:, -1]), 0.0)
            g["kind"] = kind
        diag = f.create_group("diagnostics")
        diag["dt"] = np.full(10, 1e-3)
        diag["time"] = np.cumsum(diag["dt"][()])
        if inundation:
            x = np.arange(0.05, 2.0, 0.1)
            y = np.arange(0.05, 1.0, 0.1)
            xx, yy = np.meshgrid(x, y)
            depth = np.clip(0.5 - 0.3 * xx, 0, None)
            depth[depth == 0] = 0.0
            inun = f.create_group("inundation")
            inun["x"] = x
            inun["y"] = y
            inun["max_depth"] = depth
            inun["max_speed"] = 2.0 * (depth > 0)
            arr = np.where(depth > 0.01, xx / 2.0, np.nan)
            inun["arrival_time"] = np.stack([arr, np.where(depth > 0.1, arr, np.nan)])
            inun["max_momentum_flux"] = depth * 4.0
            inun["thresholds"] = np.array([0.01, 0.1])
            inun.attrs["thresholds"] = np.array([0.01, 0.1])
    return path


@pytest.fixture
def result3d(tmp_path: Path) -> Path:
    return write_result(tmp_path / "result.h5", 3, inundation=True)


@pytest.fixture
def result2d(tmp_path: Path) -> Path:
    return write_result(tmp_path / "result.h5", 2)
