"""engine.watchdog: which snapshot a rollback goes back to."""

import math

import pytest

from engine import load_scene
from engine.errors import SimulationError
from engine.particles import build_particles
from engine.simulation import Simulation, State
from engine.watchdog import Watchdog

from .conftest import tank

BAD = {"max_speed": math.inf, "density_error_max": 0.0, "n_outside": 0, "time": 1.0}


def _sim() -> Simulation:
    scene = load_scene(tank(2, width=0.05, depth=0.025, dx=0.005))
    return Simulation(scene, State.at_rest(build_particles(scene)), alpha=0.0)


def _advance(sim: Simulation, steps: int) -> None:
    for _ in range(steps):
        sim.step()


def test_a_rollback_goes_back_to_the_older_of_the_last_two_snapshots() -> None:
    # The last snapshot may already hold a growing blow-up (docstring of engine.watchdog).
    sim, watchdog = _sim(), Watchdog(speed_limit=10.0)
    times = []
    for _ in range(3):
        _advance(sim, 2)
        watchdog.snapshot(sim, extra=sim.state.step)
        times.append(sim.state.time)
    _advance(sim, 1)
    assert not watchdog.after_step(sim, BAD)
    assert sim.state.time == times[1] and watchdog.restored == 4
    assert sim.dt_scale == 0.5
    assert watchdog.events[0]["rolled_back_to"] == times[1]
    # Only that snapshot is left: a second rollback goes back to it again.
    _advance(sim, 3)
    assert not watchdog.after_step(sim, BAD)
    assert sim.state.time == times[1] and sim.dt_scale == 0.25


def test_a_barrier_snapshot_is_never_gone_back_past() -> None:
    # A checkpoint written to disk is a barrier: the run never rolls back behind it.
    sim, watchdog = _sim(), Watchdog(speed_limit=10.0, max_rollbacks=1)
    watchdog.snapshot(sim)
    _advance(sim, 2)
    watchdog.snapshot(sim, barrier=True)
    at_barrier = sim.state.time
    _advance(sim, 2)
    assert not watchdog.after_step(sim, BAD)
    assert sim.state.time == at_barrier
    with pytest.raises(SimulationError, match="non-finite values .after 1 rollbacks"):
        watchdog.after_step(sim, BAD)
