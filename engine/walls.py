"""The wall condition: dummy wall particles at rest, in layers, so that fluid near a wall has a
full kernel support. They are not PPE unknowns.

Pressure: seen from fluid particle i, a wall particle w carries the hydrostatic mirror
    p_w = p_i + rho0 g . (x_w - x_i)
(Adami, Hu & Adams 2012 with the wall at rest), exact for any wall orientation and in corners,
so walls hold hydrostatic pressure exactly.

Dry walls count as air and are left out of fluid particles' sums: a wall particle with no
fluid within `wet_reach` (support - 0.95 dx, so that every layer under fluid in contact is
wet). Counted, a wall under a cavity pushed the fluid above it further up (the dam-break
surge lifted off the floor). The same walls count in the divergence, the PPE and the gradient.
(A further test per pair, leaving out walls whose mirrored pressure would be negative, i.e.
above the water, made the 2-D dam break blow up within 50 steps at the back wall, where a
particle with suction then saw no wall beside it: not used.)

Velocity (in the divergence of the PPE source, engine.operators.divergence): the walls absorb
the gravity increment of the predictor (it is balanced by the hydrostatic mirror above) and
mirror the particle's own velocity into the wall (a relative velocity of 2 u . n), so fluid
moving into a wall sees a compression and the PPE stops it. For fluid leaving a wall the
suction this gives is limited to a leaving speed of u_release (0.03 sqrt(g h)). Measured:
- unlimited (walls exactly adjoint to the gradient: spectral radius 1.000 of the linearised
  step of a still tank), the dam-break column stuck to the back wall and blew up at step 154;
- with no suction at all, the still tank's corners amplified a leaving velocity by 7.6 % per
  step and the tank blew up after ~300 steps;
- the limit keeps the adjoint pair for the small motions of water at rest and lets a surge
  leave the wall.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from engine.neighbours import dist2


@nb.njit(cache=True, inline="always")
def mirror_jump(pos, rho_g, i, w):
    """p_w - p_i for wall particle w seen from fluid particle i (rho_g = rho0 * g)."""
    s = 0.0
    for a in range(pos.shape[1]):
        s += rho_g[a] * (pos[w, a] - pos[i, a])
    return s


@nb.njit(cache=True, parallel=True)
def wall_divergence(pos, vel, is_fluid, wet, indptr, nbr, fij, volume, u_release):
    """The walls' part of the divergence of each fluid particle:
        s_i = V sum_{w wet} grad_i W_iw (it points into the walls),
        u_n = V sum_{w wet} (u^n_i - u_w) . grad_i W_iw / |s_i|,
        div_wall_i = -2 |s_i| max(u_n, -u_release)
    (the mirrored relative velocity 2 u_n, limited for fluid leaving the wall). Walls rest,
    u_w = 0, except the inflow buffer, which moves into the fluid as a piston."""
    n, dim = pos.shape
    out = np.zeros(n)
    for i in nb.prange(n):
        if not is_fluid[i]:
            continue
        norm = 0.0
        towards = 0.0
        s = np.zeros(dim)
        for k in range(indptr[i], indptr[i + 1]):
            j = nbr[k]
            if is_fluid[j] or not wet[j]:
                continue
            for a in range(dim):
                g = volume * fij[k] * (pos[i, a] - pos[j, a])
                s[a] += g
                towards += (vel[i, a] - vel[j, a]) * g
        for a in range(dim):
            norm += s[a] * s[a]
        norm = np.sqrt(norm)
        out[i] = -2.0 * max(towards, -norm * u_release)
    return out


@nb.njit(cache=True, parallel=True)
def wet_walls(pos, is_fluid, indptr, nbr, reach):
    """Wall particles with a fluid particle closer than `reach`."""
    n, dim = pos.shape
    out = np.zeros(n, dtype=np.bool_)
    reach2 = reach * reach
    for w in nb.prange(n):
        if is_fluid[w]:
            continue
        for k in range(indptr[w], indptr[w + 1]):
            j = nbr[k]
            if not is_fluid[j]:
                continue
            r2 = dist2(pos, w, j)
            if r2 < reach2:
                out[w] = True
                break
    return out


@nb.njit(cache=True, parallel=True)
def stop_free_particles(vel, wall_vel, pos, free, is_fluid, indptr, nbr, fij):
    """Remove the velocity into a wall of free-surface particles, in place (relative to the
    walls' velocity wall_vel, zero but for the inflow buffer).

    Free-surface particles are Dirichlet rows of the PPE, so the wall term of the divergence
    that stops other fluid at a wall does not reach them: the thin tip of a dam-break surge
    was driven into the floor. The wall normal is minus the direction of sum_w grad W_iw.
    Measured trade-off (not solved): stopping every approach, as here, keeps still water over
    the Monai terrain still for 1 s (the terrain test), but the free-surface particles beside
    the side walls of the 2-D still tank start to slide after about 2 s and that tank blows
    up before 5 s; letting slow approaches through at the lattice distance makes the tank
    last 5 s (spurious speed 1.3 % of sqrt(gH)) but lets the Monai water reach 0.14 m/s and
    sink 0.07 dx into the ground within 1 s."""
    n, dim = pos.shape
    for i in nb.prange(n):
        if not free[i]:
            continue
        s = np.zeros(dim)
        un = 0.0  # relative velocity along the normal n = -s / |s| (times |s|)
        for k in range(indptr[i], indptr[i + 1]):
            j = nbr[k]
            if is_fluid[j]:
                continue
            for a in range(dim):
                g = fij[k] * (pos[i, a] - pos[j, a])
                s[a] += g
                un -= (vel[i, a] - wall_vel[j, a]) * g
        norm = 0.0
        for a in range(dim):
            norm += s[a] * s[a]
        norm = np.sqrt(norm)
        if norm == 0.0:
            continue
        un /= norm
        if un < 0.0:
            for a in range(dim):
                vel[i, a] += un * s[a] / norm
