"""The solitary-wave run-up case (engine.validation.solitary_beach): its beach, its reference,
its run-up measure. The run itself is a ladder rung (benchmarks/accuracy.py), not a test."""

import numpy as np
import pytest

from engine.particles import FLUID, build_particles
from engine.validation import solitary_beach as sb


def test_the_staircase_straddles_the_plane_beach() -> None:
    # Every column's top wall face is within half a spacing of the plane, and the water fills
    # the still level down to the shoreline.
    scene = sb.scene(10)
    dx = scene.dx
    particles = build_particles(scene)
    wall = particles.position[particles.kind != FLUID]
    inside = wall[(wall[:, 0] > sb.toe() + dx) & (wall[:, 0] < scene.domain.max[0] - dx)
                  & (wall[:, 1] < scene.domain.max[1] - dx)]
    for x in np.unique(np.round(inside[:, 0], 9)):
        face = inside[np.isclose(inside[:, 0], x), 1].max() + dx / 2
        assert abs(face - sb.bed(x)) <= dx / 2 + 1e-9
    water = particles.position[particles.kind == FLUID]
    assert water[:, 1].max() == pytest.approx(sb.DEPTH - dx / 2)
    assert water[:, 0].max() < sb.shoreline()


def test_the_laboratory_reference_at_h_over_d_0_3(validation_dir) -> None:
    # The runs with H/d in [0.27, 0.33] (R/d 0.487-0.591), a straight line through them.
    assert sb.laboratory(validation_dir) == pytest.approx(0.543, abs=0.001)


def test_runup_is_the_plane_height_under_the_furthest_front_above_still_water() -> None:
    x = sb.shoreline() + 0.1 * sb.COT_BETA * sb.DEPTH  # 0.1 d up the beach
    assert sb.runup(np.array([sb.toe(), x, sb.shoreline()])) == pytest.approx(0.1 * sb.DEPTH)
