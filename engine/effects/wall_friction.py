"""Wall friction: the shear stress of the boundary layer on the water next to a wall, from the
law of the wall (Spalding 1961, kappa = 0.41, B = 5.2; a wall function as in the k-epsilon
SPH of Leroy et al. 2014), smooth or with a roughness height, no constant fitted to any case.

Why: the walls are otherwise free-slip (the viscous term has no wall neighbours), and the
laminar viscosity of water gives next to no drag at the engine's spacings. A surge over a dry
bed is slowed in the laboratory by the turbulent shear at its bed: without it the Martin &
Moyce front converged towards a faster front than the laboratory's as dx fell
(docs/engine.md). The boundary layer is far thinner than a spacing, so it is not resolved but
modelled: the particle at distance y from the wall's face (y < dx: the first row) with speed U
along the wall (relative to the nearest wall particle: the inflow buffer moves) has the
friction velocity u_tau of Spalding's law
    y+ = u+ + e^(-kappa B) [e^(kappa u+) - 1 - kappa u+ - (kappa u+)^2 / 2 - (kappa u+)^3 / 6],
    y+ = y u_tau / nu, u+ = U / u_tau,
which is the viscous sublayer (u+ = y+, the laminar no-slip shear nu U / y) near the wall and
the log law beyond. A rough wall (equivalent sand-grain roughness k_s) shifts the log law down
by Delta B = ln(1 + 0.3 k_s+) / kappa (White 2006, after Cebeci & Bradshaw), k_s+ = k_s
u_tau / nu, i.e. e^(-kappa B) above becomes (1 + 0.3 k_s+) e^(-kappa B): fully rough, u+ =
ln(y / k_s) / kappa + 8.1 (Nikuradse's 8.5). y+ - Spalding(u+) still rises with u_tau, so
one root. For terrain, Manning's n converts by Strickler's n = k_s^(1/6) / 21.1 (k_s in m):
n = 0.025 (fields) is k_s = 0.02 m, n = 0.03 is 0.06 m.
The stress rho u_tau^2 acts on the particle's share of the wall, dx^(d-1), so it decelerates
the particle's mass rho dx^d along the wall by u_tau^2 / dx, applied in the predictor and
capped at U dt (friction stops the particle, it never turns it back).

The wall's face is dx / 2 outside the centres of its outermost particles (the lattice's
envelope, engine.particles); its outward normal is that of the walls' kernel-gradient sum.
With `wall_layer` the rows above the first feel the wall through the wall layer's eddy
viscosity (engine.effects.wall_layer), which carries the stress up through the depth; without
it they feel it only through the laminar viscosity. It is opt-in: on the Taro demo's inflow
(dx 4 m, k_s 0.02 m) it made the run fail at 17.4 s (docs/engine.md).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numba as nb
import numpy as np

from engine.effects import Effect, StepContext
from engine.effects.wall_layer import parabolic_eddy_viscosity
from engine.neighbours import along_and_dist2
from engine.operators import vector_laplacian
from engine.walls import wall_gradient

if TYPE_CHECKING:
    from engine.particles import ParticleSet
    from engine.scene import Scene
    from engine.simulation import Simulation

KAPPA = 0.41
B = 5.2
ROUGHNESS_SHIFT = 0.3  # Delta B = ln(1 + 0.3 k_s+) / kappa
BISECTIONS = 60  # on log u_tau: 2^-60 of the bracket, far below round-off of the stress
WATER_NU = 1e-6  # m^2/s
NEAREST_Y = 0.25  # in dx: a particle pressed closer to the face is taken this far from it


@nb.njit(cache=True, inline="always")
def spalding_y_plus(u_plus: float, ks_plus: float) -> float:
    k = KAPPA * u_plus
    outer = (1.0 + ROUGHNESS_SHIFT * ks_plus) * math.exp(-KAPPA * B)
    return u_plus + outer * (math.exp(k) - 1.0 - k - k * k / 2.0 - k * k * k / 6.0)


@nb.njit(cache=True)
def friction_velocity(speed: float, y: float, nu: float, roughness: float) -> float:
    """u_tau from Spalding's law for a speed `speed` at distance y from a wall of the given
    sand-grain roughness (0: smooth)."""
    if speed <= 0.0:
        return 0.0
    # y+ - Spalding(u+) rises with u_tau; the root lies between the log law's far end and the
    # viscous sublayer's u_tau = sqrt(nu U / y), whichever is larger, doubled.
    lo = math.log(1e-12 * speed)
    hi = math.log(2.0 * max(speed, math.sqrt(nu * speed / y)))
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        u_tau = math.exp(mid)
        if y * u_tau / nu > spalding_y_plus(speed / u_tau, roughness * u_tau / nu):
            hi = mid
        else:
            lo = mid
    return math.exp(0.5 * (lo + hi))


@nb.njit(cache=True, parallel=True)
def apply_friction(ustar, vel, pos, is_fluid, indptr, nbr, fij, dx, nu, roughness, dt):
    """Decelerate, in place, the first row of fluid along each wall (module docstring),
    relative to the nearest wall particle's velocity in vel (walls rest but for the inflow
    buffer); returns u_tau per particle, -1 outside the first rows."""
    n, dim = pos.shape
    u_taus = np.full(n, -1.0)
    for i in nb.prange(n):
        if not is_fluid[i]:
            continue
        s = np.empty(dim)  # sum_w grad_i W_iw: points into the walls
        norm = wall_gradient(i, pos, is_fluid, indptr, nbr, fij, s)
        if norm == 0.0:
            continue
        out = -s / norm
        y = np.inf  # from the wall's face: the nearest wall centre along the normal, less dx / 2
        nearest = -1
        for k in range(indptr[i], indptr[i + 1]):
            j = nbr[k]
            if is_fluid[j]:
                continue
            along, _ = along_and_dist2(pos, j, i, out)  # (x_i - x_j) . out
            if along > 0.0 and along - 0.5 * dx < y:
                y = along - 0.5 * dx
                nearest = j
        if y >= dx:
            continue
        u_taus[i] = 0.0
        y = max(y, NEAREST_Y * dx)
        relative = ustar[i] - vel[nearest]
        un = 0.0
        for a in range(dim):
            un += relative[a] * out[a]
        tangential = relative - un * out
        speed = np.sqrt(np.sum(tangential * tangential))
        if speed == 0.0:
            continue
        u_tau = friction_velocity(speed, y, nu, roughness)
        slow = min(dt * u_tau * u_tau / dx, speed)
        for a in range(dim):
            ustar[i, a] -= slow * tangential[a] / speed
        u_taus[i] = u_tau
    return u_taus


class WallFriction(Effect):
    name = "wall_friction"

    def __init__(self, scene: Scene, particles: ParticleSet | None = None) -> None:
        self.dx = scene.dx
        # The wall layer's viscosity is water's, also in a scene without the viscous term.
        self.nu = scene.nu or WATER_NU
        self.roughness = scene.effects.wall_friction.roughness
        self.layer = scene.effects.wall_friction.wall_layer
        self._u_tau_max = 0.0
        self._nu_t_max = 0.0

    def predict(self, sim: Simulation, ctx: StepContext) -> None:
        nb_ = ctx.nbrs
        u_tau = apply_friction(ctx.ustar, ctx.vel, ctx.pos, ctx.is_fluid, nb_.indptr, nb_.nbr,
                               nb_.fij, self.dx, self.nu, self.roughness, ctx.dt)
        self._u_tau_max = float(u_tau.max(initial=0.0))
        if not self.layer:
            return
        # The turbulence of the wall layer carries the stress up through the depth.
        nu_t = parabolic_eddy_viscosity(ctx.pos, ctx.is_fluid, ctx.free, u_tau, self.dx, KAPPA,
                                        NEAREST_Y * self.dx)
        self._nu_t_max = float(nu_t.max(initial=0.0))
        if self._nu_t_max > 0.0:
            term = vector_laplacian(ctx.pos, ctx.vel, nu_t, nb_.indptr, nb_.nbr, nb_.fij,
                                    sim.volume, sim.eta2)
            ctx.ustar[ctx.is_fluid] += ctx.dt * term[ctx.is_fluid]

    def values(self, sim: Simulation) -> dict[str, float]:
        layer = {"wall_eddy_viscosity_max": self._nu_t_max} if self.layer else {}
        return {"friction_velocity_max": self._u_tau_max, **layer}
