"""Free-surface detection (engine.free_surface): the outermost row of water is surface, and
disorder inside the water is not, although it lowers the density as much."""

import numpy as np
import pytest

from engine.free_surface import SCAN_FROM, detect, fluid_fraction
from engine.neighbours import CellGrid, find_neighbours
from engine.simulation import lattice_density

DX = 0.01
BETA = 0.95
ROWS = 8  # lattice rows of water; its surface is the plane z = ROWS dx
JUMBLED_ROWS = 12


def _lattice(dim: int, width: int = 12, rows: int = ROWS) -> np.ndarray:
    axes = [np.arange(width)] * (dim - 1) + [np.arange(rows)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, dim)
    return (grid + 0.5) * DX


def _free(pos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Detection, and the fluid fraction it starts from, with fluid only (no walls): the
    box's sides and bottom are surfaces too."""
    dim = pos.shape[1]
    n = len(pos)
    grid = CellGrid.covering(pos.min(0), pos.max(0), 3 * DX)
    no_walls = np.zeros(n, dtype=bool)
    nbrs = find_neighbours(pos, grid, DX, 1000.0 * DX**dim, no_walls)
    rho_lattice = lattice_density(dim, DX, DX, 1000.0)
    free = detect(pos, nbrs.rho, nbrs.rho_wall, ~no_walls, BETA, rho_lattice, nbrs.indptr,
                  nbrs.nbr, nbrs.fij, np.zeros(n), DX)
    return free, fluid_fraction(nbrs.rho, nbrs.rho_wall, rho_lattice)


def _middle(pos: np.ndarray, margin: float) -> np.ndarray:
    """Particles more than margin from the box's sides and bottom, and from its top."""
    lo, hi = pos.min(0), pos.max(0)
    return np.all((pos > lo + margin) & (pos < hi - margin), axis=1)


@pytest.mark.parametrize("dim", [2, 3])
def test_the_top_row_is_the_surface_and_the_rows_under_it_are_not(dim: int) -> None:
    pos = _lattice(dim)
    free, _ = _free(pos)
    central = np.all(np.abs(pos[:, :-1] - pos[:, :-1].mean(0)) < 3 * DX, axis=1)
    top = central & np.isclose(pos[:, -1], (ROWS - 0.5) * DX)
    below = central & (pos[:, -1] < (ROWS - 1) * DX) & (pos[:, -1] > 3 * DX)
    assert free[top].all()
    assert not free[below].any()


def test_a_gap_inside_the_water_is_not_surface() -> None:
    # In 3-D the particles beside a missing one have 0.93 of the lattice's density, under
    # beta: the density alone flags them, but water lies beyond the gap. (In 2-D they have
    # 0.88, under SCAN_FROM, and stay surface: a deeper gap is let close as a surface.)
    dim = 3
    pos = _lattice(dim)
    gap = np.argmin(np.linalg.norm(pos - pos.mean(0), axis=1))
    centre = pos[gap]
    pos = np.delete(pos, gap, axis=0)
    beside = np.linalg.norm(pos - centre, axis=1) < 1.01 * DX
    assert beside.sum() == 2 * dim
    free, theta = _free(pos)
    assert (theta[beside] < BETA).all()
    assert not free[beside].any()


def _jumbled(dim: int, amplitude: float) -> tuple[np.ndarray, np.ndarray]:
    """A lattice 16 wide and 12 deep, each particle moved by up to amplitude dx each way."""
    lattice = _lattice(dim, 16, JUMBLED_ROWS)
    rng = np.random.default_rng(1)
    return lattice, lattice + rng.uniform(-amplitude, amplitude, lattice.shape) * DX


@pytest.mark.parametrize("dim", [2, 3])
def test_jumbled_water_is_not_surface(dim: int) -> None:
    lattice, pos = _jumbled(dim, 0.15)
    free, theta = _free(pos)
    inner = _middle(lattice, 3 * DX)
    assert (theta[inner] < BETA).mean() > 0.05  # the density alone flags some
    assert theta[inner].min() >= SCAN_FROM
    assert not free[inner].any()


@pytest.mark.parametrize("dim", [2, 3])
def test_the_top_of_ruffled_water_is_surface(dim: int) -> None:
    lattice, pos = _jumbled(dim, 0.15)
    central = np.all(np.abs(lattice[:, :-1] - lattice[:, :-1].mean(0)) < 5 * DX, axis=1)
    top = central & np.isclose(lattice[:, -1], (JUMBLED_ROWS - 0.5) * DX)
    assert _free(pos)[0][top].all()
