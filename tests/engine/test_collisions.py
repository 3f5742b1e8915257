"""The fluid contact stop (engine.collisions): pairs of fluid particles nearer than the contact
distance stop approaching each other, momentum kept, kinetic energy never gained."""

import numpy as np

from engine.collisions import stop_fluid_contacts

DX = 0.01
LIMIT = 0.9 * DX


def _all_pairs(n: int) -> tuple[np.ndarray, np.ndarray]:
    """A CSR neighbour list in which every particle sees every other (and itself)."""
    indptr = np.arange(0, n * n + 1, n, dtype=np.int64)
    return indptr, np.tile(np.arange(n, dtype=np.int32), n)


def _kinetic(vel: np.ndarray) -> float:
    return float(0.5 * np.sum(vel * vel))


def test_an_approaching_pair_in_contact_loses_only_its_approach() -> None:
    pos = np.array([[0.0, 0.0], [0.3 * DX, 0.4 * DX]])  # 0.5 dx apart
    vel = np.array([[1.0, 2.0], [-0.5, 0.25]])
    before = vel.copy()
    indptr, nbr = _all_pairs(2)
    assert stop_fluid_contacts(vel, pos, np.ones(2, bool), indptr, nbr, LIMIT) == 1
    n = (pos[1] - pos[0]) / np.linalg.norm(pos[1] - pos[0])
    t = np.array([-n[1], n[0]])
    np.testing.assert_allclose((vel[0] - vel[1]) @ n, 0.0, atol=1e-14)  # no approach left
    np.testing.assert_allclose((vel[0] - vel[1]) @ t, (before[0] - before[1]) @ t)  # slip kept
    np.testing.assert_allclose(vel.sum(axis=0), before.sum(axis=0))  # momentum kept
    assert _kinetic(vel) < _kinetic(before)


def test_pairs_apart_receding_or_with_a_wall_are_left_alone() -> None:
    pos = np.array([[0.0, 0.0], [0.95 * DX, 0.0],  # approaching, beyond the contact
                    [0.0, 0.1], [0.5 * DX, 0.1],  # in contact, receding
                    [0.0, 0.2], [0.5 * DX, 0.2]])  # in contact, approaching a wall particle
    vel = np.array([[1.0, 0.0], [-1.0, 0.0], [-1.0, 0.0], [1.0, 0.0], [1.0, 0.0], [0.0, 0.0]])
    before = vel.copy()
    fluid = np.array([True, True, True, True, True, False])
    indptr, nbr = _all_pairs(6)
    assert stop_fluid_contacts(vel, pos, fluid, indptr, nbr, LIMIT) == 1  # the receding pair
    np.testing.assert_array_equal(vel, before)


def test_a_row_squeezed_together_stops_closing_in() -> None:
    # Five particles 0.6 dx apart with a converging velocity field: after the sweeps no pair
    # in contact approaches, and the row's momentum is what it was.
    rng = np.random.default_rng(3)
    pos = np.column_stack([np.arange(5) * 0.6 * DX, rng.uniform(-0.05, 0.05, 5) * DX])
    vel = np.column_stack([-np.linspace(-1.0, 1.0, 5), rng.uniform(-0.1, 0.1, 5)])
    before = vel.copy()
    indptr, nbr = _all_pairs(5)
    stop_fluid_contacts(vel, pos, np.ones(5, bool), indptr, nbr, LIMIT)
    for i in range(5):
        for j in range(i + 1, 5):
            r = pos[j] - pos[i]
            if r @ r < LIMIT**2:
                assert (vel[i] - vel[j]) @ r <= 1e-6 * np.linalg.norm(r) * 2.0  # RTOL x speeds
    np.testing.assert_allclose(vel.sum(axis=0), before.sum(axis=0), atol=1e-14)
    assert _kinetic(vel) < _kinetic(before)
