"""Levee failure: breakable structures whose wall particles turn into water where the pressure
on them stays above a threshold.

Method. A breakable structure (a named obstacle box or an STL structure with `breakable`:
pressure threshold Pa, duration s, patch side m) is read through its surface probes
(engine.effects.surface: its voxel faces towards open sites, the clipped hydrostatic Shepard
pressure at each). The probes are grouped into square patches: those of one face orientation
whose solid site lies in one cube (2-D: square) of side `patch` of a grid anchored at the
structure's lower corner. Each step, a patch's pressure is the mean of its probes' (a partly
wetted patch counts its dry part as 0). A patch whose pressure has stayed above the threshold
since time t0 breaks at the end of the first step with t - t0 >= duration; dropping below
resets its timer. A break turns the structure's particles under the patch's footprint (the
horizontal square of its cube, at every height) into fluid: kind FLUID, velocity 0, pressure
the hydrostatic Shepard value of the water around (0 where it is dry). The breach goes through
the whole height, as a levee section gives way; the new faces it exposes get probes (in the
next cube of the grid), so a thick levee under lasting load erodes slab by slab.

The timers and breaches are in sim.state.effects["levee_failure"], so a watchdog rollback or a
resumed checkpoint repeats them exactly; its breach list also identifies the solid set for the
other effects (engine.effects.surface.solid_version).

Limitations: no soil mechanics (no erosion rate, no overtopping or seepage criterion), only
pressure; the broken material becomes water of the same density. An STL structure is kept as a
shell of wall_layers sites (engine.terrain.model), so breaking one opens its hollow inside.

Results (/effects/levee_failure/): breach_time, breach_centre (the mean position of the
patch's probes), breach_structure (index into the summary's structures), breach_particles,
breach_pressure; the summary lists the breaches by name and patch. Per-step diagnostic
levee_breaches: breaches so far.

Measured (tests/effects/test_levee_failure.py): a 2-D dam holding 0.08 m of water, threshold
600 Pa under its lowest upstream patch's 687 Pa, breaks at t = 0.002, 0.052, 0.102 s for
durations 0, 0.05, 0.1 s (the first step gives the first pressure) and the water flows through;
with 824 Pa, above its base pressure, it stands.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from engine.effects import Effect, StepContext
from engine.effects.surface import (
    Probes,
    SiteLattice,
    Solids,
    Water,
    faces,
    solid_version,
    standing,
)
from engine.particles import FLUID, build_particles

if TYPE_CHECKING:
    from engine.particles import ParticleSet
    from engine.scene import Breakable, Scene
    from engine.simulation import Simulation

EPS_T = 1e-9


@dataclass
class Patches:
    probes: Probes
    ids: list[str]  # "i,j[,k]:<face>", e.g. "0,0:-x"
    footprint: np.ndarray  # (patches, d-1) horizontal cube index
    inverse: np.ndarray  # (probes,) patch of each probe
    count: np.ndarray  # (patches,) probes per patch


class LeveeFailure(Effect):
    name = "levee_failure"

    def __init__(self, scene: Scene, particles: ParticleSet | None = None) -> None:
        self.particles = particles if particles is not None else build_particles(scene)
        specs: dict[str, Breakable | None] = {b.name: b.breakable for b in scene.obstacles.boxes
                                              if b.name}
        specs.update({s.name: s.breakable for s in scene.structures})
        self.structures = list(scene.effects.levee_failure.structures)
        self.spec = {name: specs[name] for name in self.structures}
        self.dim = scene.dimensions
        self.lattice = SiteLattice.of(scene)
        self.solids = Solids(self.lattice)
        p = self.particles
        self.corner = {}
        for name in self.structures:
            members = p.members(name) if name in p.groups else np.zeros(0, dtype=np.int64)
            sites = self.lattice.index(p.position[members])
            self.corner[name] = sites.min(axis=0) if len(sites) else np.zeros(self.dim, int)
        self._key: tuple | None = None
        self._patches: dict[str, Patches] = {}

    def _cube(self, name: str, sites: np.ndarray) -> np.ndarray:
        """Index of the patch cube that holds each site."""
        rel = (sites - self.corner[name] + 0.5) * self.lattice.dx / self.spec[name].patch
        return np.floor(rel).astype(np.int64)

    def patches(self, sim: Simulation) -> dict[str, Patches]:
        """Each structure's probes grouped into patches, rebuilt when a breach changed them."""
        key = solid_version(sim)
        if key != self._key:
            solid = self.solids.set(sim)
            self._patches = {}
            for name in self.structures:
                idx = standing(sim, self.particles, name)
                probes = faces(self.lattice, self.lattice.index(sim.state.position[idx]), solid)
                rows = np.column_stack([self._cube(name, probes.site), probes.direction])
                uniq, inverse, count = np.unique(rows, axis=0, return_inverse=True,
                                                 return_counts=True)
                ids = [",".join(str(c) for c in r[:-1]) + ":" + _face(int(r[-1]))
                       for r in uniq]
                self._patches[name] = Patches(probes=probes, ids=ids,
                                              footprint=uniq[:, : self.dim - 1],
                                              inverse=inverse.ravel(), count=count)
            self._key = key
        return self._patches

    def _entry(self, sim: Simulation) -> dict[str, Any]:
        return sim.state.effects.setdefault(
            self.name, {"above": {name: {} for name in self.structures}, "breaches": []})

    def after_move(self, sim: Simulation, ctx: StepContext) -> bool:
        entry = self._entry(sim)
        patches = self.patches(sim)
        water = Water(sim)
        t = sim.state.time
        due: list[tuple[str, int, float]] = []
        for name in self.structures:
            pt = patches[name]
            timers = entry["above"][name]
            if not len(pt.probes):
                timers.clear()
                continue
            p, _ = water.pressure_at(pt.probes.point)
            mean = np.bincount(pt.inverse, weights=p, minlength=len(pt.ids)) / pt.count
            above = {pt.ids[k]: k for k in np.flatnonzero(mean > self.spec[name].pressure)}
            for pid in [pid for pid in timers if pid not in above]:
                del timers[pid]
            for pid, k in above.items():
                if t - timers.setdefault(pid, t) >= self.spec[name].duration - EPS_T:
                    due.append((name, k, float(mean[k])))
        changed = False
        for name, k, pressure in due:
            changed |= self._break(sim, entry, water, name, k, pressure)
        return changed

    def _break(self, sim: Simulation, entry: dict[str, Any], water: Water, name: str, k: int,
               pressure: float) -> bool:
        """Turn the structure's standing particles under patch k's footprint into water."""
        st, pt, dh = sim.state, self._patches[name], self.dim - 1
        pid = pt.ids[k]
        entry["above"][name].pop(pid, None)
        idx = standing(sim, self.particles, name)
        cube = self._cube(name, self.lattice.index(st.position[idx]))
        idx = idx[np.all(cube[:, :dh] == pt.footprint[k], axis=1)]
        if not idx.size:  # another patch over the same footprint broke in this step
            return False
        st.pressure[idx] = water.pressure_at(st.position[idx])[0]
        st.kind[idx] = FLUID
        st.velocity[idx] = 0.0
        centre = pt.probes.point[pt.inverse == k].mean(axis=0)
        entry["breaches"].append({"structure": name, "patch": pid, "time": float(st.time),
                                  "centre": centre.tolist(), "pressure": pressure,
                                  "particles": int(idx.size)})
        return True

    def values(self, sim: Simulation) -> dict[str, float]:
        entry = sim.state.effects.get(self.name)
        return {"levee_breaches": float(len(entry["breaches"])) if entry else 0.0}

    def results(self, sim: Simulation) -> dict[str, np.ndarray]:
        entry = sim.state.effects.get(self.name) or {"breaches": []}
        b = entry["breaches"]
        return {
            "breach_time": np.array([x["time"] for x in b], dtype=np.float64),
            "breach_centre": np.array([x["centre"] for x in b],
                                      dtype=np.float64).reshape(-1, self.dim),
            "breach_structure": np.array([self.structures.index(x["structure"]) for x in b],
                                         dtype=np.int64),
            "breach_particles": np.array([x["particles"] for x in b], dtype=np.int64),
            "breach_pressure": np.array([x["pressure"] for x in b], dtype=np.float64),
        }

    def summary(self, sim: Simulation) -> dict[str, Any]:
        entry = sim.state.effects.get(self.name) or {"breaches": []}
        return {
            "structures": [{"name": n, **self.spec[n].model_dump()} for n in self.structures],
            "breaches": [dict(x) for x in entry["breaches"]],
        }


def _face(direction: int) -> str:
    """Face label of a probe direction: 2 a + 1 -> "+x", 2 a -> "-x" (a = 0)."""
    return ("+" if direction % 2 else "-") + "xyz"[direction // 2]
