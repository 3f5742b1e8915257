"""The wall-friction effect (engine.effects.wall_friction): the law of the wall it solves, the
first row it slows, and what it does to the Martin & Moyce surge."""

from __future__ import annotations

import math

import numpy as np
import pytest

from engine.effects.wall_friction import (
    KAPPA,
    ROUGHNESS_SHIFT,
    B,
    apply_friction,
    friction_velocity,
)
from engine.effects.wall_layer import parabolic_eddy_viscosity
from engine.neighbours import CellGrid, find_neighbours
from engine.validation import cases, dam_break
from service.accuracy import DEFAULT_VALIDATION

NU = 1e-6
DX = 0.01
H = 1.2 * DX


def test_the_viscous_sublayer_is_the_laminar_shear() -> None:
    # y+ = 0.22: u+ = y+, so u_tau^2 = nu U / y, up to Spalding's correction
    # e^(-kappa B) (kappa u+)^4 / 24 to y+, 1.5e-6 of it here.
    speed, y = 0.01, 5e-6
    u_tau = friction_velocity(speed, y, NU, 0.0)
    assert u_tau ** 2 == pytest.approx(NU * speed / y, rel=4e-6)


def test_far_from_the_wall_it_is_the_log_law() -> None:
    speed, y = 2.0, 0.05
    u_tau = friction_velocity(speed, y, NU, 0.0)
    y_plus = y * u_tau / NU
    assert y_plus > 3000
    # Spalding's law tends to the log law as e^(kappa u+) dominates its polynomial terms.
    assert speed / u_tau == pytest.approx(math.log(y_plus) / KAPPA + B, rel=2e-3)


def test_a_fully_rough_wall_follows_nikuradse() -> None:
    # Tsunami scale: 10 m/s at 2 m from ground of k_s = 0.02 m (Manning's n 0.025): k_s+ is
    # about 1e4, fully rough, so u+ = ln(y / k_s) / kappa + B + ln(1 / 0.3) / kappa (8.1 for
    # Nikuradse's 8.5), whatever the viscosity.
    speed, y, ks = 10.0, 2.0, 0.02
    u_tau = friction_velocity(speed, y, NU, ks)
    assert ks * u_tau / NU > 5000
    # (Spalding's sublayer terms, kept under the shifted law, add 0.1 to u+ = 19.4 here.)
    expected = math.log(y / ks) / KAPPA + B + math.log(1 / ROUGHNESS_SHIFT) / KAPPA
    assert speed / u_tau == pytest.approx(expected, rel=1e-2)
    assert friction_velocity(speed, y, 10 * NU, ks) == pytest.approx(u_tau, rel=2e-3)
    assert u_tau ** 2 > 3 * friction_velocity(speed, y, NU, 0.0) ** 2  # 3.7 x the smooth stress


def _floor_and_water(velocity: list[float]):
    """A floor three layers deep under y = 0, water two rows over it (all at `velocity`)."""
    floor = [((k + 0.5) * DX, -(y + 0.5) * DX) for k in range(-6, 7) for y in range(3)]
    water = [((k + 0.5) * DX, (y + 0.5) * DX) for k in range(-6, 7) for y in range(2)]
    pos = np.array(water + floor)
    is_fluid = np.arange(len(pos)) < len(water)
    nbrs = find_neighbours(pos, CellGrid.covering(pos.min(0), pos.max(0), 3 * H), H, 1.0,
                           ~is_fluid)
    vel = np.where(is_fluid[:, None], np.array(velocity), 0.0)
    return pos, is_fluid, nbrs.indptr, nbrs.nbr, nbrs.fij, vel


def test_the_first_row_is_slowed_along_the_wall_by_u_tau_squared_over_dx() -> None:
    pos, is_fluid, indptr, nbr, fij, vel = _floor_and_water([1.0, -0.1])
    before = vel.copy()
    dt = 1e-4
    largest = apply_friction(vel, vel.copy(), pos, is_fluid, indptr, nbr, fij, DX, NU, 0.0,
                             dt).max()
    first = is_fluid & np.isclose(pos[:, 1], 0.5 * DX)
    second = is_fluid & np.isclose(pos[:, 1], 1.5 * DX)
    u_tau = friction_velocity(1.0, 0.5 * DX, NU, 0.0)
    assert largest >= u_tau
    centre = first & (np.abs(pos[:, 0]) < 2 * DX)  # the floor's ends tilt the normal
    np.testing.assert_allclose(vel[centre, 0], 1.0 - dt * u_tau ** 2 / DX, rtol=1e-9)
    np.testing.assert_allclose(vel[centre, 1], -0.1, rtol=1e-9)  # across the wall: untouched
    np.testing.assert_array_equal(vel[second], before[second])  # beyond the first row


