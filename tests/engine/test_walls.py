"""The contact stop of engine.walls: fluid touching a wall loses only its motion into it."""

import numpy as np
import pytest

from engine.walls import CONTACT, stop_at_contact

DX = 0.01


def _csr(pos: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Brute-force neighbour rows (self included), as engine.neighbours lays them out."""
    d = np.linalg.norm(pos[:, None] - pos[None], axis=2)
    rows = [np.flatnonzero(r < radius) for r in d]
    indptr = np.concatenate([[0], np.cumsum([len(r) for r in rows])])
    return indptr, np.concatenate(rows)


def _stop(fluid: list[float], velocity: list[float]) -> np.ndarray:
    """One fluid particle in the corner of a floor (y = -dx/2) and a side wall (x = -dx/2)."""
    floor = [((k + 0.5) * DX, -0.5 * DX) for k in range(-1, 4)]
    side = [(-0.5 * DX, (k + 0.5) * DX) for k in range(4)]
    pos = np.array([fluid, *floor, *side])
    is_fluid = np.zeros(len(pos), dtype=bool)
    is_fluid[0] = True
    vel = np.zeros_like(pos)
    vel[0] = velocity
    indptr, nbr = _csr(pos, 3 * DX)
    stop_at_contact(vel, np.zeros_like(vel), pos, is_fluid, indptr, nbr, CONTACT * DX)
    return vel[0]


def test_a_particle_on_the_lattice_is_not_in_contact() -> None:
    # At rest the nearest wall particle is exactly dx away.
    np.testing.assert_array_equal(_stop([1.5 * DX, 0.5 * DX], [0.3, -1.0]), [0.3, -1.0])


def test_the_motion_into_the_floor_is_removed_and_along_it_kept() -> None:
    np.testing.assert_allclose(_stop([1.5 * DX, 0.35 * DX], [0.3, -1.0]), [0.3, 0.0],
                               atol=1e-12)


def test_a_particle_leaving_the_wall_keeps_its_velocity() -> None:
    np.testing.assert_array_equal(_stop([1.5 * DX, 0.35 * DX], [0.3, 1.0]), [0.3, 1.0])


@pytest.mark.parametrize("velocity", [[-1.0, -1.0], [-0.2, -1.0], [-1.0, 0.1]])
def test_in_a_corner_no_motion_into_either_wall_is_left(velocity: list[float]) -> None:
    # 0.86 dx from the nearest floor and side-wall particles, whose directions are 110 degrees
    # apart: one removal adds some approach to the other; the sweeps leave none.
    p = np.array([0.35 * DX, 0.35 * DX])
    v = _stop(list(p), velocity)
    for wall in ([0.5 * DX, -0.5 * DX], [-0.5 * DX, 0.5 * DX]):
        assert np.dot(v, np.array(wall) - p) <= 1e-9 * np.linalg.norm(velocity)
    assert np.linalg.norm(v) <= np.linalg.norm(velocity)
