"""The wall condition: dummy wall particles at rest, in layers, so that fluid near a wall has a
full kernel support. They are not PPE unknowns.

Pressure: seen from fluid particle i, a wall particle w carries the hydrostatic mirror
    p_w = p_i + rho0 g . (x_w - x_i)
(Adami, Hu & Adams 2012 with the wall at rest), exact for any wall orientation and in corners,
so walls hold hydrostatic pressure exactly. A wall particle whose mirrored pressure would be
negative lies above the water as seen from i (a dry wall): it counts as air and is left out of
i's sums; counted, it would pull the surface up the wall. (The PPE decides this with the last
pressure, so that the system stays linear.)

Velocity (in the divergence of the PPE source, engine.operators.divergence): the walls absorb
the gravity increment of the predictor (it is balanced by the hydrostatic mirror above) and
oppose the particle's own velocity into the wall, so fluid moving into a wall sees a
compression and the PPE stops it. Fluid leaving a wall sees nothing (no suction). Without the
wall term the projection amplified a velocity into a corner by 7 % per step (spectral radius
1.076 of the linearised step of a 2-D still tank), and the tank blew up after ~300 steps.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from engine.kernel import kernel


@nb.njit(cache=True, inline="always")
def mirror_jump(pos, rho_g, i, w):
    """p_w - p_i for wall particle w seen from fluid particle i (rho_g = rho0 * g)."""
    s = 0.0
    for a in range(pos.shape[1]):
        s += rho_g[a] * (pos[w, a] - pos[i, a])
    return s


@nb.njit(cache=True, parallel=True)
def wall_pressure(pos, p, is_fluid, indptr, nbr, rho_g, h):
    """Pressure of each wall particle for output and loads: the kernel-weighted mean of the
    mirrored pressures seen from its fluid neighbours (Adami et al. 2012)."""
    n, dim = pos.shape
    out = np.zeros(n)
    for w in nb.prange(n):
        if is_fluid[w]:
            continue
        num = 0.0
        den = 0.0
        for k in range(indptr[w], indptr[w + 1]):
            i = nbr[k]
            if not is_fluid[i]:
                continue
            pw = p[i] + mirror_jump(pos, rho_g, i, w)
            if pw < 0.0:
                continue
            r2 = 0.0
            for a in range(dim):
                d = pos[i, a] - pos[w, a]
                r2 += d * d
            wgt = kernel(np.sqrt(r2), h, dim)
            num += wgt * pw
            den += wgt
        if den > 0.0:
            out[w] = num / den
    return out
