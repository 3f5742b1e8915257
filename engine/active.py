"""Which wall particles take part in a step: only those within reach of fluid.

Dry terrain and far walls cost nothing per step: at each re-ordering, the wall particles within
the kernel support plus a margin of some fluid particle become active; the others sit after
the active block and are skipped by every kernel. A re-ordering is triggered as soon as a fluid
particle has moved more than the margin since the last one, so every wall within the support of
a fluid particle is always active (triangle inequality). Distances, not cells: two rings of
support-wide cells made 52k of Monai's 71k walls active at dx 0.05 m (a thin sheet of water,
a lid and a floor within two cells), the distance rule a third of that.
"""

from __future__ import annotations

import numba as nb
import numpy as np
from scipy.spatial import cKDTree


def near_fluid(position: np.ndarray, is_fluid: np.ndarray, reach: float) -> np.ndarray:
    """True for the fluid particles and for the others within `reach` of a fluid particle."""
    out = is_fluid.copy()
    others = np.flatnonzero(~is_fluid)
    if not is_fluid.any() or not others.size:
        return out
    distance, _ = cKDTree(position[is_fluid]).query(position[others], k=1,
                                                     distance_upper_bound=reach)
    out[others] = np.isfinite(distance)
    return out


def moved_beyond(position: np.ndarray, anchor: np.ndarray, is_fluid: np.ndarray,
                 margin: float) -> bool:
    """Whether a fluid particle is more than `margin` from where it was at the re-ordering."""
    step = position[is_fluid] - anchor[is_fluid]
    return bool(np.einsum("ij,ij->i", step, step).max(initial=0.0) > margin * margin)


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
