"""The effects the engine knows, in the order their hooks run within a step.

Viscosity adds its predictor term before the inflow prescribes the buffer's velocity; the
particle-changing effects (inflow, outflow, levee failure) run before the samplers (gauges,
loads) so that those see the step's final state. Imports are lazy: an effect that a scene
does not enable is not even imported.
"""

from __future__ import annotations

from collections.abc import Callable
from importlib import import_module
from typing import Any

_MODULES = (
    ("viscosity", "engine.effects.viscosity", "Viscosity"),
    ("wall_friction", "engine.effects.wall_friction", "WallFriction"),
    ("inflow", "engine.effects.inflow", "Inflow"),
    ("outflow", "engine.effects.outflow", "Outflow"),
    ("levee_failure", "engine.effects.levee_failure", "LeveeFailure"),
    ("gauges", "engine.effects.gauges", "Gauges"),
    ("loads", "engine.effects.loads", "Loads"),
)


def _lazy(module: str, cls: str) -> Callable[..., Any]:
    def factory(*args: Any) -> Any:
        return getattr(import_module(module), cls)(*args)

    return factory


REGISTRY: tuple[tuple[str, Callable[..., Any]], ...] = tuple(
    (name, _lazy(module, cls)) for name, module, cls in _MODULES
)