def test_a_wall_moving_with_the_water_gives_no_friction() -> None:
    # Relative to the wall: the inflow buffer is a moving wall.
    pos, is_fluid, indptr, nbr, fij, vel = _floor_and_water([1.0, 0.0])
    wall_vel = np.tile([1.0, 0.0], (len(pos), 1))
    apply_friction(vel, wall_vel, pos, is_fluid, indptr, nbr, fij, DX, NU, 0.0, 1e-4)
    np.testing.assert_array_equal(vel[is_fluid], wall_vel[is_fluid])


def test_friction_stops_a_particle_but_never_turns_it_back() -> None:
    pos, is_fluid, indptr, nbr, fij, vel = _floor_and_water([0.01, 0.0])
    apply_friction(vel, vel.copy(), pos, is_fluid, indptr, nbr, fij, DX, NU, 0.0, 1e3)
    centre = is_fluid & np.isclose(pos[:, 1], 0.5 * DX) & (np.abs(pos[:, 0]) < 2 * DX)
    np.testing.assert_allclose(vel[centre], 0.0, atol=1e-12)


def test_the_wall_layer_has_the_parabolic_eddy_viscosity_over_the_depth() -> None:
    # Water 6 rows deep over a wide floor, its top row the free surface; each column's first
    # row has its own u_tau. nu_t = kappa u_tau y (1 - y / h): y = (k + 1/2) dx from the
    # floor's face, h = 6 dx (the top row + dx / 2), u_tau of the first row under it.
    rows, columns = 6, 8
    water = [((c + 0.5) * DX, (k + 0.5) * DX) for c in range(columns) for k in range(rows)]
    floor = [((c + 0.5) * DX, -(k + 0.5) * DX) for c in range(-4, columns + 4) for k in range(3)]
    pos = np.array(water + floor)
    is_fluid = np.arange(len(pos)) < len(water)
    column = np.floor(pos[:, 0] / DX).astype(int)
    row = np.floor(pos[:, 1] / DX).astype(int)
    u_tau = np.where(is_fluid & (row == 0), 0.01 * (1 + column), -1.0)
    free = is_fluid & (row == rows - 1)
    nu_t = parabolic_eddy_viscosity(pos, is_fluid, free, u_tau, DX, KAPPA, 0.25 * DX)
    y = (row + 0.5) * DX
    expected = KAPPA * 0.01 * (1 + column) * y * (1 - y / (rows * DX))
    np.testing.assert_allclose(nu_t[is_fluid], expected[is_fluid], rtol=1e-12)
    assert np.all(nu_t[~is_fluid] == 0.0)
    # No free surface (a full tank), or no first row moving along a wall: no eddy viscosity.
    assert not parabolic_eddy_viscosity(pos, is_fluid, np.zeros_like(free), u_tau, DX, KAPPA,
                                        0.25 * DX).any()
    assert not parabolic_eddy_viscosity(pos, is_fluid, free, np.full(len(pos), -1.0), DX, KAPPA,
                                        0.25 * DX).any()


def test_friction_slows_the_martin_and_moyce_surge_and_its_error_falls_with_resolution() -> None:
    # About 45 s: a/dx = 40 free-slip and with the first-row stress alone, and the issue's
    # ladder a/dx = 10 / 20 / 40 with the wall layer. Measured (benchmarks/dam_break_front.py
    # --width-over-dx N --wall-friction [--wall-layer]): front RMS with the layer 0.261 /
    # 0.065 / 0.059 (0.078 at 80), with the first-row stress alone 0.248 / 0.047 / 0.073,
    # free-slip 0.241 / 0.048 / 0.088. Z at T = 2.98: 3.74 free-slip, 3.70 first row, 3.65
    # with the layer (laboratory 3.67).
    ref = dam_break.reference(DEFAULT_VALIDATION)
    runs = {"free-slip 40": (40, None), "first row 40": (40, {}),
            **{f"layer {n}": (n, {"wall_layer": True}) for n in (10, 20, 40)}}
    rms, last = {}, {}
    for name, (resolution, friction) in runs.items():
        scene = cases.dam_break_scene(2, resolution, h_over_dx=1.2, wall_friction=friction)
        run = cases.track(scene, lambda sim: cases.front_and_height(sim))
        assert run["rollbacks"] == 0
        fronts = run["values"][:, 0]
        last[name] = dam_break.front_at_reference(run["times"], fronts, ref)[-1]
        rms[name] = dam_break.rms_error(run["times"], fronts, ref)
    assert last["first row 40"] < last["free-slip 40"] - 0.02
    assert last["layer 40"] < last["first row 40"]
    assert rms["layer 10"] > rms["layer 20"] > rms["layer 40"]
    assert rms["layer 40"] < 0.08
