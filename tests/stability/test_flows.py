"""Flows with a free surface: a dam-break surge, the surge hitting a wall, a sheet running up a
slope, water squeezed through an opening narrower than the kernel support, a surge against a
levee thinner than the support. Every step is checked (tests/stability/invariants.py).

Only the first passes with today's engine. The others blow up; each is kept here as a strict
xfail (it fails the suite the day it passes, so the xfail is removed and the case becomes a
plain test) with the step where it leaves the bounds and the step where it blows up (a
non-finite value, a particle outside the domain, speed above 5 sqrt(2 g H), ...: the
benchmark's criteria), measured without the watchdog. With the watchdog (engine.run) each of
them also fails after its 6 rollbacks. benchmarks/stability_long.py runs them all and reports
the failures.
"""

from __future__ import annotations

import pytest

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


@FAILS
def test_dam_break_hits_the_far_wall_and_plunges() -> None:
    # Hard: the front hits the wall at 1.5 m/s, turns into a jet up the wall, falls back and
    # plunges onto the flow beneath. Fails: step 117 (t = 0.141 s), a jet of 3.0 m/s
    # (2 sqrt(2gH)) at the wall; blows up at step 121 (t = 0.143 s): particle 181 goes
    # through the +x wall at z = 1.8 dx, after its pressure alternated in sign from step to
    # step from step 114 on (7853, -1743, 10816, -4800 Pa). Every variant tried fails at the
    # impact (tank 1.25-4 a, column 0.5-2 a high, a/dx 8-20, h 1-1.3 dx, cfl 0.1, alpha 0-0.1,
    # a wet bed of 2-4 layers). With h = 1.2 dx (as validated) and a/dx = 10 it gets through
    # the impact, but the energy jumps by 0.0955 M g H at step 141 (t = 0.171 s) and a particle
    # goes through the floor at t = 0.381 s.
    _, monitor = simulate(cases.dam_break_wall(10, duration=0.5), IMPACT)
    print(monitor.summary())


@FAILS
def test_sheet_runs_up_a_dry_one_in_ten_slope() -> None:
    # Hard: the tip of the surge thins to one or two particles over a dry bed; each step of the
    # staircase (1 dx high, 10 dx long) is a small vertical face for the tip to climb. Fails:
    # step 72 (t = 0.102 s), a particle 0.19 dx inside the face of a step; past that the run
    # goes on up to the fifth step, the energy rises from t = 0.15 s (by 0.058 M g H at
    # t = 0.3 s) and it blows up at step 327 (t = 0.35 s, 5.4 m/s) within the sheet on the
    # lower steps. Wider or lower columns, a longer flat or dx = 4 mm blow up before 0.23 s.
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
    # 0.058, 0.051, 0.044, 0.105 (5 of 6 over).
    _, monitor = simulate(cases.tilted_runup(duration=0.6), IMPACT)
    print(monitor.summary())


@FAILS
def test_water_squeezed_through_an_opening_narrower_than_the_support() -> None:
    # Hard: the opening (1.5 dx: one row of particles) has walls above and below within the
    # support of every particle in it; the jet leaving it runs over the dry basin floor. Fails:
    # step 102 (t = 0.20 s), energy up by 0.047 M g H; blows up at step 106 (t = 0.206 s): a
    # particle goes through the floor behind the barrier (x = 7.3 dx). An opening of 3 dx
    # blows up at step 277; with a barrier 2 dx thick openings of 1.5 and 2 dx blow up at
    # steps 183 and 122.
    _, monitor = simulate(cases.gap(opening=1.5, thickness=4, duration=0.5), IMPACT)
    print(monitor.summary())


@FAILS
def test_surge_against_a_levee_one_spacing_thick() -> None:
    # Hard: the levee is one column of wall particles; the water's support reaches through it
    # to the dry side. Fails and blows up at step 59 (t = 0.083 s): 7.1 m/s as the surge
    # reaches the levee. At rest the same levee holds (test_still_water); with water at rest
    # on both sides at different levels (16 and 8 spacings) it blows up at step 34
    # (t = 0.061 s, 10 m/s): the low side's surface particle at the levee is pushed away from
    # it from the first step (the high side's pressure acts through the levee, whose
    # thickness is a third of the support), then the whole tank blows up.
    _, monitor = simulate(cases.thin_levee(duration=0.6), IMPACT)
    print(monitor.summary())
