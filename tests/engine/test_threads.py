"""A step runs on one thread below engine.threads.THREADED_FROM_PAIRS neighbour pairs."""

import numba

from engine.particles import build_particles
from engine.simulation import Simulation, State
from engine.threads import THREADED_FROM_PAIRS, threads_for, using_threads
from engine.validation import cases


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
    scene = cases.dam_break_scene(2, 10)
    particles = build_particles(scene)
    sim = Simulation(scene, State.at_rest(particles), alpha=0.0, particles=particles)
    sim.step()
    assert 0 < sim._pairs < THREADED_FROM_PAIRS  # a step of this column runs on one thread
    assert numba.get_num_threads() == outside
