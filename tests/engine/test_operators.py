"""SPH operators on a lattice: exact to discretisation error on linear and quadratic fields;
the PPE solves a known problem with both solvers."""

import numpy as np
import pytest

from engine.neighbours import CellGrid, find_neighbours
from engine.operators import (
    divergence,
    gradient_difference,
    pressure_acceleration,
    scalar_laplacian,
)
from engine.ppe.assemble import DIRICHLET, UNKNOWN, assemble
from engine.ppe.solve import PressureSolver


def lattice(dim: int, n: int, dx: float) -> np.ndarray:
    axis = (np.arange(n) + 0.5) * dx
    grids = np.meshgrid(*([axis] * dim), indexing="ij")
    return np.stack([g.ravel() for g in grids], axis=1)


def setup(dim: int, n: int = 14, dx: float = 0.01, h_over_dx: float = 1.0):
    pos = lattice(dim, n, dx)
    h = h_over_dx * dx
    grid = CellGrid.covering(pos.min(0), pos.max(0), 3 * h)
    nb = find_neighbours(pos, grid, h, 1000.0 * dx**dim, np.zeros(len(pos), bool))
    margin = 3 * h
    inner = np.all((pos > margin) & (pos < n * dx - margin), axis=1)
    return pos, nb, dx**dim, h, inner


@pytest.mark.parametrize("dim", [2, 3])
def test_laplacian_of_quadratic(dim: int) -> None:
    pos, nb, vol, h, inner = setup(dim, n=14 if dim == 2 else 10)
    f = np.sum(pos**2, axis=1)
    lap = scalar_laplacian(pos, f, nb.indptr, nb.nbr, nb.fij, vol, 0.01 * h * h)
    # Exact value 2 d; the Morris form on a lattice with eta^2 = 0.01 h^2 is within 1 %.
    np.testing.assert_allclose(lap[inner], 2.0 * dim, rtol=0.01)


@pytest.mark.parametrize("dim", [2, 3])
def test_divergence_and_gradient_of_linear_fields(dim: int) -> None:
    pos, nb, vol, h, inner = setup(dim, n=14 if dim == 2 else 10)
    coeffs = np.arange(1.0, dim + 1.0)
    u = pos * coeffs
    fluid = np.ones(len(pos), bool)
    div = divergence(pos, u, nb.indptr, nb.nbr, nb.fij, vol, fluid, np.zeros(len(pos)))
    np.testing.assert_allclose(div[inner], coeffs.sum(), rtol=2e-3)
    g = np.array([3.0, -2.0, 0.5][:dim])
    grad = gradient_difference(pos, pos @ g, nb.indptr, nb.nbr, nb.fij, vol)
    np.testing.assert_allclose(grad[inner], np.broadcast_to(g, grad[inner].shape), rtol=2e-3)


def test_corrected_gradient_is_exact_on_a_truncated_support() -> None:
    # Linear pressure on a block: at the block's faces the support is cut in half, and the
    # kernel-corrected gradient must still give the exact gradient. (In the corners a quarter
    # of the support is left, the correction matrix is ill-conditioned and the plain sum is
    # used, as for a splash: those particles are not checked.)
    pos, nb, vol, h, _ = setup(2, n=12)
    near_face = (pos < 3 * h) | (pos > 12 * 0.01 - 3 * h)
    not_corner = near_face.sum(axis=1) < 2
    g = np.array([0.0, -9810.0])
    p = 5000.0 + pos @ g
    fluid = np.ones(len(pos), bool)
    acc = pressure_acceleration(pos, p, nb.indptr, nb.nbr, nb.fij, vol, fluid,
                                np.zeros(2), 1000.0, np.zeros(len(pos), bool))
    acc = acc[not_corner]
    np.testing.assert_allclose(acc, np.broadcast_to(-g / 1000.0, acc.shape), atol=1e-9)


@pytest.mark.parametrize("method", ["amg", "cg"])
def test_ppe_solves_a_known_problem(method: str) -> None:
    # p = x^2 + y^2 with Dirichlet values on a border three spacings wide and lap p = 4 inside.
    pos, nb, vol, h, inner = setup(2, n=30)
    exact = np.sum(pos**2, axis=1)
    role = np.where(inner, UNKNOWN, DIRICHLET).astype(np.int8)
    source = np.full(len(pos), 4.0)
    matrix, rhs = assemble(pos, nb.indptr, nb.nbr, nb.fij, source, role, exact, np.zeros(2),
                           np.zeros(len(pos), bool), vol, 0.01 * h * h)
    np.testing.assert_allclose((matrix - matrix.T).toarray(), 0.0, atol=1e-9)
    p, stats = PressureSolver(method, rtol=1e-10).solve(matrix, rhs, np.zeros(len(pos)))
    assert stats.residual < 1e-9
    err = np.abs(p - exact)[inner].max() / exact.max()
    assert err < 2e-3
