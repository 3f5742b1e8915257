"""Gauges: water-surface elevation and depth-averaged velocity at fixed horizontal points.

Method. The water column over a gauge at horizontal position x_g is integrated with the
(d-1)-dimensional quintic kernel of the horizontal distance (engine.kernel, dim = d - 1):
    D = sum_j V W(|x_g - x_j,h|) / sum_c A_c W(|x_g - x_c|),
over the water particles j (volume V = dx^d) and, in the denominator, the wet lattice columns c
within the support (area A_c = dx^(d-1); a column is wet when a water particle stands in it).
For particles on the lattice the numerator is sum_c A_c W_c D_c with D_c = n_c dx the column's
water depth, so D is the kernel-weighted mean depth of the wet columns: exact for still water,
also next to a side wall or an emerging obstacle, where the support is cut. The bed is the same
weighted mean of the columns' beds, eta = bed + D. A column's bed is the top face of its
highest solid lattice site inside the domain (the domain floor where there is none): the voxel
ground of a terrain (within dx/2 of the STL height, the ground the particles stand on), or the
top of an obstacle or structure (after a levee breach, the breached ground). A gauge with no wet
column reads depth 0, eta = bed, velocity 0; one whose wet columns carry under a quarter of
the weight (a splash) divides by that quarter instead (SPARSE_SHARE). The velocity is the
kernel-weighted mean of the water's horizontal velocities over the column (a volume average,
so depth-averaged).

Limitations: under an overhang (a bridge deck, a box that does not reach the ground) the bed
is the overhang's top, so place gauges in the open; eta is smoothed over the support 3h; the
level of water piled into a thin splash is its volume per area, not its highest particle.
Within 3h of a wall the support is cut and the sum no longer cancels small horizontal
displacements of the particles: a 0.003 dx shift of the next column of particles changes it
by 0.1 %, so gauges beside walls are less exact than in the open (figures below).

Samples every `interval` s (engine.effects.series), the first one at t = 0 when the
simulation is built. Results (/effects/gauges/): time (n), eta (n, gauges), depth (n, gauges),
velocity (n, gauges, d-1), at (gauges, d-1); the summary names the gauges with their extremes.
Measured (tests/effects/test_gauges.py, test_terrain_structure.py): a still 2-D tank round an
emerging pier and over a submerged step reads its fill height to 1e-15 at t = 0 everywhere;
after 25 steps within 3e-5 H in the open and 2.6e-4 H beside the wall and the pier; over 0.3 s
3.2e-4 H in the open, 2.4e-3 H (0.05 dx) 2 mm from the wall. 3-D over terrain and a roof: exact
at t = 0. A dam-break gauge in the column falls from 2a to 1.22a by T = 2; one on the floor at
2a wets while the particles' front crosses its support.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import h5py
import numba as nb
import numpy as np

from engine.effects import Effect, StepContext
from engine.effects.series import arrays, due, new_series, record
from engine.effects.surface import SiteLattice, Solids, is_water, solid_version
from engine.kernel import kernel

if TYPE_CHECKING:
    from engine.particles import ParticleSet
    from engine.scene import Scene
    from engine.simulation import Simulation

FIELDS = ("eta", "depth", "velocity")
# Water whose wet columns carry less than this share of the gauge's column weight is read as
# spread over that share: a lone particle near the rim of the support sits in a column whose
# centre has almost no weight, and dividing by that read a splash over Monai's dry gauges at
# dx 0.05 m as 1.8e5 m of water. A quarter bounds a lone particle's reading to about dx.
SPARSE_SHARE = 0.25


@nb.njit(cache=True, parallel=True)
def column_sums(points, pos_h, vel_h, h, col_lo, ncol, dx, origin_h):
    """Per gauge g: S = sum_j W(|x_g - x_j|) and sum_j W u_j over the water particles (the
    (d-1)-dimensional kernel), and which of the ncol^(d-1) lattice columns from col_lo[g]
    hold a particle."""
    n_g, dh = points.shape
    s = np.zeros(n_g)
    su = np.zeros((n_g, dh))
    occupied = np.zeros((n_g, ncol**dh), dtype=np.bool_)
    r2max = 9.0 * h * h
    for g in nb.prange(n_g):
        for j in range(pos_h.shape[0]):
            r2 = 0.0
            for a in range(dh):
                d = points[g, a] - pos_h[j, a]
                r2 += d * d
            if r2 < r2max:
                w = kernel(np.sqrt(r2), h, dh)
                s[g] += w
                for a in range(dh):
                    su[g, a] += w * vel_h[j, a]
            lin = 0
            stride = 1
            for a in range(dh):
                c = int(np.floor((pos_h[j, a] - origin_h[a]) / dx)) - col_lo[g, a]
                if c < 0 or c >= ncol:
                    lin = -1
                    break
                lin += c * stride
                stride *= ncol
            if lin >= 0:
                occupied[g, lin] = True
    return s, su, occupied


def read_gauges(result_h5: Path) -> tuple[np.ndarray, np.ndarray]:
    """The sample times (n) and surface heights eta (n, gauges) a run wrote to result.h5."""
    with h5py.File(result_h5, "r") as f:
        return f["effects/gauges/time"][()], f["effects/gauges/eta"][()]


class Gauges(Effect):
    name = "gauges"

    def __init__(self, scene: Scene, particles: ParticleSet | None = None) -> None:
        spec = scene.effects.gauges
        self.names = [g.name for g in spec.points]
        self.at = np.array([g.at for g in spec.points], dtype=np.float64)
        self.interval = spec.interval
        self.dim = scene.dimensions
        self.lattice = lat = SiteLattice.of(scene)
        self.solids = Solids(lat)
        dh = self.dim - 1
        reach = math.ceil(scene.support / scene.dx) + 1
        self.ncol = 2 * reach + 1
        # The columns around each gauge, in column_sums' order (first axis fastest).
        lin = np.arange(self.ncol**dh)
        offsets = np.stack([(lin // self.ncol**a) % self.ncol for a in range(dh)], axis=1)
        origin_h, cells_h = lat.origin[:dh], lat.cells[:dh]
        self.col_lo = np.floor((self.at - origin_h) / lat.dx).astype(np.int64) - reach
        self.columns = self.col_lo[:, None, :] + offsets[None]  # (G, C, d-1)
        inside = np.all((self.columns >= 0) & (self.columns < cells_h), axis=2)
        r = np.linalg.norm(self.at[:, None, :] - (origin_h + (self.columns + 0.5) * lat.dx),
                           axis=2)
        w = np.array([[kernel(x, scene.h, dh) for x in row] for row in r])
        self.weights = np.where(inside, w * lat.dx**dh, 0.0)
        self.column_key = np.where(
            inside, np.ravel_multi_index(tuple(np.moveaxis(np.clip(self.columns, 0, cells_h - 1),
                                                           2, 0)), tuple(cells_h)), 0)
        self._bed_key: tuple | None = None
        self._bed = np.zeros(0)

    def beds(self, sim: Simulation) -> np.ndarray:
        """(G, C) bed height of each gauge's columns: the top of the highest solid site inside
        the domain, else the domain floor."""
        key = solid_version(sim)
        if key != self._bed_key:
            lat, dh = self.lattice, self.dim - 1
            sites = self.solids.sites(sim)
            k = sites[:, dh]
            inside = np.all((sites[:, :dh] >= 0) & (sites[:, :dh] < lat.cells[:dh]), axis=1)
            inside &= (k >= 0) & (k < lat.cells[dh])
            top = np.full(int(np.prod(lat.cells[:dh])), -1, dtype=np.int64)
            flat = np.ravel_multi_index(tuple(sites[inside, :dh].T), tuple(lat.cells[:dh]))
            np.maximum.at(top, flat, k[inside])
            self._bed = lat.origin[dh] + (top[self.column_key] + 1) * lat.dx
            self._bed_key = key
        return self._bed

    def read(self, sim: Simulation) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(eta, depth, velocity) at the gauges in the current state."""
        st, dh = sim.state, self.dim - 1
        water = is_water(st.kind)
        pos_h = np.ascontiguousarray(st.position[water, :dh])
        vel_h = np.ascontiguousarray(st.velocity[water, :dh])
        s, su, occupied = column_sums(self.at, pos_h, vel_h, sim.h, self.col_lo, self.ncol,
                                      self.lattice.dx, self.lattice.origin[:dh])
        bed_c = self.beds(sim)
        wet_w = np.where(occupied, self.weights, 0.0)
        norm = wet_w.sum(axis=1)
        wet = norm > 0
        safe = np.where(wet, norm, 1.0)
        spread = np.maximum(norm, SPARSE_SHARE * self.weights.sum(axis=1))
        depth = np.where(wet, sim.volume * s / spread, 0.0)
        bed_dry = (self.weights * bed_c).sum(axis=1) / self.weights.sum(axis=1)
        bed = np.where(wet, (wet_w * bed_c).sum(axis=1) / safe, bed_dry)
        velocity = np.where((s > 0)[:, None], su / np.where(s > 0, s, 1.0)[:, None], 0.0)
        return bed + depth, depth, velocity

    def _sample(self, sim: Simulation) -> None:
        series = sim.state.effects.setdefault(self.name, new_series(FIELDS))
        eta, depth, velocity = self.read(sim)
        record(series, sim.state.time, self.interval, eta=eta, depth=depth, velocity=velocity)

    def attach(self, sim: Simulation) -> None:
        if self.name not in sim.state.effects:  # a resumed run has its samples already
            self._sample(sim)

    def after_move(self, sim: Simulation, ctx: StepContext) -> bool:
        if due(sim.state.effects[self.name], sim.state.time, self.interval):
            self._sample(sim)
        return False

    def results(self, sim: Simulation) -> dict[str, np.ndarray]:
        n, dh = len(self.names), self.dim - 1
        series = sim.state.effects.get(self.name) or new_series(FIELDS)
        out = arrays(series, {"eta": (n,), "depth": (n,), "velocity": (n, dh)})
        out["at"] = self.at
        return out

    def summary(self, sim: Simulation) -> dict[str, Any]:
        res = self.results(sim)
        gauges = []
        for k, name in enumerate(self.names):
            entry: dict[str, Any] = {"name": name, "at": self.at[k].tolist()}
            if res["time"].size:
                eta = res["eta"][:, k]
                i = int(np.argmax(eta))
                speed = np.linalg.norm(res["velocity"][:, k], axis=1)
                entry.update(eta_max=float(eta[i]), time_of_eta_max=float(res["time"][i]),
                             eta_min=float(eta.min()), depth_max=float(res["depth"][:, k].max()),
                             speed_max=float(speed.max()))
            gauges.append(entry)
        return {"gauges": gauges, "samples": int(res["time"].size),
                "interval_s": self.interval}
