"""Box scenes: particle counts, wall layers, obstacles."""

import numpy as np

from engine import load_scene
from engine.particles import FLUID, build_particles, estimate_particle_count

from .conftest import tank


def test_box_fill_and_walls() -> None:
    scene = load_scene(tank(2, width=0.1, depth=0.05, dx=0.005))
    ps = build_particles(scene)
    fluid = ps.position[ps.kind == FLUID]
    assert len(fluid) == 20 * 10
    walls = ps.position[ps.kind != FLUID]
    # Three layers below the floor (support 3h = 3 dx), none inside the domain.
    assert np.isclose(walls[:, 1].min(), -2.5 * scene.dx)
    inside = np.all((walls > 0) & (walls < [0.1, 0.1]), axis=1)
    assert not inside.any()
    assert abs(estimate_particle_count(scene) - len(ps.kind)) <= 0.05 * len(ps.kind)


def test_obstacle_replaces_fluid_and_thin_obstacle_gets_a_layer() -> None:
    data = tank(2, width=0.1, depth=0.05, dx=0.005)
    data["obstacles"] = {"boxes": [{"min": [0.05, 0.0], "max": [0.052, 0.08]}]}
    ps = build_particles(load_scene(data))
    fluid = ps.position[ps.kind == FLUID]
    solid = ps.position[ps.kind != FLUID]
    in_obstacle = (solid[:, 0] > 0.049) & (solid[:, 0] < 0.053) & (solid[:, 1] > 0)
    in_obstacle &= solid[:, 1] < 0.1  # the lid of the closed tank is walls too
    assert in_obstacle.sum() == 16  # one column of 16 particles for a 2 mm thin plate
    assert not np.any(np.isclose(fluid[:, 0], solid[in_obstacle][0, 0]))
