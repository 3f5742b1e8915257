"""Helpers shared by the terrain tests: tiny STL files written into tmp_path."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest


def write_binary_stl(path: Path, triangles: np.ndarray, declared: int | None = None) -> Path:
    tri = np.asarray(triangles, dtype=np.float32).reshape(-1, 3, 3)
    n = len(tri) if declared is None else declared
    with path.open("wb") as f:
        f.write(b"runup test".ljust(80, b" "))
        f.write(struct.pack("<I", n))
        for t in tri:
            f.write(struct.pack("<3f", 0.0, 0.0, 1.0))
            f.write(t.astype("<f4").tobytes())
            f.write(b"\x00\x00")
    return path


def write_ascii_stl(path: Path, triangles: np.ndarray) -> Path:
    lines = ["solid test"]
    for t in np.asarray(triangles, dtype=np.float64).reshape(-1, 3, 3):
        lines += ["facet normal 0 0 1", " outer loop"]
        lines += [f"  vertex {a} {b} {c}" for a, b, c in t]
        lines += [" endloop", "endfacet"]
    lines.append("endsolid test")
    path.write_text("\n".join(lines) + "\n")
    return path


def plane_triangles(x0: float, y0: float, x1: float, y1: float, z: float = 0.0) -> np.ndarray:
    a, b, c, d = (x0, y0, z), (x1, y0, z), (x1, y1, z), (x0, y1, z)
    return np.array([[a, b, c], [a, c, d]], dtype=np.float64)


@pytest.fixture
def plane_stl(tmp_path: Path) -> Path:
    return write_binary_stl(tmp_path / "plane.stl", plane_triangles(0, 0, 10, 10))


def heightfield_triangles(f, x0: float, x1: float, y0: float, y1: float, n: int) -> np.ndarray:  # noqa: ANN001
    """Two triangles per cell of an n x n grid of z = f(x, y)."""
    xs = np.linspace(x0, x1, n + 1)
    ys = np.linspace(y0, y1, n + 1)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    P = np.stack([X, Y, f(X, Y)], axis=-1)
    a, b, c, d = P[:-1, :-1], P[1:, :-1], P[1:, 1:], P[:-1, 1:]
    t1 = np.stack([a, b, c], axis=-2).reshape(-1, 3, 3)
    t2 = np.stack([a, c, d], axis=-2).reshape(-1, 3, 3)
    return np.concatenate([t1, t2])


def box_triangles(lo, hi) -> np.ndarray:  # noqa: ANN001
    import trimesh

    box = trimesh.creation.box(bounds=np.array([lo, hi], dtype=float))
    return box.triangles
