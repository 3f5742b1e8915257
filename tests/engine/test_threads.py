"""A step runs on one thread below engine.threads.THREADED_FROM_PAIRS neighbour pairs, and
gives the same result on any number of threads."""

import numba
import numpy as np

from engine.particles import build_particles
from engine.simulation import Simulation, State
from engine.threads import THREADED_FROM_PAIRS, threads_for, using_threads
from engine.validation import cases


def _column() -> Simulation:
    scene = cases.dam_break_scene(2, 10)
    particles = build_particles(scene)
    return Simulation(scene, State.at_rest(particles), alpha=0.0, particles=particles)


def test_small_steps_take_one_thread_and_large_ones_all_the_caller_allows() -> None:
    assert threads_for(THREADED_FROM_PAIRS - 1) == 1
    assert threads_for(THREADED_FROM_PAIRS) == numba.config.NUMBA_NUM_THREADS
    with using_threads(1):  # a caller that chose one thread keeps it
        assert threads_for(10 * THREADED_FROM_PAIRS) == 1


def test_the_callers_thread_count_is_restored() -> None:
    outside = numba.get_num_threads()
    with using_threads(1):
        assert numba.get_num_threads() == 1
    assert numba.get_num_threads() == outside
    sim = _column()
    sim.step()
    assert 0 < sim._pairs < THREADED_FROM_PAIRS  # a step of this column runs on one thread
    assert numba.get_num_threads() == outside


def test_a_step_is_the_same_bit_for_bit_on_one_thread_and_on_all() -> None:
    """So the choice of engine.threads changes the wall time only."""
    final = []
    for threads in (1, numba.config.NUMBA_NUM_THREADS):
        sim = _column()
        with using_threads(threads):
            for _ in range(20):
                sim._step(np.inf)  # noqa: SLF001 - past the choice of step()
        final.append((sim.state.position.copy(), sim.state.velocity.copy(),
                      sim.state.pressure.copy(), sim.state.time))
    for one, many in zip(final[0][:3], final[1][:3], strict=True):
        np.testing.assert_array_equal(one, many)
    assert final[0][3] == final[1][3]
