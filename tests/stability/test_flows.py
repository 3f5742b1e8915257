"""Flows with a free surface: a dam-break surge, the surge hitting a wall, a sheet running up a
slope, water squeezed through an opening narrower than the kernel support, a surge against a
levee thinner than the support. Every step is checked (tests/stability/invariants.py).

The dam-break surge, its impact on a far wall at h = 1.2 dx and the squeeze through an opening
pass with today's engine. The others leave their bounds; each is kept here as a strict
xfail (it fails the suite the day it passes, so the xfail is removed and the case becomes a
plain test) with the step where it leaves the bounds and the step where it blows up (a
non-finite value, a particle outside the domain, speed above 5 sqrt(2 g H), ...: the
benchmark's criteria), measured without the watchdog. With the watchdog (engine.run) each of
them also fails after its 6 rollbacks. benchmarks/stability_long.py runs them all and reports
the failures.
"""

from __future__ import annotations

import numpy as np
import pytest

from engine.particles import FLUID
from engine.validation import dam_break

from . import cases
from .invariants import IMPACT, SURGE, simulate


def test_dam_break_surge() -> None:
    # Hard: the column collapses, the front runs over a dry floor as a thin tongue whose tip is
    # free surface on a wall; the column leaves the back wall (suction limit). The Martin &
    # Moyce case as validated (h = 1.2 dx, a/dx = 10, to T = 3.2: the front does not reach the
    # far wall at 6 a).
    # Measured: density error 0.114, speed 1.16 sqrt(2gH), energy growth 0.019 M g H.
    _, monitor = simulate(dam_break.scene(10), SURGE)
    print(monitor.summary())
    assert monitor.steps > 100


FAILS = pytest.mark.xfail(strict=True, raises=AssertionError,
                          reason="the engine blows up (see the comment of the test)")


def test_dam_break_hits_the_far_wall_and_plunges() -> None:
    # Hard: the front hits the wall at 1.5 m/s, turns into a jet up the wall, falls back and
    # plunges onto the flow beneath; the impact pressure alternates in sign from step to step
    # next to the wall. With h = 1.2 dx (as the dam break is validated) and a/dx = 10 it holds
    # since the contact stop (engine.walls.stop_at_contact; before it, energy up by
    # 0.0955 M g H at step 141 and a particle through the floor at t = 0.381 s).
    # Measured: 0.5 s, density error 0.19, speed 1.93 sqrt(2gH) (bound 2), energy growth
    # 0.027 M g H.
    _, monitor = simulate(cases.dam_break_wall(10, duration=0.5, h_over_dx=1.2), IMPACT)
    print(monitor.summary())
    assert monitor.steps > 300


@FAILS
def test_dam_break_hits_the_far_wall_with_h_equal_to_dx() -> None:
    # The same with h = dx (every variant tried fails at the impact: tank 1.25-4 a, column
    # 0.5-2 a high, a/dx 8-20, cfl 0.1, alpha 0-0.1, a wet bed of 2-4 layers). Fails: step 102
    # (t = 0.132 s), a jet of 3.1 m/s (2.07 sqrt(2gH)) up the wall; it runs its 0.5 s without
    # blowing up (a particle went through the wall at step 121, t = 0.143 s, before the contact
    # stop). At a/dx = 20 it blows up at step 1348.
    # Now (with the packed relaxation of engine.simulation): step 102, 3.5 m/s; no blow-up in
    # 0.5 s, nor at a/dx = 20 (out of bounds at step 211).
    _, monitor = simulate(cases.dam_break_wall(10, duration=0.5), IMPACT)
    print(monitor.summary())


@FAILS
def test_sheet_runs_up_a_dry_one_in_ten_slope() -> None:
    # Hard: the tip of the surge thins to one or two particles over a dry bed; each step of the
    # staircase (1 dx high, 10 dx long) is a small vertical face for the tip to climb. Fails:
    # step 100 (t = 0.124 s), 2.4 m/s (2.2 sqrt(2gH)) where the tip climbs a step; it blows up
    # at step 544 (with the contact stop; before it a particle was 0.15 dx inside the face of a
    # step at step 66 and the run blew up at step 138). Wider or lower columns, a longer flat
    # or dx = 4 mm blew up before 0.23 s.
    # Now (with the packed relaxation of engine.simulation): step 58, 4.0 m/s; blows up at
    # step 597 of the 1 s variant.
    _, monitor = simulate(cases.slope_runup(duration=0.6), IMPACT)
    print(monitor.summary())


