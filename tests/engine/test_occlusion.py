"""engine.occlusion: fluid pairs on the two sides of a wall thinner than the kernel support
leave the neighbour list, in both rows and in both densities; pairs beside a wall, in a
corner or with no wall near them stay."""

import numpy as np

from engine.kernel import kernel
from engine.neighbours import CellGrid, find_neighbours
from engine.occlusion import drop_pairs_across_walls
from engine.walls import AHEAD

DX = 0.01
H = 1.2 * DX
MASS = 1000.0 * DX * DX


def _lists(fluid: list[tuple[float, float]], wall: list[tuple[float, float]]):
    pos = np.array([*fluid, *wall])
    is_fluid = np.zeros(len(pos), dtype=bool)
    is_fluid[: len(fluid)] = True
    nbrs = find_neighbours(pos, CellGrid.covering(pos.min(0), pos.max(0), 3 * H), H, MASS,
                           ~is_fluid)
    return pos, is_fluid, nbrs, drop_pairs_across_walls(nbrs, pos, is_fluid, H, MASS, DX,
                                                        AHEAD * DX)


def _factors(nbrs, i: int) -> dict[int, float]:
    """Row i of the list: neighbour -> kernel factor."""
    row = slice(int(nbrs.indptr[i]), int(nbrs.indptr[i + 1]))
    return dict(zip(nbrs.nbr[row].tolist(), nbrs.fij[row].tolist(), strict=True))


def _row(nbrs, i: int) -> set[int]:
    return set(_factors(nbrs, i))


def _levee(rows: int = 9) -> list[tuple[float, float]]:
    """A wall one particle thick, its centres on x = 0 (faces at -dx/2 and dx/2)."""
    return [(0.0, (k - rows // 2) * DX) for k in range(rows)]


def test_a_pair_across_a_levee_one_spacing_thick_is_dropped_from_both_rows() -> None:
    # Both fluid centres a spacing from the levee's centres, 2 dx apart: within the support.
    pos, is_fluid, before, after = _lists([(-DX, 0.0), (DX, 0.0)], _levee())
    assert 1 in _row(before, 0) and 0 in _row(before, 1)
    assert 1 not in _row(after, 0) and 0 not in _row(after, 1)
    assert _row(after, 0) == _row(before, 0) - {1}
    w = MASS * kernel(2 * DX, H, 2)
    np.testing.assert_allclose(after.rho[:2], before.rho[:2] - w, rtol=1e-12)
    np.testing.assert_array_equal(after.rho_wall, before.rho_wall)
    # The kernel factors of the kept pairs travel with them.
    for i in range(len(pos)):
        kept = _factors(after, i)
        assert kept == {j: f for j, f in _factors(before, i).items() if j in kept}


def test_a_slanted_pair_across_the_levee_is_dropped_and_one_over_its_top_kept() -> None:
    levee = [(0.0, -k * DX) for k in range(6)]  # top particle at y = 0: top face at dx/2
    # (-dx, -dx) to (dx, -2 dx): the segment crosses the levee's centre line at -1.5 dx, between
    # two of its particles. (-dx, 1.5 dx) to (dx, 1.5 dx): a spacing and a half over its top.
    _, _, before, after = _lists([(-DX, -DX), (DX, -2 * DX), (-DX, 1.5 * DX), (DX, 1.5 * DX)],
                                 levee)
    assert 1 in _row(before, 0) and 1 not in _row(after, 0)
    assert 3 in _row(after, 2)


def test_nothing_is_dropped_beside_a_floor_or_in_a_corner() -> None:
    # The lattice in a tank's corner, its walls three layers thick: no fluid lies behind a
    # wall, so the list comes back as it was (the same object: nothing is copied).
    fluid = [((i + 0.5) * DX, (j + 0.5) * DX) for i in range(5) for j in range(5)]
    floor = [((i + 0.5) * DX, -(j + 0.5) * DX) for i in range(-3, 5) for j in range(3)]
    side = [(-(i + 0.5) * DX, (j + 0.5) * DX) for i in range(3) for j in range(5)]
    _, _, before, after = _lists(fluid, floor + side)
    assert after is before


def test_a_pair_close_along_a_wall_is_kept_even_pressed_against_it() -> None:
    # Two particles 0.8 dx from a floor's centres (pushed 0.2 dx into the lattice spacing),
    # 2 dx apart along it: the segment passes 0.8 dx from the floor, beyond AHEAD, and neither
    # lies under the floor's top layer.
    floor = [((i - 4) * DX, -(j + 1) * DX) for i in range(9) for j in range(3)]
    _, _, before, after = _lists([(-DX, -0.2 * DX), (DX, -0.2 * DX)], floor)
    assert after is before


def test_a_pair_through_the_middle_of_a_3d_wall_cell_is_dropped() -> None:
    # A plane wall one particle thick (centres on x = 0, a dx x dx lattice in y and z); the
    # segment crosses it square on through the centre of a square of four wall particles,
    # 0.71 dx from each: the farthest a line through such a wall can be from all of them.
    wall = [(0.0, j * DX, k * DX) for j in range(-4, 5) for k in range(-4, 5)]
    pos = np.array([(-DX, 0.5 * DX, 0.5 * DX), (DX, 0.5 * DX, 0.5 * DX), *wall])
    is_fluid = np.zeros(len(pos), dtype=bool)
    is_fluid[:2] = True
    before = find_neighbours(pos, CellGrid.covering(pos.min(0), pos.max(0), 3 * H), H,
                             MASS * DX, ~is_fluid)
    after = drop_pairs_across_walls(before, pos, is_fluid, H, MASS * DX, DX, AHEAD * DX)
    assert 1 in _row(before, 0) and 1 not in _row(after, 0) and 0 not in _row(after, 1)
