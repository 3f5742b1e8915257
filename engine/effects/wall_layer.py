"""The eddy viscosity that carries the wall's shear through the depth of the water (part of the
wall-friction effect, engine.effects.wall_friction).

The law of the wall slows the first row of water (wall_friction.apply_friction). In the
laboratory the turbulence of the boundary layer mixes that loss of momentum up through the
depth; in the engine only the laminar viscosity coupled the rows above, so at fine spacings
the first row was held back while the water over it slid on (the Martin & Moyce front ran
further ahead of the laboratory's as dx fell, docs/engine.md). The wall layer of open-channel
flow has the parabolic eddy viscosity (Rodi 1980; Nezu & Nakagawa 1993)
    nu_t = kappa u_tau y (1 - y / h),
which with a constant-stress layer near the wall is the log law's; y is the distance from the
wall's face, h the depth of the water there, u_tau the friction velocity of the wall. Here y
is the distance to the nearest wall particle less dx / 2 (at least y_min, as for the stress),
h = y + the distance to the nearest free-surface particle + dx / 2 (that particle sits half a
row under the surface), and u_tau that of the nearest particle of a first row (the one
apply_friction computed from Spalding's law). kappa is von Karman's constant, the law of the
wall's; no constant is fitted to a case. It enters the predictor through the viscous operator
(engine.operators.vector_laplacian, pair viscosity (nu_i + nu_j) / 2), so it only dissipates.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


def parabolic_eddy_viscosity(pos: np.ndarray, is_fluid: np.ndarray, free: np.ndarray,
                             u_tau: np.ndarray, dx: float, kappa: float,
                             y_min: float) -> np.ndarray:
    """nu_t per particle (module docstring); u_tau is apply_friction's, negative outside the
    first rows. Zero on walls, and everywhere if no first row or no free surface exists."""
    nu_t = np.zeros(len(pos))
    first = is_fluid & (u_tau >= 0.0)
    surface = is_fluid & free
    if not first.any() or not surface.any():  # no first row also means no wall
        return nu_t
    fluid = np.flatnonzero(is_fluid)
    water = pos[fluid]
    to_wall, _ = cKDTree(pos[~is_fluid]).query(water)
    y = np.maximum(to_wall - 0.5 * dx, y_min)
    to_surface, _ = cKDTree(pos[surface]).query(water)
    depth = y + to_surface + 0.5 * dx
    _, nearest = cKDTree(pos[first]).query(water)
    nu_t[fluid] = kappa * u_tau[first][nearest] * y * np.clip(1.0 - y / depth, 0.0, None)
    return nu_t
