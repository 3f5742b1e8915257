"""Loads: pressure force and moment time series on named targets.

A target is a closed domain side ("-x", "+x", "-y", "+y", and "-z", "+z" in 3-D; the last axis
is vertical), a named obstacle box or an STL structure. Each is represented by its surface
probes (engine.effects.surface: the voxel faces between the solid and open lattice sites, the
surface the fluid actually meets), the pressure at each probe is the clipped hydrostatic
Shepard interpolation of the water's pressure, and
    F = -sum_s p_s A n_s (n_s out of the solid),  M = sum_s (x_s - c) x f_s
about the target's reference point c: the centre of a domain side's face, an obstacle box's
centre, the mean position of a structure's particles (the centre of the shell the engine keeps
of it). In 2-D forces are per unit width and the moment
is its z component (counter-clockwise positive).

Samples are taken every `interval` s (engine.effects.series), the first at the end of the first
step: the initial state has no pressure yet. Pressure only: no viscous shear (negligible at
these Reynolds numbers), no air. A breakable target's probes follow its breaches.

Results (/effects/loads/): time (n), force (n, targets, d), moment (n, targets, 1 in 2-D or 3),
centre (targets, d); the summary lists the targets with their peak |F| and when it occurred.
Measured (tests/effects/test_loads.py, test_terrain_structure.py), largest error over the
samples: 2-D still tank, side walls 0.023 % and floor 0.010 % off rho g H^2 / 2 and rho g H L,
the side wall's moment about its base 0.15 % off rho g H^3 / 6 (the midpoint rule's
rho g H dx^2 / 12 is 0.125 %); 3-D tank side 0.14 %, floor 0.07 %, moment 0.34 %; thrust on a
2-D dam 0.035 %, its moment about its foot 0.2 %; the load on a submerged STL block on terrain
0.14 % off the weight of the water over its roof, sideways 1e-7 of it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from engine.effects import Effect, StepContext
from engine.effects.series import arrays, due, new_series, record
from engine.effects.surface import (
    Probes,
    SiteLattice,
    Solids,
    Water,
    faces,
    force_moment,
    side_centre,
    side_probes,
    solid_version,
    standing,
)
from engine.errors import SceneError
from engine.particles import build_particles
from engine.scene import SIDES

if TYPE_CHECKING:
    from engine.particles import ParticleSet
    from engine.scene import Scene
    from engine.simulation import Simulation


class Loads(Effect):
    name = "loads"

    def __init__(self, scene: Scene, particles: ParticleSet | None = None) -> None:
        spec = scene.effects.loads
        self.targets = list(spec.targets)
        inflow = scene.effects.inflow
        if inflow is not None and inflow.side in self.targets:
            raise SceneError("effects.loads.targets", f"{inflow.side!r} is the inflow side: "
                             "it has no wall to load")
        self.interval = spec.interval
        self.dim = scene.dimensions
        self.lattice = SiteLattice.of(scene)
        self.particles = particles if particles is not None else build_particles(scene)
        self.solids = Solids(self.lattice)
        self.centres = np.array([self._centre(t, scene) for t in self.targets])
        self._probes: dict[str, Probes] = {}
        self._probe_key: tuple | None = None

    def _centre(self, target: str, scene: Scene) -> np.ndarray:
        if target in SIDES:
            return side_centre(self.lattice, target)
        box = next((b for b in scene.obstacles.boxes if b.name == target), None)
        if box is not None:
            return 0.5 * (np.asarray(box.min) + np.asarray(box.max))
        if target not in self.particles.groups:
            raise SceneError("effects.loads.targets", f"structure {target!r} has no particles "
                             "at this dx (is it inside the domain?)")
        return self.particles.position[self.particles.members(target)].mean(axis=0)

    def probes(self, sim: Simulation) -> dict[str, Probes]:
        """Each target's probes, rebuilt only when a breach changed the solids."""
        key = solid_version(sim)
        if key != self._probe_key:
            solid = self.solids.set(sim)
            st = sim.state
            self._probes = {}
            for t in self.targets:
                if t in SIDES:
                    self._probes[t] = side_probes(self.lattice, t, solid)
                else:
                    sites = self.lattice.index(st.position[standing(sim, self.particles, t)])
                    self._probes[t] = faces(self.lattice, sites, solid)
            self._probe_key = key
        return self._probes

    def _sample(self, sim: Simulation) -> None:
        series = sim.state.effects.setdefault(self.name, new_series(("force", "moment")))
        probes = self.probes(sim)
        points = np.concatenate([probes[t].point for t in self.targets])
        p, _ = Water(sim).pressure_at(points)
        force, moment, start = [], [], 0
        for t, c in zip(self.targets, self.centres, strict=True):
            pr = probes[t]
            f, m = force_moment(pr, p[start:start + len(pr)], c)
            start += len(pr)
            force.append(f)
            moment.append(m)
        record(series, sim.state.time, self.interval, force=np.array(force),
               moment=np.array(moment))

    def after_move(self, sim: Simulation, ctx: StepContext) -> bool:
        series = sim.state.effects.get(self.name)
        if series is None or due(series, sim.state.time, self.interval):
            self._sample(sim)
        return False

    def results(self, sim: Simulation) -> dict[str, np.ndarray]:
        n, d = len(self.targets), self.dim
        series = sim.state.effects.get(self.name) or new_series(("force", "moment"))
        out = arrays(series, {"force": (n, d), "moment": (n, 1 if d == 2 else 3)})
        out["centre"] = self.centres
        return out

    def summary(self, sim: Simulation) -> dict[str, Any]:
        res = self.results(sim)
        targets = []
        for k, t in enumerate(self.targets):
            entry: dict[str, Any] = {"name": t, "centre": self.centres[k].tolist()}
            if res["time"].size:
                mag = np.linalg.norm(res["force"][:, k], axis=1)
                i = int(np.argmax(mag))
                entry.update(force_max=float(mag[i]), time_of_max=float(res["time"][i]),
                             force_final=res["force"][-1, k].tolist())
            targets.append(entry)
        return {"targets": targets, "samples": int(res["time"].size),
                "interval_s": self.interval}

