"""Levee failure: a dam breaks only above its threshold, after its duration, the water flows
through the breach, and a rollback repeats the breach exactly."""

import copy

import numpy as np
import pytest

from engine.effects.surface import standing
from engine.particles import FLUID
from engine.scene import Scene

from .probe_scenes import RHO_G, effect, levee, run_until, simulate

DEPTH, PATCH = 0.08, 0.02
BASE = RHO_G * DEPTH  # hydrostatic pressure at the dam's foot, 785 Pa
LOWEST = RHO_G * (DEPTH - PATCH / 2)  # mean over its lowest upstream patch, 687 Pa
DT_MAX = 0.002


def breaches(sim) -> list[dict]:
    return sim.state.effects["levee_failure"]["breaches"]


def downstream(sim, x: float = 0.1) -> int:
    """Fluid particles past the dam's back face."""
    st = sim.state
    return int(np.count_nonzero(st.position[st.kind == FLUID, 0] > x))


def test_a_levee_breaks_above_its_threshold_and_the_water_flows_through() -> None:
    sim = simulate(levee(600.0, 0.05))  # below the base and the lowest patch's pressure
    run_until(sim, 0.2, lambda s: bool(breaches(s)))
    [b] = breaches(sim)
    assert b["structure"] == "dam" and b["patch"] == "0,0:-x"  # lowest patch, upstream face
    np.testing.assert_allclose(b["centre"], [0.08, 0.01], atol=1e-12)
    assert b["pressure"] == pytest.approx(LOWEST, rel=0.01)
    assert b["particles"] == 80  # the whole dam: its footprint is one patch wide
    assert np.count_nonzero(sim.state.kind == FLUID) == 256 + 80
    t_break = b["time"]
    run_until(sim, t_break + 0.1)
    assert downstream(sim) > 50  # measured 115 of the 256 + 80 by then
    assert downstream(sim, 0.15) > 0
    res = effect(sim, "levee_failure").results(sim)
    assert res["breach_time"].tolist() == [t_break]
    assert res["breach_centre"].shape == (1, 2) and res["breach_particles"].tolist() == [80]
    summary = effect(sim, "levee_failure").summary(sim)
    assert summary["structures"][0]["pressure"] == 600.0
    assert summary["breaches"][0]["patch"] == "0,0:-x"


def test_a_levee_below_its_threshold_stands() -> None:
    sim = simulate(levee(1.05 * BASE, 0.05))
    run_until(sim, 0.2)
    assert breaches(sim) == []
    assert downstream(sim, 0.08) == 0
    assert np.count_nonzero(sim.state.kind == FLUID) == 256


@pytest.mark.parametrize("duration", [0.0, 0.05, 0.1])
def test_the_breach_time_respects_the_duration(duration: float) -> None:
    sim = simulate(levee(600.0, duration))
    first = []  # the end of the first step: the initial state has no pressure

    def broken(s) -> bool:
        if not first:
            first.append(s.state.time)
        return bool(breaches(s))

    run_until(sim, 0.2, broken)
    t_break = breaches(sim)[0]["time"]
    # Above the threshold from the first step on: the break is the first step at which the
    # patch has been above for `duration`.
    assert duration - 1e-9 <= t_break - first[0] < duration + DT_MAX


def test_a_rollback_repeats_the_breach() -> None:
    # The timers live in the state: going back to a snapshot taken while the patch was timing
    # (as the watchdog does) gives the same breach at the same time.
    sim = simulate(levee(600.0, 0.05))
    run_until(sim, 0.03)
    snapshot = copy.deepcopy(sim.state)
    assert snapshot.effects["levee_failure"]["above"]["dam"] == {"0,0:-x": pytest.approx(0.002)}
    run_until(sim, 0.2, lambda s: bool(breaches(s)))
    first = copy.deepcopy(breaches(sim))
    kind = sim.state.kind[np.argsort(sim.state.ident)]
    sim.state = snapshot
    sim.rebuild()
    run_until(sim, 0.2, lambda s: bool(breaches(s)))
    assert breaches(sim) == first
    np.testing.assert_array_equal(sim.state.kind[np.argsort(sim.state.ident)], kind)


def test_a_3d_breach_takes_only_its_patch_footprint() -> None:
    # Water 0.05 m deep against a dam 0.03 m thick, 0.04 m wide and 0.07 m high (dx = 0.01);
    # patches of 0.02 m: the two lowest upstream patches (392 Pa) break together, each taking
    # the 2 x 2 columns of its footprint at all 7 heights, and leave the dam's last slab.
    scene = Scene.model_validate({
        "version": 1, "name": "levee-3d", "dimensions": 3,
        "domain": {"min": [0, 0, 0], "max": [0.12, 0.04, 0.08]},
        "fluid": {"boxes": [{"min": [0, 0, 0], "max": [0.05, 0.04, 0.05]}]},
        "obstacles": {"boxes": [{"min": [0.05, 0, 0], "max": [0.08, 0.04, 0.07], "name": "dam",
                                 "breakable": {"pressure": 300.0, "patch": 0.02}}]},
        "dx": 0.01, "duration": 1.0, "time_step": {"cfl": 0.25, "max": 0.002}, "alpha": 0.0,
        "effects": {"levee_failure": {"structures": ["dam"]}},
        "outputs": {"frames": [], "images": False},
    })
    sim = simulate(scene)
    run_until(sim, 0.1, lambda s: bool(breaches(s)))
    found = sorted(breaches(sim), key=lambda b: b["centre"][1])
    assert [b["patch"] for b in found] == ["0,0,0:-x", "0,1,0:-x"]
    assert [b["particles"] for b in found] == [28, 28]
    np.testing.assert_allclose([b["centre"] for b in found],
                               [[0.05, 0.01, 0.01], [0.05, 0.03, 0.01]], atol=1e-12)
    dam = effect(sim, "levee_failure")
    left = sim.state.position[standing(sim, dam.particles, "dam")]
    assert len(left) == 28 and np.all(left[:, 0] == 0.075)
