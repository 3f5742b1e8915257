"""Which wall particles take part in a step: only those within reach of fluid.

Dry terrain and far walls cost nothing per step: at each re-ordering, wall particles in cells
within two cell rings (cells are >= 3h wide) of a fluid-occupied cell become active; the others
sit after the active block and are skipped by every kernel. A re-ordering is triggered as soon
as a fluid particle enters a cell more than one ring from the fluid cells of the last
re-ordering, so a fluid particle always has every wall within 3h active.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from engine.neighbours import offset_cell


@nb.njit(cache=True)
def dilate_cells(occupied: np.ndarray, shape: np.ndarray, rings: int) -> np.ndarray:
    """Cells within `rings` cells (Chebyshev distance) of an occupied cell."""
    out = np.zeros(occupied.size, dtype=np.bool_)
    width = 2 * rings + 1
    for lin0 in range(occupied.size):
        if not occupied[lin0]:
            continue
        for off in range(width**shape.size):
            lin = offset_cell(lin0, off, shape, rings)
            if lin >= 0:
                out[lin] = True
    return out


@nb.njit(cache=True, parallel=True)
def any_neighbour(indptr: np.ndarray, nbr: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """True where a particle has a neighbour (itself included) for which mask is set."""
    n = indptr.size - 1
    out = np.zeros(n, dtype=np.bool_)
    for i in nb.prange(n):
        for k in range(indptr[i], indptr[i + 1]):
            if mask[nbr[k]]:
                out[i] = True
                break
    return out


def occupied_cells(cells: np.ndarray, n_cells: int) -> np.ndarray:
    mask = np.zeros(n_cells, dtype=bool)
    mask[cells] = True
    return mask
