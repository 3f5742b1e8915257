"""Cell-linked-list neighbour search (Numba, parallel, cached).

Cells are cubes of side >= the kernel support 3h, so every neighbour of a particle lies in its
own cell or one of the 3^d around it. The search returns a CSR list (row i = neighbours of i,
self included) with the kernel factor F_ij = (1/r) dW/dr, and the summation density on the way.
Particles are kept ordered by cell (see `cell_order`), so rows stream through memory.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np

from engine.indices import unsigned
from engine.kernel import kernel, kernel_f


@dataclass(frozen=True)
class CellGrid:
    origin: np.ndarray  # (d,) lower corner
    size: float  # cell side
    shape: np.ndarray  # (d,) int64 cells per axis

    @classmethod
    def covering(cls, lo: np.ndarray, hi: np.ndarray, cell_size: float) -> CellGrid:
        origin = np.asarray(lo, dtype=np.float64) - cell_size
        extent = np.asarray(hi, dtype=np.float64) + cell_size - origin
        shape = np.maximum(np.ceil(extent / cell_size).astype(np.int64), 1)
        return cls(origin=origin, size=float(cell_size), shape=shape)

    @property
    def n_cells(self) -> int:
        return int(np.prod(self.shape))


@nb.njit(cache=True, parallel=True)
def cell_index(pos: np.ndarray, origin: np.ndarray, size: float, shape: np.ndarray) -> np.ndarray:
    """Linear cell index per particle (x fastest); positions outside are clamped to the border
    cells, so a stray particle never indexes out of range."""
    n, dim = pos.shape
    out = np.empty(n, dtype=np.int64)
    for i in nb.prange(n):
        lin = 0
        stride = 1
        for a in range(dim):
            c = int(np.floor((pos[i, a] - origin[a]) / size))
            c = min(max(c, 0), shape[a] - 1)
            lin += c * stride
            stride *= shape[a]
        out[i] = lin
    return out


@nb.njit(cache=True)
def bin_particles(cells: np.ndarray, n_cells: int) -> tuple[np.ndarray, np.ndarray]:
    """Counting sort: (cell_start (n_cells + 1), particles listed cell by cell). Stable."""
    counts = np.zeros(n_cells + 1, dtype=np.int64)
    for c in cells:
        counts[c + 1] += 1
    for k in range(n_cells):
        counts[k + 1] += counts[k]
    fill = counts[:-1].copy()
    order = np.empty(cells.size, dtype=np.int64)
    for i in range(cells.size):
        c = cells[i]
        order[fill[c]] = i
        fill[c] += 1
    return counts, order


def cell_order(pos: np.ndarray, grid: CellGrid) -> np.ndarray:
    """Permutation that sorts particles by cell (stable), for memory locality."""
    cells = cell_index(pos, grid.origin, grid.size, grid.shape)
    return bin_particles(cells, grid.n_cells)[1]


@nb.njit(cache=True, inline="always")
def dist2(pos, i, j):
    """Squared distance between particles i and j."""
    r2 = 0.0
    for a in range(pos.shape[1]):
        d = pos[i, a] - pos[j, a]
        r2 += d * d
    return r2


@nb.njit(cache=True, inline="always")
def along_and_dist2(pos, i, j, direction):
    """(x_j - x_i) . direction and the squared distance between particles i and j."""
    along = 0.0
    r2 = 0.0
    for a in range(pos.shape[1]):
        d = pos[j, a] - pos[i, a]
        along += d * direction[a]
        r2 += d * d
    return along, r2


@nb.njit(cache=True, inline="always")
def offset_cell(center, off, shape, rings):
    """Linear index of the off-th cell of the (2 rings + 1)^d block around the cell with
    linear index `center` (x fastest), or -1 where that cell is outside the grid."""
    width = 2 * rings + 1
    lin = 0
    stride = 1
    rest = center
    for a in range(shape.size):
        c = rest % shape[a] + (off % width) - rings
        rest //= shape[a]
        off //= width
        if c < 0 or c >= shape[a]:
            return -1
        lin += c * stride
        stride *= shape[a]
    return lin


@nb.njit(cache=True, inline="always")
def x_run(cell, row, shape, cell_start):
    """Range in cell order of the row-th run of (up to) 3 x-adjacent cells around `cell`: the
    3^d block is 3^(d-1) such runs, each contiguous because x is the fastest axis, so a run is
    one loop instead of three. Rows go y fastest, the order of the full block; an empty range
    where the run is outside the grid. The range has cell_start's type: unsigned in the search
    (engine.indices)."""
    sx = shape[0]
    cx = cell % sx
    rest = cell // sx
    lin = 0
    stride = sx
    for a in range(1, shape.size):
        c = rest % shape[a] + row % 3 - 1
        rest //= shape[a]
        row //= 3
        if c < 0 or c >= shape[a]:
            return cell_start[0], cell_start[0]  # empty: cell_start[0] is 0, of the same type
        lin += c * stride
        stride *= shape[a]
    return cell_start[lin + max(cx - 1, 0)], cell_start[lin + min(cx + 1, sx - 1) + 1]


@nb.njit(cache=True, parallel=True)
def _coords(pos, order):
    """(3, n) coordinates in cell order, z = 0 in 2-D: the candidate loops then read three
    contiguous streams and need no loop over the dimension (adding 0.0 leaves r^2 unchanged)."""
    n, dim = pos.shape
    out = np.zeros((3, n))
    for k in nb.prange(n):
        for a in range(dim):
            out[a, k] = pos[order[k], a]
    return out


@nb.njit(cache=True, parallel=True)
def _count(pos, xyz, cells, cell_start, order, shape, radius2, is_wall, wall_sorted):
    n, dim = pos.shape
    x, y, z = xyz[0], xyz[1], xyz[2]
    counts = np.zeros(n, dtype=np.int64)
    for i in nb.prange(n):
        xi, yi, zi = pos[i, 0], pos[i, 1], pos[i, 2] if dim == 3 else 0.0
        wall_i = is_wall[i]
        cnt = 0
        for row in range(3 ** (dim - 1)):
            lo, hi = x_run(cells[i], row, shape, cell_start)
            for k in range(lo, hi):
                if wall_i and wall_sorted[k] and order[k] != i:
                    continue
                dx, dy, dz = xi - x[k], yi - y[k], zi - z[k]
                if dx * dx + dy * dy + dz * dz < radius2:
                    cnt += 1
        counts[i] = cnt
    return counts


@nb.njit(cache=True, parallel=True)
def _fill(pos, xyz, cells, cell_start, order, shape, radius2, indptr, h, mass, is_wall,
          wall_sorted):
    n, dim = pos.shape
    x, y, z = xyz[0], xyz[1], xyz[2]
    nbr = np.empty(indptr[n], dtype=np.int32)
    fij = np.empty(indptr[n], dtype=np.float64)
    rho = np.empty(n, dtype=np.float64)
    rho_wall = np.empty(n, dtype=np.float64)
    for i in nb.prange(n):
        xi, yi, zi = pos[i, 0], pos[i, 1], pos[i, 2] if dim == 3 else 0.0
        w = indptr[i]
        dens = 0.0
        dens_wall = 0.0
        wall_i = is_wall[i]
        for row in range(3 ** (dim - 1)):
            lo, hi = x_run(cells[i], row, shape, cell_start)
            for k in range(lo, hi):
                if wall_i and wall_sorted[k] and order[k] != i:
                    continue
                dx, dy, dz = xi - x[k], yi - y[k], zi - z[k]
                r2 = dx * dx + dy * dy + dz * dz
                if r2 < radius2:
                    j = order[k]
                    r = np.sqrt(r2)
                    nbr[w] = j
                    fij[w] = kernel_f(r, h, dim)
                    wk = mass * kernel(r, h, dim)
                    dens += wk
                    if is_wall[j]:
                        dens_wall += wk
                    w += 1
        rho[i] = dens
        rho_wall[i] = dens_wall
    return nbr, fij, rho, rho_wall


@dataclass
class Neighbours:
    indptr: np.ndarray  # (n + 1,) uint64 (unsigned for the kernels: engine.indices)
    nbr: np.ndarray  # (nnz,) uint32, self included
    fij: np.ndarray  # (nnz,) (1/r) dW/dr
    rho: np.ndarray  # (n,) summation density, sum_j m W_ij (for a wall: over fluid j)
    rho_wall: np.ndarray  # (n,) the part of rho from wall particles
    cells: np.ndarray  # (n,) cell index of each particle

    @property
    def pairs(self) -> int:
        return int(self.indptr[-1])


def find_neighbours(
    pos: np.ndarray, grid: CellGrid, h: float, mass: float, is_wall: np.ndarray
) -> Neighbours:
    """All pairs closer than 3h, with kernel factors and summation density; a wall row lists
    only its fluid neighbours and itself (no step uses a wall-wall pair, and in a terrain
    scene walls are most of the active particles), so a wall's rho is its fluid part."""
    radius2 = (3.0 * h) ** 2
    assert grid.size >= 3.0 * h * (1 - 1e-12), "cells must be at least the kernel support"
    cells = cell_index(pos, grid.origin, grid.size, grid.shape)
    cell_start, order = bin_particles(cells, grid.n_cells)
    cell_start = unsigned(cell_start)  # the candidate loops run over its ranges
    xyz = _coords(pos, order)
    wall_sorted = is_wall[order]
    counts = _count(pos, xyz, cells, cell_start, order, grid.shape, radius2, is_wall, wall_sorted)
    indptr = np.zeros(pos.shape[0] + 1, dtype=np.int64)
    np.cumsum(counts, out=indptr[1:])
    nbr, fij, rho, rho_wall = _fill(pos, xyz, cells, cell_start, order, grid.shape, radius2,
                                    indptr, h, mass, is_wall, wall_sorted)
    return Neighbours(indptr=unsigned(indptr), nbr=unsigned(nbr), fij=fij, rho=rho,
                      rho_wall=rho_wall, cells=cells)
