"""Stability watchdog: detect a blow-up, roll back to the last good snapshot, shrink dt.

Signs of a blow-up after a step: a non-finite value, a speed above `speed_limit` (a stated
multiple of the free-fall speed of the scene's water column, sqrt(2 g H)), a density error
above `density_limit`, or fluid that has left the domain through a closed wall. On one, the
run goes back to the older of the last two in-memory snapshots (taken every `every` steps, so
25-50 steps back), the step size is halved, and the event is recorded; after `max_rollbacks`
the run fails with the reason. The step size recovers by x1.25 per `every` clean steps, up to
the scene's own.

Why the older snapshot: a blow-up past the step bound grows for tens of steps before it trips a
sign, so the last snapshot can already hold it. The jittered still tank at twice its step bound
went back to a state moving at 2.3 m/s (its last snapshot, 0.02 s before the trouble) and
ended its 1 s at 0.83 m/s; from the older snapshot it settles. A snapshot taken as a barrier
(at a checkpoint written to disk) drops the older one, so a rollback never goes back past the
checkpoint on disk.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from typing import Any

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
    restored: Any = None  # the `extra` of the snapshot the last rollback went back to
    _snapshots: list[tuple[State, Any]] = field(default_factory=list)  # oldest first, <= 2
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

    def snapshot(self, sim: Simulation, extra: Any = None, barrier: bool = False) -> None:
        """Keep a copy of the state (and `extra`, what the caller needs to take back with it);
        a barrier forgets the older ones."""
        if barrier:
            self._snapshots.clear()
        self._snapshots.append((copy.deepcopy(sim.state), extra))
        del self._snapshots[:-2]

    def after_step(self, sim: Simulation, values: dict) -> bool:
        """True if the step stands; False if the run was rolled back."""
        reason = self.trouble(values)
        if reason is None:
            self._clean += 1
            if self._clean % self.every == 0:
                sim.dt_scale = min(1.0, sim.dt_scale * 1.25)
            return True
        if not self._snapshots or len(self.events) >= self.max_rollbacks:
            raise SimulationError(
                f"unstable at t = {values['time']:.4g} s: {reason}"
                + (f" (after {len(self.events)} rollbacks)" if self.events else "")
            )
        state, self.restored = self._snapshots[0]
        del self._snapshots[1:]
        self.events.append({"time": values["time"], "step": sim.state.step, "reason": reason,
                            "rolled_back_to": state.time, "dt_scale": sim.dt_scale * 0.5})
        sim.state = copy.deepcopy(state)
        sim.dt_scale *= 0.5
        sim.rebuild()
        sim.solver.invalidate()  # built for a state that is gone
        self._clean = 0
        return False
