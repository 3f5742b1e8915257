"""Free-surface particles and their Dirichlet pressure.

Detection: a number-density criterion (Shao & Lo 2003, MPS) measured in the part of the
support that walls leave free: the fluid fraction
    theta_i = rho_fluid,i / (rho_lattice - rho_wall,i)
below beta marks a free-surface particle. A particle deep in still water, or next to a wall
under water, has theta = 1 to within 0.01 %, far above beta. Counting walls as fluid (plain
summation density) hid the tip of a surge running over a dry floor: the floor ahead filled
its support, the tip was not flagged, and its PPE row, nearly empty of fluid, produced
pressure spikes that blew the dam break up.

Value: the outermost particles sit half a spacing inside the surface, so their pressure is the
weight of that half layer, p_s = rho0 max(0, -g . n) dx / 2 with n the outward normal (minus
the direction of the kernel-sum gradient over fluid and wet walls). It is rho0 |g| dx / 2
under a level surface and 0 on a vertical face or a splash. With p_s = 0, a still tank's
bottom pressure would be off by half a layer's weight.
"""

from __future__ import annotations

import numba as nb
import numpy as np


def detect(rho: np.ndarray, rho_wall: np.ndarray, is_fluid: np.ndarray, beta: float,
           rho_lattice: float) -> np.ndarray:
    room = rho_lattice - rho_wall
    # A particle whose support is all wall (pushed into a corner) keeps its PPE row.
    theta = np.where(room > 0.05 * rho_lattice, (rho - rho_wall) / np.maximum(room, 1e-300), 1.0)
    return is_fluid & (theta < beta)


@nb.njit(cache=True, parallel=True)
def surface_pressure(pos, is_fluid, free, indptr, nbr, fij, rho_g, dx, wet):
    n, dim = pos.shape
    out = np.zeros(n)
    for i in nb.prange(n):
        if not free[i]:
            continue
        s = np.zeros(dim)
        for k in range(indptr[i], indptr[i + 1]):
            j = nbr[k]
            # Wet walls stand in for fluid (their mirror image), dry walls for air.
            weight = 1.0 if is_fluid[j] else wet[j]
            if weight == 0.0:
                continue
            for a in range(dim):
                s[a] += weight * fij[k] * (pos[i, a] - pos[j, a])
        norm = 0.0
        for a in range(dim):
            norm += s[a] * s[a]
        norm = np.sqrt(norm)
        if norm == 0.0:
            continue
        # outward normal n = -s / |s|; p = rho0 max(0, -g . n) dx / 2
        gn = 0.0
        for a in range(dim):
            gn += rho_g[a] * s[a] / norm
        out[i] = max(gn, 0.0) * 0.5 * dx
    return out
