"""Fluid pairs across a wall: left out of the neighbour list.

The kernel support (3h, 3.6 dx at h = 1.2 dx) reaches through a wall thinner than it: a levee
or sea wall a spacing or two thick, a barrier between two basins. Fluid particles on opposite
sides then counted each other in every sum, and the high side's pressure acted through the
wall: water at rest at 16 and 8 spacings on the two sides of a levee one spacing thick moved
at 1.2 % of sqrt(g H) from the second step (benchmarks/stability_long.py, levee-rest-16-vs-8).

A pair (i, j) of fluid particles is across a wall when the segment between them passes within
AHEAD dx (engine.walls: any line through a voxel wall passes within 0.71 dx of one of its
particles) of a wall particle in i's support that projects onto the segment between its ends
(engine.walls.wall_ahead, the ray from i to j cut at j).
Only pairs where j lies more than BEYOND dx past i's nearest wall layer along i's wall normal
are tested (a particle beside a flat floor has no fluid under the floor's top layer, so
nothing is tested there); the pair is dropped from both rows, and its kernel weight from both
densities (it is a fluid-fluid pair, so the wall parts of the densities are unchanged). With
no thin wall in a scene nothing is dropped and the neighbour list is returned as it is.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from engine.indices import unsigned
from engine.kernel import kernel
from engine.neighbours import Neighbours, along_and_dist2, dist2
from engine.walls import wall_ahead, wall_gradient

MIN_GAP = 1.5  # dx: two fluid particles closer than this have no wall between them
# dx: fluid beyond a wall lies at least a spacing past the wall's nearest layer (half a spacing
# to the wall's far face, half to the fluid centre); pairs less far past are not tested
BEYOND = 0.5


CHUNKS_PER_THREAD = 8  # rows go to threads in chunks, each with its own scratch arrays


@nb.njit(cache=True, parallel=True)
def _across(pos, is_fluid, rho_wall, indptr, nbr, fij, reach, min_gap, dx, chunks):
    """drop[k] for each entry k = (i, j) of the list, as seen from i (module docstring); rows
    go to threads in `chunks` runs. A row with no wall in it (rho_wall = 0: most of the
    water) is not read."""
    n, dim = pos.shape
    drop = np.zeros(nbr.shape[0], dtype=np.bool_)
    for c in nb.prange(chunks):
        # Scratch once per chunk (an allocation per row cost 5 % of a 1e5 still block's step)
        into = np.empty(dim)
        seg = np.empty(dim)
        for i in range(c * n // chunks, (c + 1) * n // chunks):
            if is_fluid[i] and rho_wall[i] > 0.0:
                _row(i, pos, is_fluid, indptr, nbr, fij, reach, min_gap, dx, drop, into, seg)
    return drop


@nb.njit(cache=True, inline="always")
def _row(i, pos, is_fluid, indptr, nbr, fij, reach, min_gap, dx, drop, into, seg):
    dim = pos.shape[1]
    norm = wall_gradient(i, pos, is_fluid, indptr, nbr, fij, into)  # towards the walls
    if norm > 0.0:
        into /= norm
    nearest = np.inf  # the nearest wall layer along the normal
    for k in range(indptr[i], indptr[i + 1]):
        if not is_fluid[nbr[k]]:
            nearest = min(nearest, along_and_dist2(pos, i, nbr[k], into)[0])
    for k in range(indptr[i], indptr[i + 1]):
        j = nbr[k]
        if j == i or not is_fluid[j]:
            continue
        along, r2 = along_and_dist2(pos, i, j, into)
        if along <= nearest + BEYOND * dx or r2 < min_gap * min_gap:
            continue
        r = np.sqrt(r2)
        for a in range(dim):
            seg[a] = (pos[j, a] - pos[i, a]) / r
        drop[k] = wall_ahead(i, seg, pos, is_fluid, indptr, nbr, reach, r)


@nb.njit(cache=True)
def _symmetric(indptr, nbr, drop):
    """Drop (j, i) wherever (i, j) is dropped: the two rows saw the wall from two sides."""
    n = indptr.shape[0] - 1
    for i in range(n):
        for k in range(indptr[i], indptr[i + 1]):
            if not drop[k]:
                continue
            j = nbr[k]
            for m in range(indptr[j], indptr[j + 1]):
                if nbr[m] == i:
                    drop[m] = True
                    break


@nb.njit(cache=True, parallel=True)
def _kept_indptr(indptr, drop):
    n = indptr.shape[0] - 1
    kept = np.zeros(n + 1, dtype=np.int64)
    for i in nb.prange(n):
        for k in range(indptr[i], indptr[i + 1]):
            kept[i + 1] += not drop[k]
    return np.cumsum(kept)


@nb.njit(cache=True, parallel=True)
def _compact(pos, indptr, nbr, fij, rho, drop, new_indptr, h, mass):
    n, dim = pos.shape
    out_nbr = np.empty(new_indptr[n], dtype=nbr.dtype)
    out_fij = np.empty(new_indptr[n], dtype=fij.dtype)
    out_rho = rho.copy()
    for i in nb.prange(n):
        w = new_indptr[i]
        for k in range(indptr[i], indptr[i + 1]):
            if drop[k]:
                out_rho[i] -= mass * kernel(np.sqrt(dist2(pos, i, nbr[k])), h, dim)
                continue
            out_nbr[w] = nbr[k]
            out_fij[w] = fij[k]
            w += 1
    return out_nbr, out_fij, out_rho


def drop_pairs_across_walls(nbrs: Neighbours, pos: np.ndarray, is_fluid: np.ndarray,
                            h: float, mass: float, dx: float, reach: float) -> Neighbours:
    """The neighbour list without the fluid pairs that a wall separates (module docstring);
    `reach` is the distance from the segment within which a wall particle blocks it."""
    drop = _across(pos, is_fluid, nbrs.rho_wall, nbrs.indptr, nbrs.nbr, nbrs.fij, reach,
                   MIN_GAP * dx, dx, CHUNKS_PER_THREAD * nb.get_num_threads())
    if not drop.any():
        return nbrs
    _symmetric(nbrs.indptr, nbrs.nbr, drop)
    new_indptr = _kept_indptr(nbrs.indptr, drop)
    nbr, fij, rho = _compact(pos, nbrs.indptr, nbrs.nbr, nbrs.fij, nbrs.rho, drop, new_indptr,
                             h, mass)
    return Neighbours(indptr=unsigned(new_indptr), nbr=nbr, fij=fij, rho=rho,
                      rho_wall=nbrs.rho_wall, cells=nbrs.cells)
