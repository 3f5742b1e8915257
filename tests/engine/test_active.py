"""The active set (engine.active): every wall particle within the kernel support of a fluid
particle takes part in every step, while walls far from the water do not."""

import numpy as np
from scipy.spatial import cKDTree

from engine.particles import FLUID, build_particles
from engine.simulation import Simulation, State
from engine.validation import dam_break


def test_walls_within_reach_of_fluid_are_always_active() -> None:
    # A 2-D dam break at a/dx = 10: the surge crosses the floor, so the set must follow it.
    scene = dam_break.scene(10)
    particles = build_particles(scene)
    sim = Simulation(scene, State.at_rest(particles), alpha=0.0, particles=particles)
    reorders, last, checked = 0, sim._anchor, 0
    while sim.state.time < 0.25:
        sim.step()
        st, n = sim.state, sim.n_active
        fluid = st.kind == FLUID
        assert not fluid[n:].any()  # every fluid particle is in the active block
        reorders += sim._anchor is not last
        last = sim._anchor
        if sim._needs_rebuild(st.position[:n], fluid[:n]):
            continue  # a particle left the margin in this step: the next step re-orders first
        walls = np.flatnonzero(~fluid)
        near = np.isfinite(cKDTree(st.position[fluid]).query(
            st.position[walls], distance_upper_bound=scene.support)[0])
        assert np.all(walls[near] < n), "a wall within the support of fluid is inactive"
        checked += 1
    assert sim.state.step - checked <= reorders + 1  # each skip is followed by a re-ordering
    assert reorders >= 2  # the set was chosen again as the surge ran
    far = np.flatnonzero(~fluid)[~np.isfinite(cKDTree(st.position[fluid]).query(
        st.position[~fluid], distance_upper_bound=scene.support + 2 * scene.dx)[0])]
    assert far.size and np.all(far >= n)  # the lid and the dry far walls are left out
