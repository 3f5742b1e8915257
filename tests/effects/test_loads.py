"""Loads: the hydrostatic force and moment on the walls of a still tank and on a dam."""

import numpy as np
import pytest

from .probe_scenes import RHO_G, effect, levee, run_until, simulate, tank

H = 0.1  # both tanks: water 0.1 m deep


def moment_about(res: dict, k: int, point: np.ndarray) -> np.ndarray:
    """Target k's moment about another point: M_p = M_c + (c - p) x F (2-D: z component)."""
    r = res["centre"][k] - point
    f = res["force"][:, k]
    return res["moment"][:, k, 0] + r[0] * f[:, 1] - r[1] * f[:, 0]


def test_loads_on_a_wall_in_a_still_tank_equal_the_hydrostatic_force() -> None:
    sim = simulate(tank(2, loads={"targets": ["-x", "+x", "-y", "+y"], "interval": 0.02}))
    loads = effect(sim, "loads")
    run_until(sim, 0.3)
    res = loads.results(sim)
    assert res["force"].shape == (len(res["time"]), 4, 2) and res["time"][0] > 0
    side, floor = RHO_G * H**2 / 2, RHO_G * H * 0.1  # per unit width
    # Measured: sides and floor within 2e-4 over the 0.3 s; the lid (+y, dry) carries nothing.
    np.testing.assert_allclose(res["force"][:, 0, 0], -side, rtol=0.02)
    np.testing.assert_allclose(res["force"][:, 1, 0], side, rtol=0.02)
    np.testing.assert_allclose(res["force"][:, 2, 1], -floor, rtol=0.02)
    assert np.all(np.abs(res["force"][:, 0, 0] + res["force"][:, 1, 0]) < 1e-3 * side)
    assert np.all(res["force"][:, 0, 1] == 0) and np.all(res["force"][:, 2, 0] == 0)
    assert not np.any(res["force"][:, 3])
    # The side wall's moment about its base, rho g H^3 / 6; measured 0.15 % above (the
    # midpoint rule's rho g H dx^2 / 12 is 0.125 %).
    base = np.zeros(2)
    np.testing.assert_allclose(moment_about(res, 0, base), RHO_G * H**3 / 6, rtol=0.02)
    summary = loads.summary(sim)
    assert [t["name"] for t in summary["targets"]] == ["-x", "+x", "-y", "+y"]
    assert summary["targets"][0]["force_max"] == pytest.approx(side, rel=0.02)


def test_loads_in_a_3d_still_tank_equal_the_hydrostatic_force() -> None:
    sim = simulate(tank(3, loads={"targets": ["-x", "+y", "-z"], "interval": 0.02}))
    loads = effect(sim, "loads")
    run_until(sim, 0.1)
    res = loads.results(sim)
    width = 0.08
    side, floor = RHO_G * H**2 / 2 * width, RHO_G * H * width * width
    np.testing.assert_allclose(res["force"][:, 0, 0], -side, rtol=0.02)
    np.testing.assert_allclose(res["force"][:, 1, 1], side, rtol=0.02)
    np.testing.assert_allclose(res["force"][:, 2, 2], -floor, rtol=0.02)
    # The -x wall's moment about its centre line at the floor, (0, w/2, 0): -rho g H^3 w / 6
    # about y (the force points -x and acts above the floor), none about x and z.
    r = res["centre"][0] - np.array([0.0, width / 2, 0.0])
    m = res["moment"][:, 0] + np.cross(r, res["force"][:, 0])
    np.testing.assert_allclose(m[:, 1], -RHO_G * H**3 * width / 6, rtol=0.02)
    assert np.all(np.abs(m[:, [0, 2]]) < 1e-3 * RHO_G * H**3 * width / 6)


def test_loads_on_a_dam_equal_the_hydrostatic_thrust() -> None:
    # The levee scene, with a threshold no pressure reaches: water 0.08 m deep on the dam's
    # upstream face at x = 0.08; its foot is the point (0.08, 0).
    sim = simulate(levee(1e6, 0.0, loads={"targets": ["dam", "-x"], "interval": 0.02}))
    run_until(sim, 0.1)
    res = effect(sim, "loads").results(sim)
    depth = 0.08
    thrust = RHO_G * depth**2 / 2
    np.testing.assert_allclose(res["force"][:, 0, 0], thrust, rtol=0.02)
    np.testing.assert_allclose(res["force"][:, 1, 0], -thrust, rtol=0.02)
    # Nothing on the dry top and back; the dam stands on the floor, so no uplift either.
    assert np.all(np.abs(res["force"][:, 0, 1]) < 1e-6 * thrust)
    np.testing.assert_allclose(res["centre"][0], [0.09, 0.05], atol=1e-12)
    np.testing.assert_allclose(moment_about(res, 0, np.array([0.08, 0.0])),
                               -RHO_G * depth**3 / 6, rtol=0.02)
