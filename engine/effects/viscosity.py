"""The viscosity effect: the predictor's nu lap u term, laminar or with a Smagorinsky
sub-particle-scale eddy viscosity (the SPS model of Gotoh, Shibahara & Sakai 2001, as in
Lo & Shao 2002's ISPH): nu_t = (C_s dx)^2 |S|, |S| = sqrt(2 S:S) with S the strain rate.

Both use engine.operators.vector_laplacian with the pair viscosity (nu_i + nu_j) / 2, so it
stays symmetric and dissipative. Its viscous time-step bound is not added: for the tsunami
scales it is far above the CFL bound ((0.12 * 4 m)^2 * 2.5 1/s = 0.6 m^2/s gives 3 s at
dx = 4 m, against a CFL step of 0.1 s).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numba as nb
import numpy as np

from engine.effects import Effect, StepContext
from engine.operators import vector_laplacian

if TYPE_CHECKING:
    from engine.particles import ParticleSet
    from engine.scene import Scene
    from engine.simulation import Simulation


@nb.njit(cache=True, parallel=True)
def strain_rate_magnitude(pos, vel, water, indptr, nbr, fij, volume):
    """|S|_i = sqrt(2 S_ab S_ab), S = (grad u + grad u^T) / 2 from the SPH velocity gradient
    grad u_i = sum_j V (u_j - u_i) (x) grad_i W_ij over water neighbours."""
    n, dim = pos.shape
    out = np.zeros(n)
    for i in nb.prange(n):
        if not water[i]:
            continue
        g = np.zeros((dim, dim))
        for k in range(indptr[i], indptr[i + 1]):
            j = nbr[k]
            if not water[j] or j == i:
                continue
            for a in range(dim):
                du = vel[j, a] - vel[i, a]
                for b in range(dim):
                    g[a, b] += volume * du * fij[k] * (pos[i, b] - pos[j, b])
        s2 = 0.0
        for a in range(dim):
            for b in range(dim):
                sab = 0.5 * (g[a, b] + g[b, a])
                s2 += sab * sab
        out[i] = np.sqrt(2.0 * s2)
    return out


class Viscosity(Effect):
    name = "viscosity"

    def __init__(self, scene: Scene, particles: ParticleSet | None = None) -> None:
        spec = scene.effects.viscosity
        self.nu = spec.nu
        self.sps = spec.model == "sps"
        self.cs_dx2 = (spec.smagorinsky * scene.dx) ** 2
        self._nu_t_max = 0.0

    def predict(self, sim: Simulation, ctx: StepContext) -> None:
        nb_ = ctx.nbrs
        if self.sps:
            strain = strain_rate_magnitude(ctx.pos, ctx.vel, ctx.is_fluid, nb_.indptr, nb_.nbr,
                                           nb_.fij, sim.volume)
            nu = self.nu + self.cs_dx2 * strain
            self._nu_t_max = float(self.cs_dx2 * strain.max(initial=0.0))
        else:
            nu = np.full(ctx.n, self.nu)
        term = vector_laplacian(ctx.pos, ctx.vel, nu, nb_.indptr, nb_.nbr, nb_.fij, sim.volume,
                                sim.eta2)
        ctx.ustar[ctx.is_fluid] += ctx.dt * term[ctx.is_fluid]

    def values(self, sim: Simulation) -> dict[str, float]:
        return {"eddy_viscosity_max": self._nu_t_max} if self.sps else {}
