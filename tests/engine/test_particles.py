"""Box scenes: particle counts, wall layers, obstacles."""

import numpy as np

from engine import load_scene
from engine.particles import FLUID, build_particles, estimate_particle_count, tank_faces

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


def test_the_tank_faces_are_the_domain_rounded_to_the_lattice() -> None:
    # 3.22 m is 53.67 spacings of 0.06 m: the end wall's face is at 54 spacings, 3.24 m, half
    # a spacing before its first layer of particles; the fluid lattice's last site is 3.21 m.
    data = tank(2, width=3.22, depth=0.3, dx=0.06)
    scene = load_scene(data)
    lo, hi = tank_faces(scene)
    np.testing.assert_allclose(hi, [3.24, 0.6])
    ps = build_particles(scene)
    walls = ps.position[ps.kind != FLUID]
    beyond = walls[(walls[:, 0] > 3.0) & (walls[:, 1] > 0) & (walls[:, 1] < hi[1])]
    assert np.isclose(beyond[:, 0].min(), 3.27)
    assert np.isclose(ps.position[ps.kind == FLUID][:, 0].max(), 3.21)


def test_counts_of_overlapping_boxes_are_those_of_the_model() -> None:
    # A staircase of overlapping steps under a fluid box that covers it, and two overlapping
    # fluid boxes: the estimate counts each lattice site once, as build_particles makes them
    # (it summed the boxes: 4.6x the solitary-beach scene's 8,309 particles).
    from engine.particles import WALL, union_counts

    data = tank(2, width=0.2, depth=0.06, dx=0.005)
    data["fluid"]["boxes"].append({"min": [0.05, 0.0], "max": [0.12, 0.07]})
    data["obstacles"] = {"boxes": [{"min": [0.08 + 0.02 * k, 0.0], "max": [0.2, 0.005 * (k + 1)]}
                                   for k in range(5)]}
    scene = load_scene(data)
    ps = build_particles(scene)
    inside = np.all((ps.position > scene.domain.min) & (ps.position < scene.domain.max), axis=1)
    inner_walls = np.count_nonzero((ps.kind == WALL) & inside)  # not the tank's shell
    fluid, obstacle = union_counts(scene.fluid.boxes, scene.obstacles.boxes,
                                   np.asarray(scene.domain.min), scene.dx)
    assert fluid == ps.n_fluid
    assert obstacle == inner_walls
