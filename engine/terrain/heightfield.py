"""Terrain height z(x, y) on a regular grid of columns, from a triangle mesh.

Built once per model by rasterising the mesh onto the lattice columns (engine.terrain.raster);
kept in the TerrainModel so inundation maps can take depth = water level - ground later.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh
from scipy.interpolate import RegularGridInterpolator

from engine.terrain.raster import surface_heights


@dataclass
class HeightField:
    xs: np.ndarray  # (nx,) column x, ascending, regular
    ys: np.ndarray  # (ny,) column y
    z: np.ndarray  # (nx, ny) ground height, NaN where the terrain has a hole

    @classmethod
    def from_mesh(cls, mesh: trimesh.Trimesh, xs: np.ndarray, ys: np.ndarray) -> HeightField:
        return cls(
            np.asarray(xs), np.asarray(ys), surface_heights(mesh.vertices, mesh.faces, xs, ys)
        )

    def at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Bilinear height at arbitrary points (clamped to the grid's outer columns)."""
        x = np.clip(np.asarray(x, dtype=np.float64), self.xs[0], self.xs[-1])
        y = np.clip(np.asarray(y, dtype=np.float64), self.ys[0], self.ys[-1])
        if len(self.xs) < 2 or len(self.ys) < 2:
            i = np.searchsorted(self.xs, x).clip(0, len(self.xs) - 1)
            j = np.searchsorted(self.ys, y).clip(0, len(self.ys) - 1)
            return self.z[i, j]
        f = RegularGridInterpolator((self.xs, self.ys), self.z, method="linear")
        return f(np.stack([x.ravel(), y.ravel()], axis=1)).reshape(x.shape)

    @property
    def missing(self) -> np.ndarray:
        return ~np.isfinite(self.z)
