"""Fickian particle shifting (Lind, Xu, Stansby & Rogers 2012; coefficient of Skillen et al.
2013), the standard remedy in ISPH for the particle clustering that a projection method
otherwise lets grow along streamlines and at the free surface.

    dr_i = -D_i grad C_i,   grad C_i = sum_j V grad_i W_ij (1 + R (W_ij / W(dx))^4),
    D_i = A h |u_i| dt,  A = 2,  R = 0.2,
with walls counted in C (fluid is never shifted into a wall). Particles at or next to the free
surface are not shifted: keeping the tangential part there (Lind et al.) lifted the tip of a
dam-break surge off the floor, where the walls dominate C. The shift is capped at `MAX_SHIFT`
dx per step.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from engine.kernel import kernel
from engine.neighbours import dist2

A_COEFF = 2.0
R_COEFF = 0.2
MAX_SHIFT = 0.1


@nb.njit(cache=True, parallel=True)
def shift_vectors(pos, vel, is_fluid, near_surface, indptr, nbr, fij, volume, h, dx, dt):
    n, dim = pos.shape
    out = np.zeros((n, dim))
    w_dx = kernel(dx, h, dim)
    for i in nb.prange(n):
        if not is_fluid[i] or near_surface[i]:
            continue
        grad = np.zeros(dim)
        for k in range(indptr[i], indptr[i + 1]):
            j = nbr[k]
            if j == i:
                continue
            r2 = dist2(pos, i, j)
            wr = kernel(np.sqrt(r2), h, dim) / w_dx
            s = volume * fij[k] * (1.0 + R_COEFF * wr * wr * wr * wr)
            for a in range(dim):
                grad[a] += s * (pos[i, a] - pos[j, a])
        speed = 0.0
        for a in range(dim):
            speed += vel[i, a] * vel[i, a]
        coeff = -A_COEFF * h * np.sqrt(speed) * dt
        for a in range(dim):
            out[i, a] = coeff * grad[a]
        mag = 0.0
        for a in range(dim):
            mag += out[i, a] * out[i, a]
        mag = np.sqrt(mag)
        if mag > MAX_SHIFT * dx:
            for a in range(dim):
                out[i, a] *= MAX_SHIFT * dx / mag
    return out
