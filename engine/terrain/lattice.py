"""The particle lattice of a scene: x = domain.min + (i + 1/2) dx on every axis.

The same lattice (and the same cell counts, rint(size / dx)) as engine.particles uses for box
scenes, so terrain particles and the engine's domain-box walls line up without gaps or overlaps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from engine.scene import Scene


@dataclass(frozen=True)
class Lattice:
    origin: tuple[float, float, float]
    dx: float
    shape: tuple[int, int, int]

    def axis(self, a: int) -> np.ndarray:
        return self.origin[a] + (np.arange(self.shape[a]) + 0.5) * self.dx

    @property
    def xs(self) -> np.ndarray:
        return self.axis(0)

    @property
    def ys(self) -> np.ndarray:
        return self.axis(1)

    @property
    def zs(self) -> np.ndarray:
        return self.axis(2)

    @property
    def columns(self) -> int:
        return self.shape[0] * self.shape[1]

    def points(self, i: np.ndarray, j: np.ndarray, k: np.ndarray) -> np.ndarray:
        """(n, 3) float64 positions of lattice indices."""
        ijk = np.stack([i, j, k], axis=1).astype(np.float64)
        return np.asarray(self.origin) + (ijk + 0.5) * self.dx


def scene_lattice(scene: Scene) -> Lattice:
    if scene.dimensions != 3:
        raise ValueError("terrain scenes are 3-D")
    lo = np.asarray(scene.domain.min, dtype=np.float64)
    n = np.maximum(np.rint(np.asarray(scene.domain.size) / scene.dx), 1).astype(int)
    return Lattice(
        origin=(float(lo[0]), float(lo[1]), float(lo[2])),
        dx=float(scene.dx),
        shape=(int(n[0]), int(n[1]), int(n[2])),
    )
