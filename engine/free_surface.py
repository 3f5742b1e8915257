"""Free-surface particles and their Dirichlet pressure.

Detection: summation density below beta * rho0 (number-density criterion of Shao & Lo 2003 and
MPS; walls count in the sum, so fluid next to a wet wall is not flagged). A particle deep in
still water has a full support and a density of rho0 to within 0.01 %, far above beta.

Value: the outermost particles sit half a spacing inside the surface, so their pressure is the
weight of that half layer, p_s = rho0 max(0, -g . n) dx / 2 with n the outward normal (minus
the direction of the kernel-sum gradient over fluid and wet walls). It is rho0 |g| dx / 2 under a level surface
and 0 on a vertical face or a splash. With p_s = 0, a still tank's bottom pressure would be off
by half a layer's weight.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from engine.walls import mirror_jump


def detect(rho: np.ndarray, is_fluid: np.ndarray, beta: float, rho0: float) -> np.ndarray:
    return is_fluid & (rho < beta * rho0)


@nb.njit(cache=True, parallel=True)
def surface_pressure(pos, is_fluid, free, indptr, nbr, fij, rho_g, dx, p_prev):
    n, dim = pos.shape
    out = np.zeros(n)
    for i in nb.prange(n):
        if not free[i]:
            continue
        s = np.zeros(dim)
        for k in range(indptr[i], indptr[i + 1]):
            j = nbr[k]
            # Wet walls stand in for fluid (their mirror image), dry walls for air.
            if not is_fluid[j] and p_prev[i] + mirror_jump(pos, rho_g, i, j) < 0.0:
                continue
            for a in range(dim):
                s[a] += fij[k] * (pos[i, a] - pos[j, a])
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
