"""Time-step policy (method.md step 6).

dt = min(C_cfl h / max|u|, C_visc h^2 / nu, C_f sqrt(h / max|a|), dt_max), or a fixed dt the
scene asks for; a fixed dt above the CFL bound is allowed but reported.

|a| is the explicit body force (gravity), not the pressure acceleration: the pressure force is
implicit, and the density-invariance part of it scales as 1 / dt^2, so feeding it back into
the step made dt and the pressure chase each other down (seen in the 2-D dam break: dt fell
from 2e-4 s to 1e-75 s in a hundred steps).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from engine.scene import Scene

# The CFL number a fixed dt is checked against when the scene gives none.
REFERENCE_CFL = 0.25


@dataclass(frozen=True)
class StepChoice:
    dt: float
    cfl_bound: float  # the adaptive bound at this moment (inf when nothing moves)
    violates_cfl: bool


def choose_dt(scene: Scene, max_speed: float, max_accel: float) -> StepChoice:
    ts, h, nu = scene.time_step, scene.h, scene.nu
    cfl = ts.cfl if ts.cfl is not None else REFERENCE_CFL
    bounds = [math.inf]
    if max_speed > 0:
        bounds.append(cfl * h / max_speed)
    if nu > 0:
        bounds.append(ts.viscous * h * h / nu)
    if max_accel > 0:
        bounds.append(ts.force * math.sqrt(h / max_accel))
    bound = min(bounds)
    if ts.fixed:
        return StepChoice(ts.dt, bound, ts.dt > bound * (1 + 1e-9))
    dt = bound if ts.max is None else min(bound, ts.max)
    return StepChoice(dt, bound, False)


def nominal_dt(scene: Scene) -> float:
    """The step a still scene starts with: the fixed dt, or the adaptive bound under gravity."""
    g = math.sqrt(sum(c * c for c in scene.gravity_vector))
    return choose_dt(scene, 0.0, g).dt
