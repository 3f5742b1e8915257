"""Stability watchdog: detect a blow-up, roll back to the last good snapshot, shrink dt.

Signs of a blow-up after a step: a non-finite value, a speed above `speed_limit` (a stated
multiple of the free-fall speed of the scene's water column, sqrt(2 g H)), a density error
above `density_limit`, or fluid that has left the domain through a closed wall. On one, the
run goes back to the last in-memory snapshot (taken every `every` steps), the step size is
halved, and the event is recorded; after `max_rollbacks` the run fails with the reason. The
step size recovers by x1.25 per `every` clean steps, up to the scene's own.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field

from engine.errors import SimulationError
from engine.simulation import Simulation, State

SPEED_FACTOR = 5.0  # speed limit = SPEED_FACTOR * sqrt(2 g H) + extra


@dataclass
class Watchdog:
    speed_limit: float
    density_limit: float = 0.3
    every: int = 25
    max_rollbacks: int = 6
    events: list[dict] = field(default_factory=list)
    _snapshot: State | None = None
    _clean: int = 0

    def trouble(self, values: dict) -> str | None:
        speed = values["max_speed"]
        if not all(math.isfinite(v) for v in values.values()):
            return "non-finite values"
        if speed > self.speed_limit:
            return f"speed {speed:.3g} m/s above the limit {self.speed_limit:.3g} m/s"
        if values["density_error_max"] > self.density_limit:
            return f"density error {values['density_error_max']:.2f} above {self.density_limit}"
        if values["n_outside"] > 0:
            return f"{int(values['n_outside'])} fluid particles outside the closed domain"
        return None

    def snapshot(self, sim: Simulation) -> None:
        self._snapshot = copy.deepcopy(sim.state)

    def after_step(self, sim: Simulation, values: dict) -> bool:
        """True if the step stands; False if the run was rolled back."""
        reason = self.trouble(values)
        if reason is None:
            self._clean += 1
            if self._clean % self.every == 0:
                sim.dt_scale = min(1.0, sim.dt_scale * 1.25)
            return True
        if self._snapshot is None or len(self.events) >= self.max_rollbacks:
            raise SimulationError(
                f"unstable at t = {values['time']:.4g} s: {reason}"
                + (f" (after {len(self.events)} rollbacks)" if self.events else "")
            )
        self.events.append({"time": values["time"], "step": sim.state.step, "reason": reason,
                            "rolled_back_to": self._snapshot.time,
                            "dt_scale": sim.dt_scale * 0.5})
        sim.state = copy.deepcopy(self._snapshot)
        sim.dt_scale *= 0.5
        sim.rebuild()
        self._clean = 0
        return False
