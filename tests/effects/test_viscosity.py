"""The viscosity effect: the SPS strain rate on known fields, and its eddy viscosity."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from engine.effects.viscosity import strain_rate_magnitude
from engine.neighbours import CellGrid, find_neighbours
from engine.operators import vector_laplacian
from engine.runner import run


def _lattice(dx: float, n: int) -> np.ndarray:
    axis = (np.arange(n) + 0.5) * dx
    xx, yy = np.meshgrid(axis, axis, indexing="ij")
    return np.stack([xx.ravel(), yy.ravel()], axis=1)


def _neighbours(pos: np.ndarray, h: float):
    grid = CellGrid.covering(pos.min(axis=0), pos.max(axis=0), 3 * h)
    return find_neighbours(pos, grid, h, 1.0, np.zeros(len(pos), dtype=bool))


@pytest.mark.parametrize("gamma", [0.5, 3.0])
def test_strain_rate_of_simple_shear_is_the_shear_rate(gamma):
    # u = (gamma y, 0): S_xy = gamma / 2, |S| = sqrt(2 S:S) = gamma; interior of a lattice
    # (full kernel support), to the SPH gradient's discretisation error.
    dx = 0.01
    pos = _lattice(dx, 24)
    vel = np.stack([gamma * pos[:, 1], np.zeros(len(pos))], axis=1)
    nb = _neighbours(pos, dx)
    fluid = np.ones(len(pos), dtype=bool)
    s = strain_rate_magnitude(pos, vel, fluid, nb.indptr, nb.nbr, nb.fij, dx * dx)
    inner = np.all((pos > 4 * dx) & (pos < 20 * dx), axis=1)
    assert s[inner] == pytest.approx(gamma, rel=0.01)


def test_variable_viscosity_term_conserves_momentum_and_is_linear_in_nu():
    # The pair form (nu_i + nu_j) / 2 is antisymmetric in i, j: the viscous forces of a
    # closed set of particles sum to zero for any nu field; and it is nu lap u for constant nu.
    dx = 0.01
    pos = _lattice(dx, 16)
    rng = np.random.default_rng(3)
    vel = rng.normal(size=pos.shape)
    nb = _neighbours(pos, dx)
    eta2 = 0.01 * dx * dx
    nu = rng.uniform(1e-6, 1e-2, size=len(pos))
    term = vector_laplacian(pos, vel, nu, nb.indptr, nb.nbr, nb.fij, dx * dx, eta2)
    assert np.abs(term.sum(axis=0)).max() < 1e-9 * np.abs(term).sum()
    ones = np.ones(len(pos))
    lap = vector_laplacian(pos, vel, ones, nb.indptr, nb.nbr, nb.fij, dx * dx, eta2)
    const = vector_laplacian(pos, vel, 2e-3 * ones, nb.indptr, nb.nbr, nb.fij, dx * dx, eta2)
    assert np.allclose(const, 2e-3 * lap, rtol=1e-12, atol=1e-15)


def test_sps_eddy_viscosity_follows_the_collapse_of_a_column(tmp_path):
    # A collapsing column shears: nu_t = (C_s dx)^2 |S| must be positive and bounded by
    # (C_s dx)^2 times a strain rate of the order of the free-fall speed over dx.
    scene = {"dimensions": 2, "domain": {"min": [0, 0], "max": [0.2, 0.15]},
             "fluid": {"boxes": [{"min": [0, 0], "max": [0.05, 0.1]}]}, "dx": 0.005,
             "duration": 0.05, "alpha": 0.0, "effects": {"viscosity": {"model": "sps"}},
             "outputs": {"images": False}}
    result = run(scene, tmp_path)
    with h5py.File(result.files["result.h5"]) as f:
        nu_t = f["diagnostics/eddy_viscosity_max"][:]
    assert nu_t[-1] > 0
    cs_dx2 = (0.12 * 0.005) ** 2
    assert nu_t.max() < cs_dx2 * 10 * np.sqrt(2 * 9.81 * 0.1) / 0.005
