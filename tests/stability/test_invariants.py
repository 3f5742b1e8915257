"""The invariant checks fire: each one on a state built to break it (the lattice of a real
scene, one value changed), so a stability test that passes has passed real checks."""

from __future__ import annotations

import numpy as np
import pytest

from engine.particles import FLUID

from . import cases
from .invariants import STILL, Monitor, fluid_positions, start


@pytest.fixture(scope="module")
def rest():  # noqa: ANN201 - (monitor factory, arrays, values) of a levee scene at rest
    sim = start(cases.thin_levee(gap_before=0, duration=0.1))
    values = sim.step().values
    arrays = {k: v.copy() for k, v in sim.state.arrays().items()}

    def monitor() -> Monitor:
        return Monitor(sim.scene, STILL, fluid_positions(sim))

    return monitor, arrays, values, sim.scene


def test_a_state_at_rest_passes(rest) -> None:
    monitor, arrays, values, _ = rest
    monitor().check(arrays, values, 0.002)


@pytest.mark.parametrize(("change", "message"), [
    ("nan", "non-finite velocity"),
    ("outside", "outside the domain"),
    ("in_levee", "inside an obstacle"),
    ("fast", "speed"),
    ("lifted", "energy grew"),
    ("lost", "fluid particles, expected"),
])
def test_each_state_invariant_fires(rest, change: str, message: str) -> None:
    make, arrays, _, scene = rest
    a = {k: v.copy() for k, v in arrays.items()}
    fluid = np.flatnonzero(a["kind"] == FLUID)
    i = fluid[0]
    levee = scene.obstacles.boxes[0]
    if change == "nan":
        a["velocity"][i, 0] = np.nan
    elif change == "outside":
        a["position"][i, 0] = scene.domain.min[0] - 1e-6
    elif change == "in_levee":
        a["position"][i] = [0.5 * (levee.min[0] + levee.max[0]), 0.5 * levee.max[1]]
    elif change == "fast":
        a["velocity"][i] = [0.1, 0.0]  # 8 % of sqrt(2 g H), the bound is 1 %
    elif change == "lifted":
        # every particle up by 0.002 H: an energy growth of 0.002 M g H, twice the bound
        a["position"][fluid, 1] += 0.002 * scene.fluid.boxes[0].max[1]
    elif change == "lost":
        a["kind"][i] = 1
    with pytest.raises(AssertionError, match=message):
        make().check_state(a, 0.002)


@pytest.mark.parametrize(("key", "value", "message"), [
    ("density_error_max", 0.05, "density error"),
    ("ppe_residual", 3e-6, "PPE residual"),
    ("ppe_iterations", 500, "iteration cap"),
    ("n_outside", 1, "outside the domain"),
    ("max_speed", np.inf, "non-finite"),
])
def test_each_step_invariant_fires(rest, key: str, value: float, message: str) -> None:
    make, _, values, _ = rest
    with pytest.raises(AssertionError, match=message):
        make().check_values({**values, key: value}, 0.002)
