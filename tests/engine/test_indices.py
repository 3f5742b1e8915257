"""The neighbour lists reach the kernels unsigned (engine.indices) for speed alone: a step gives
the same numbers bit for bit with the signed arrays of the same values."""

import numpy as np
import pytest

import engine.neighbours
from engine.neighbours import CellGrid, Neighbours
from engine.particles import build_particles
from engine.simulation import Simulation, State
from engine.validation import cases


def _two_particles() -> Neighbours:
    pos = np.array([[0.0, 0.0], [0.01, 0.0]])
    grid = CellGrid.covering(pos.min(0), pos.max(0), 0.03)
    return engine.neighbours.find_neighbours(pos, grid, 0.01, 1.0, np.zeros(2, dtype=bool))


def _column_after(steps: int) -> Simulation:
    scene = cases.dam_break_scene(2, 10)
    particles = build_particles(scene)
    sim = Simulation(scene, State.at_rest(particles), alpha=0.0, particles=particles)
    for _ in range(steps):
        sim.step()
    return sim


def test_the_search_hands_out_unsigned_indices() -> None:
    nbrs = _two_particles()
    assert (nbrs.indptr.dtype, nbrs.nbr.dtype) == (np.uint64, np.uint32)
    assert (nbrs.indptr.tolist(), nbrs.nbr.tolist()) == ([0, 2, 4], [0, 1, 0, 1])


def test_signed_indices_give_the_same_steps_bit_for_bit(monkeypatch: pytest.MonkeyPatch) -> None:
    unsigned = _column_after(20).state
    monkeypatch.setattr(engine.neighbours, "unsigned", lambda index: index)
    patched = _two_particles()
    assert (patched.indptr.dtype, patched.nbr.dtype) == (np.int64, np.int32)
    signed = _column_after(20).state
    assert signed.time == unsigned.time
    for name in ("position", "velocity", "pressure"):
        np.testing.assert_array_equal(getattr(signed, name), getattr(unsigned, name))
