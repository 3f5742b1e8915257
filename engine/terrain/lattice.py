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


def lattice_cells(scene: Scene) -> np.ndarray:
    """Lattice sites per axis in the domain box: the centres domain.min + (i + 1/2) dx at or
    below domain.max, at least one. A size that is not a whole number of spacings is rounded to
    the nearest (up at a half); the walls' faces follow (engine.particles.tank_faces)."""
    size = np.asarray(scene.domain.max, dtype=np.float64) - np.asarray(scene.domain.min)
    return np.maximum(np.floor(size / scene.dx - 0.5 + 1e-9).astype(int) + 1, 1)


def scene_lattice(scene: Scene) -> Lattice:
    if scene.dimensions != 3:
        raise ValueError("terrain scenes are 3-D")
    lo = np.asarray(scene.domain.min, dtype=np.float64)
    n = lattice_cells(scene)
    return Lattice(
        origin=(float(lo[0]), float(lo[1]), float(lo[2])),
        dx=float(scene.dx),
        shape=(int(n[0]), int(n[1]), int(n[2])),
    )
