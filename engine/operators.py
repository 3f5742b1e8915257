"""SPH operators as sums over a neighbour CSR list (method.md, "Operators").

All use particle volumes V = m / rho0 (uniform mass): this keeps the Laplacian weights
symmetric, so the assembled PPE matrix is symmetric (method.md), at the cost of a difference
of order of the density error (< 1 %) against the 1/rho_i forms.
Conventions: r_ij = x_i - x_j, grad_i W_ij = F_ij r_ij with F_ij = (1/r) dW/dr <= 0.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from engine.neighbours import dist2
from engine.walls import mirror_jump


@nb.njit(cache=True, inline="always")
def laplacian_weight(fij: float, r2: float, volume: float, eta2: float) -> float:
    """Morris weight c_ij >= 0 such that <lap f>_i = sum_j c_ij (f_j - f_i)."""
    return -2.0 * volume * fij * r2 / (r2 + eta2)


@nb.njit(cache=True, parallel=True)
def vector_laplacian(pos, field, weight, indptr, nbr, fij, volume, eta2):
    """sum_j c_ij (w_i + w_j) / 2 (u_j - u_i): <lap u>_i for w = 1, the viscous term
    <div (nu grad u)>_i for w = nu (pairwise symmetric, so it conserves momentum)."""
    n, dim = pos.shape
    out = np.zeros((n, dim))
    for i in nb.prange(n):
        for k in range(indptr[i], indptr[i + 1]):
            j = nbr[k]
            if j == i:
                continue
            r2 = dist2(pos, i, j)
            c = laplacian_weight(fij[k], r2, volume, eta2) * 0.5 * (weight[i] + weight[j])
            for a in range(dim):
                out[i, a] += c * (field[j, a] - field[i, a])
    return out


@nb.njit(cache=True, parallel=True)
def scalar_laplacian(pos, field, indptr, nbr, fij, volume, eta2):
    """<lap f>_i for a scalar field (used by tests and diagnostics; the PPE assembles the
    same weights into a matrix)."""
    n, dim = pos.shape
    out = np.zeros(n)
    for i in nb.prange(n):
        acc = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            j = nbr[k]
            if j == i:
                continue
            r2 = dist2(pos, i, j)
            acc += laplacian_weight(fij[k], r2, volume, eta2) * (field[j] - field[i])
        out[i] = acc
    return out


@nb.njit(cache=True, parallel=True)
def divergence(pos, vel, indptr, nbr, fij, volume, is_fluid, div_wall, corrected, wet):
    """<div u>_i = sum_j V (u_j - u_i) . grad_i W_ij over fluid neighbours j, plus the walls'
    part div_wall_i (engine.walls.wall_divergence). Where `corrected` (the free-surface
    unknowns), the trace of the velocity gradient with the kernel-gradient correction,
    tr(sum_j V (u_j - u_i) (x) grad_i W_ij M_i^-1) (M_i as in pressure_acceleration, wet walls
    in part): exact for a linear velocity on the truncated support, as the PPE row and the
    gradient there are for a linear pressure."""
    n, dim = pos.shape
    out = np.zeros(n)
    for i in nb.prange(n):
        if not corrected[i]:
            acc = 0.0
            for k in range(indptr[i], indptr[i + 1]):
                j = nbr[k]
                if not is_fluid[j]:
                    continue
                f = fij[k]
                for a in range(dim):
                    acc += (vel[j, a] - vel[i, a]) * f * (pos[i, a] - pos[j, a])
            out[i] = volume * acc + div_wall[i]
            continue
        g = np.zeros((dim, dim))
        m = np.zeros((dim, dim))
        for k in range(indptr[i], indptr[i + 1]):
            j = nbr[k]
            if j == i:
                continue
            weight = 1.0 if is_fluid[j] else wet[j]
            if weight == 0.0:
                continue
            f = fij[k]
            for b in range(dim):
                rb = pos[i, b] - pos[j, b]
                for c in range(dim):
                    m[b, c] -= weight * volume * f * rb * (pos[i, c] - pos[j, c])
                if is_fluid[j]:
                    for a in range(dim):
                        g[a, b] += volume * (vel[j, a] - vel[i, a]) * f * rb
        acc = 0.0
        solved = np.zeros((1, dim))
        for a in range(dim):
            # (G M^-1)_aa = (M^-1 G^T)_aa for symmetric M: solve M y = G[a, :]
            _solve_small(m, g[a].copy(), solved, 0)
            acc += solved[0, a]
        out[i] = acc + div_wall[i]
    return out


@nb.njit(cache=True, inline="always")
def _solve_small(m, b, out, i):
    """out[i] = m^{-1} b for a 2x2 or 3x3 matrix by Cramer's rule; b unchanged when m is
    ill-conditioned (an isolated or splashing particle), falling back to the plain sum."""
    dim = b.size
    if dim == 2:
        det = m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]
        if det < 0.25:
            out[i, 0], out[i, 1] = b[0], b[1]
            return
        out[i, 0] = (m[1, 1] * b[0] - m[0, 1] * b[1]) / det
        out[i, 1] = (m[0, 0] * b[1] - m[1, 0] * b[0]) / det
        return
    c00 = m[1, 1] * m[2, 2] - m[1, 2] * m[2, 1]
    c01 = m[1, 2] * m[2, 0] - m[1, 0] * m[2, 2]
    c02 = m[1, 0] * m[2, 1] - m[1, 1] * m[2, 0]
    det = m[0, 0] * c00 + m[0, 1] * c01 + m[0, 2] * c02
    if det < 0.125:
        for a in range(3):
            out[i, a] = b[a]
        return
    c10 = m[0, 2] * m[2, 1] - m[0, 1] * m[2, 2]
    c11 = m[0, 0] * m[2, 2] - m[0, 2] * m[2, 0]
    c12 = m[0, 1] * m[2, 0] - m[0, 0] * m[2, 1]
    c20 = m[0, 1] * m[1, 2] - m[0, 2] * m[1, 1]
    c21 = m[0, 2] * m[1, 0] - m[0, 0] * m[1, 2]
    c22 = m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]
    out[i, 0] = (c00 * b[0] + c10 * b[1] + c20 * b[2]) / det
    out[i, 1] = (c01 * b[0] + c11 * b[1] + c21 * b[2]) / det
    out[i, 2] = (c02 * b[0] + c12 * b[1] + c22 * b[2]) / det


@nb.njit(cache=True, parallel=True)
def pressure_acceleration(pos, p, indptr, nbr, fij, volume, is_fluid, rho_g, rho0, wet, air):
    """-(1/rho0) <grad p>_i for fluid particles:
        <grad p>_i = M_i^{-1} sum_j V (p_j - p_i) grad_i W_ij,
        M_i = -sum_j V F_ij r_ij (x) r_ij   (the identity under full support),
    the difference form with the kernel-gradient correction M_i^{-1} (Khayyer, Gotoh & Shao
    2008): exact for a linear pressure (hydrostatic, tested) on any support, so a free-surface
    particle feels the whole gradient and does not sink into the layer below.
    It replaced the symmetric form with an explicit correction, sum_j V (p_i + p_j - 2 p^n_i)
    grad_i W_ij, which is the negative adjoint of the divergence for the new pressure but lags
    by a step where sum_j V grad_i W_ij is not zero (a partly wet wall, a disordered lattice):
    the change of p_i from one step to the next then acts on u_i unseen by the PPE, and the
    linearised step had eigenvalues -1.2 to -1.8 there (benchmarks/linear_step.py), a
    period-2 growth that kicked fluid at a far wall to 1-5 m/s (docs/engine.md). The symmetric
    form had been chosen early on, when this difference form made a still tank's linearised
    step grow (spectral radius 1.077) and the tank blow up after ~300 steps; on the engine it
    now serves, the still tanks hold their 5 s (tests/engine/test_validation.py).
    Wall neighbours carry the mirrored pressure of engine.walls (p_w - p_i is the hydrostatic
    jump); dry walls count as air, partly wet ones in part. The corrector divides by rho0, as
    the PPE does."""
    n, dim = pos.shape
    out = np.zeros((n, dim))
    for i in nb.prange(n):
        if not is_fluid[i]:
            continue
        m = np.zeros((dim, dim))
        b = np.zeros(dim)
        for k in range(indptr[i], indptr[i + 1]):
            j = nbr[k]
            if j == i:
                continue
            vol = volume
            if is_fluid[j]:
                dp = p[j] - p[i]
            elif wet[j] > 0.0:
                dp = mirror_jump(pos, rho_g, i, j)
                vol = volume * wet[j]  # a partly wet wall counts in part
            else:
                continue  # a dry wall counts as air
            f = fij[k]
            s = vol * dp * f / rho0
            for a in range(dim):
                ra = pos[i, a] - pos[j, a]
                b[a] -= s * ra
                for c in range(dim):
                    m[a, c] -= vol * f * ra * (pos[i, c] - pos[j, c])
        if np.any(air[i] != 0.0):
            # A free-surface unknown: the missing part of the support (I - M) sees the air's
            # p = 0 at d / 2 along the normal, -p_i air, as the PPE's row does.
            for a in range(dim):
                ghost = 0.0
                for c in range(dim):
                    ghost += ((1.0 if a == c else 0.0) - m[a, c]) * air[i, c]
                out[i, a] = b[a] + p[i] * ghost / rho0
        else:
            _solve_small(m, b, out, i)
    return out


@nb.njit(cache=True, parallel=True)
def gradient_difference(pos, f, indptr, nbr, fij, volume):
    """Difference-form gradient sum_j V (f_j - f_i) grad_i W_ij (exact for linear fields with
    full support); used for diagnostics and tests."""
    n, dim = pos.shape
    out = np.zeros((n, dim))
    for i in nb.prange(n):
        for k in range(indptr[i], indptr[i + 1]):
            j = nbr[k]
            s = volume * (f[j] - f[i]) * fij[k]
            for a in range(dim):
                out[i, a] += s * (pos[i, a] - pos[j, a])
    return out