@FAILS
def test_sheet_runs_up_a_smooth_slope() -> None:
    # The same with no staircase: a flat bed and gravity tilted by atan(0.1), so the bed rises
    # 1 in 10 in the direction of the flow. Hard: the sheet thins to a few particles as it
    # runs up the dry bed. It blew up (step 207, t = 0.23 s, 17 m/s at the foot of the back
    # wall the column had left) until the lagged pressure in the gradient was capped at the
    # domain's hydrostatic scale (engine.simulation, p_ref_cap); then it passed (458 steps,
    # energy growth 0.0098 M g H), but only on the exact lattice: with the fluid lattice
    # jittered by 0.01 dx (6 seeds) the energy grew by 0.147, 0.132, 0.179, 0.007, 0.041,
    # 0.047 M g H (5 of 6 over the 0.04 bound). Since the walls above the water are dry
    # (engine.walls): fails at step 386 (t = 0.48 s), energy up by 0.077 M g H in one step in
    # the pool the sheet leaves at the back wall on its way back; jittered: 0.094, 0.028,
    # 0.058, 0.051, 0.044, 0.105 (5 of 6 over). With the contact stop (engine.walls) it
    # holds within the bounds to step 369 and blows up at step 370 (t = 0.488 s): five
    # particles thrown through the floor in one step.
    # Now (with the packed relaxation of engine.simulation): step 114 (t = 0.149 s), energy
    # up by 0.075 M g H; no blow-up in 1 s.
    _, monitor = simulate(cases.tilted_runup(duration=0.6), IMPACT)
    print(monitor.summary())


def test_water_squeezed_through_an_opening_narrower_than_the_support() -> None:
    # Hard: the opening (1.5 dx: one row of particles) has walls above and below within the
    # support of every particle in it; the jet leaving it runs over the dry basin floor, and
    # the water packs against the barrier. Holds since packed particles next to the surface
    # relax to the lattice density (engine.simulation, PACKED_ALPHA); before, 7.5 m/s in the
    # jet and a blow-up at step 234 (t = 0.345 s). Measured: 310 steps, density error 0.123,
    # speed 1.34 sqrt(2gH), energy growth 0.0045 M g H, centres 0.18 dx or more outside the
    # barrier. With a barrier 2 dx thick, openings of 1.5 and 2 dx also hold within the bounds
    # for 0.5 s; an opening of 3 dx in the 4 dx barrier leaves them (3.0 m/s at step 180)
    # without blowing up (benchmarks/stability_long.py).
    sim, monitor = simulate(cases.gap(opening=1.5, thickness=4, duration=0.5), IMPACT)
    print(monitor.summary())
    x = sim.state.position[sim.state.kind == FLUID, 0]
    barrier_end = 14 * sim.scene.dx  # column 10 dx + barrier 4 dx
    assert np.count_nonzero(x > barrier_end) > 5  # the water went through (13 by 0.5 s)


@FAILS
def test_surge_against_a_levee_one_spacing_thick() -> None:
    # Hard: the levee is one column of wall particles; the water's support reaches through it
    # to the dry side. Fails: step 152 (t = 0.135 s), 2.5 m/s (2 x sqrt(2gH)) at the levee;
    # blows up at step 362 (with the contact stop; before it, 3.5 m/s at step 46). At rest the
    # same levee holds (test_still_water); with water at rest on both sides at different
    # levels (16 and 8 spacings) it blows up at step 167 (t = 0.305 s, 6.8 m/s; step 34
    # before the dry-above walls): the low side's surface particle at the levee is pushed away from
    # it from the first step (the high side's pressure acts through the levee, whose
    # thickness is a third of the support), then the whole tank blows up.
    # Now (with the packed relaxation of engine.simulation): step 151 (t = 0.144 s), energy
    # up by 0.05 M g H; no blow-up in 0.6 s; the two levels at rest hold 1 s (out of the
    # still-water speed bound from step 2).
    _, monitor = simulate(cases.thin_levee(duration=0.6), IMPACT)
    print(monitor.summary())
