"""Closed solids (levees, buildings) voxelised onto a block of the particle lattice.

A lattice point belongs to the structure if it lies inside the solid (vertical-ray parity) or
if its cell is crossed by the solid's surface. The second rule is conservative: a wall thinner
than dx is never missed, at the price of structures growing by up to one cell.

Structures thinner than the wall-layer thickness are then thickened: SPH walls thinner than the
kernel support let fluid leak through, so thin parts are grown sideways until they are at least
`layers` cells thick (parts already thick enough are left exactly as voxelised).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh
from scipy import ndimage

from engine.terrain.lattice import Lattice
from engine.terrain.raster import inside_solid


@dataclass
class Block:
    """A boolean mask on the lattice window [lo, lo + mask.shape) (lattice indices)."""

    lo: tuple[int, int, int]
    mask: np.ndarray

    @property
    def hi(self) -> tuple[int, int, int]:
        return tuple(a + n for a, n in zip(self.lo, self.mask.shape, strict=True))  # type: ignore[return-value]

    def contains(self, i: np.ndarray, j: np.ndarray, k: np.ndarray) -> np.ndarray:
        """For lattice indices (arrays): is the point in the mask?"""
        out = np.zeros(len(i), dtype=bool)
        a = np.stack([i, j, k], axis=1) - np.asarray(self.lo)
        ok = np.all((a >= 0) & (a < np.asarray(self.mask.shape)), axis=1)
        out[ok] = self.mask[a[ok, 0], a[ok, 1], a[ok, 2]]
        return out

    def paste(self, lo: tuple[int, int, int], shape: tuple[int, ...]) -> np.ndarray:
        """This mask cut into (or padded to) another window."""
        out = np.zeros(shape, dtype=bool)
        src, dst = [], []
        for a in range(3):
            s0 = max(lo[a], self.lo[a])
            s1 = min(lo[a] + shape[a], self.lo[a] + self.mask.shape[a])
            if s1 <= s0:
                return out
            src.append(slice(s0 - self.lo[a], s1 - self.lo[a]))
            dst.append(slice(s0 - lo[a], s1 - lo[a]))
        out[tuple(dst)] = self.mask[tuple(src)]
        return out


def _window(mesh: trimesh.Trimesh, lat: Lattice, pad: int) -> tuple[tuple[int, ...], ...]:
    lo, hi = mesh.bounds
    o = np.asarray(lat.origin)
    a = np.floor((lo - o) / lat.dx).astype(int) - pad
    b = np.ceil((hi - o) / lat.dx).astype(int) + pad + 1
    a = np.clip(a, 0, lat.shape)
    b = np.clip(b, 0, lat.shape)
    return tuple(int(v) for v in a), tuple(int(v) for v in b)


def thicken(mask: np.ndarray, layers: int) -> np.ndarray:
    """Grow the parts of `mask` thinner than `layers` cells (in x-y) to about that thickness."""
    t = layers // 2  # a 1-cell part grows by t on each side: 2t + 1 >= layers
    if t == 0 or not mask.any():
        return mask
    fp = np.ones((2 * t + 1, 2 * t + 1, 1), dtype=bool)
    # Opening removes exactly the parts too thin to hold the footprint; border_value=1 so the
    # block edge (the domain side) does not count as thinness.
    eroded = ndimage.binary_erosion(mask, fp, border_value=1)
    thin = mask & ~ndimage.binary_dilation(eroded, fp)
    return mask | ndimage.binary_dilation(thin, fp)


def surface_samples(vertices: np.ndarray, faces: np.ndarray, spacing: float) -> np.ndarray:
    """Points on every triangle, on a barycentric grid finer than `spacing` along the edges."""
    tri = np.asarray(vertices, dtype=np.float64)[np.asarray(faces)]
    edges = np.linalg.norm(tri - np.roll(tri, 1, axis=1), axis=2).max(axis=1)
    n = np.maximum(np.ceil(edges / spacing), 1).astype(int)
    out = [tri.reshape(-1, 3)]
    for m in np.unique(n):
        i, j = np.meshgrid(np.arange(m + 1), np.arange(m + 1), indexing="ij")
        keep = i + j <= m
        u, w = i[keep] / m, j[keep] / m
        t = tri[n == m]
        pts = t[:, None, 0] + u[None, :, None] * (t[:, None, 1] - t[:, None, 0])
        pts += w[None, :, None] * (t[:, None, 2] - t[:, None, 0])
        out.append(pts.reshape(-1, 3))
    return np.concatenate(out)


def voxelise_solid(mesh: trimesh.Trimesh, lat: Lattice, layers: int, pad: int) -> Block | None:
    """The structure's lattice points, thickened to `layers`; None if outside the domain."""
    lo, hi = _window(mesh, lat, pad)
    if any(b <= a for a, b in zip(lo, hi, strict=True)):
        return None
    xs, ys, zs = (lat.axis(a)[lo[a] : hi[a]] for a in range(3))
    mask = inside_solid(mesh.vertices, mesh.faces, xs, ys, zs)
    # Surface cells: sample every face densely (spacing under dx/2) so every crossed cell
    # holds a sample.
    v = surface_samples(mesh.vertices, mesh.faces, lat.dx / 2)
    idx = np.floor((v - np.asarray(lat.origin)) / lat.dx).astype(int) - np.asarray(lo)
    ok = np.all((idx >= 0) & (idx < np.asarray(mask.shape)), axis=1)
    mask[idx[ok, 0], idx[ok, 1], idx[ok, 2]] = True
    mask = thicken(mask, layers)
    if not mask.any():
        return None
    return Block(lo=lo, mask=mask)
