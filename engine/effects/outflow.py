"""Open sides (scene domain.open_sides): water leaves the domain there and is removed.

An open side has no wall, and the bed and side walls stop at it, so water reaching it loses
kernel support on the outer side, is flagged as free surface (p = rho0 |g| dx / 2 or 0) and
falls or flows out freely: the outlet imposes no pressure that could reflect a wave back. A
fluid particle is removed as soon as it is beyond the side. Enabled by the scene's open sides
alone; a closed box never builds it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from engine.effects import Effect, StepContext
from engine.particles import FLUID

if TYPE_CHECKING:
    from engine.particles import ParticleSet
    from engine.scene import Scene
    from engine.simulation import Simulation


class Outflow(Effect):
    name = "outflow"

    def __init__(self, scene: Scene, particles: ParticleSet | None = None) -> None:
        d = scene.dimensions
        lo = np.full(d, -np.inf)
        hi = np.full(d, np.inf)
        for side in scene.domain.open_sides:
            a = "xyz".index(side[1])
            if side[0] == "-":
                lo[a] = scene.domain.min[a]
            else:
                hi[a] = scene.domain.max[a]
        self.lo, self.hi = lo, hi
        self.volume = scene.dx**d

    def attach(self, sim: Simulation) -> None:
        sim.state.effects.setdefault(self.name, {"removed": 0})

    def after_move(self, sim: Simulation, ctx: StepContext) -> bool:
        # Over all particles: an earlier effect of this step may have re-ordered them.
        st = sim.state
        gone = np.any((st.position < self.lo) | (st.position > self.hi), axis=1)
        gone &= st.kind == FLUID
        if not gone.any():
            return False
        st.effects[self.name]["removed"] += int(gone.sum())
        st.permute(np.flatnonzero(~gone))
        return True

    def values(self, sim: Simulation) -> dict[str, float]:
        return {"outflow_removed": float(sim.state.effects.get(self.name, {}).get("removed", 0))}

    def summary(self, sim: Simulation) -> dict[str, Any]:
        removed = sim.state.effects[self.name]["removed"]
        return {"removed_particles": removed, "removed_volume": removed * self.volume}
