"""Surface probes: where the water's pressure on a solid is read (loads, levee failure), and
the solid lattice sites they are built from (also the gauges' bed).

Geometry. Every particle starts on the scene lattice x = domain.min + (i + 1/2) dx, and walls
never move, so a solid is a set of lattice sites. Its surface, as the fluid sees it, is the set
of faces between one of its sites and a site that no solid particle occupies (voxel faces).
Each face is a probe: at the face centre, area dx^(d-1), normal n out of the solid into the
open site. For a box obstacle on the lattice this is the box; for an STL structure it is the
voxel staircase the engine built, whose projected areas are exact, so the force is the one on
the model the fluid saw (not on the STL's triangles; moments differ by O(dx)). A closed domain
side is the layer of faces in its plane whose inner site is open: where an obstacle or the
terrain stands on a side, that part carries no probe. Faces towards another solid (an obstacle
on the floor) carry none either, so no load is read where no water can be.

Pressure. At a probe x_s, Shepard interpolation from the water particles within the support,
with the hydrostatic extrapolation the walls use (engine.walls):
    p_s = sum_j W_sj (p_j + rho0 g . (x_s - x_j)) / sum_j W_sj,
clipped at 0 (water pulls on no wall). It is read only where the water covers the support,
V sum_j W_sj >= COVER_MIN (0.1; a flat wetted wall has 0.5, a wetted concave corner 0.25 in 2-D
and 0.125 in 3-D): a lone droplet 2h above a probe (cover 0.005) would otherwise load it with
rho0 g 2h through the extrapolation. Elsewhere p_s = 0. Particle pressures are those of the
step just taken (solved at the positions before the move).
Force on a solid F = -sum_s p_s A n_s, moment about c: sum_s (x_s - c) x (-p_s A n_s).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numba as nb
import numpy as np

from engine.kernel import kernel
from engine.neighbours import bin_particles, cell_index, offset_cell
from engine.particles import FLUID, NO_GROUP, STRUCTURE, WALL

if TYPE_CHECKING:
    from engine.particles import ParticleSet
    from engine.scene import Scene
    from engine.simulation import Simulation

COVER_MIN = 0.1


def is_water(kind: np.ndarray) -> np.ndarray:
    """The particles read as water: fluid (not the inflow buffer, which lies outside)."""
    return kind == FLUID


def is_solid(kind: np.ndarray) -> np.ndarray:
    """Walls and structures: particles that never move and sit on the lattice."""
    return (kind == WALL) | (kind == STRUCTURE)


@dataclass(frozen=True)
class SiteLattice:
    """The scene lattice: site i has its centre at origin + (i + 1/2) dx; the domain holds
    sites 0 <= i < cells on each axis."""

    origin: np.ndarray
    dx: float
    cells: np.ndarray

    @classmethod
    def of(cls, scene: Scene) -> SiteLattice:
        lo = np.asarray(scene.domain.min, dtype=np.float64)
        cells = np.maximum(np.rint(np.asarray(scene.domain.size) / scene.dx), 1).astype(np.int64)
        return cls(origin=lo, dx=float(scene.dx), cells=cells)

    def index(self, pos: np.ndarray) -> np.ndarray:
        return np.rint((pos - self.origin) / self.dx - 0.5).astype(np.int64)

    def centre(self, site: np.ndarray) -> np.ndarray:
        return self.origin + (site + 0.5) * self.dx


class SiteSet:
    """Membership of lattice sites (integer coordinates), by sorted linear keys."""

    def __init__(self, sites: np.ndarray) -> None:
        d = sites.shape[1]
        if len(sites):
            self.lo = sites.min(axis=0)
            self.shape = sites.max(axis=0) - self.lo + 1
        else:
            self.lo, self.shape = np.zeros(d, np.int64), np.zeros(d, np.int64)
        self.keys = np.unique(self._key(sites)) if len(sites) else np.zeros(0, np.int64)

    def _key(self, sites: np.ndarray) -> np.ndarray:
        return np.ravel_multi_index(tuple((sites - self.lo).T), tuple(self.shape))

    def contains(self, sites: np.ndarray) -> np.ndarray:
        rel = sites - self.lo
        inside = np.all((rel >= 0) & (rel < self.shape), axis=1)
        out = np.zeros(len(sites), dtype=bool)
        if self.keys.size and inside.any():
            keys = self._key(sites[inside])
            at = np.minimum(np.searchsorted(self.keys, keys), self.keys.size - 1)
            out[inside] = self.keys[at] == keys
        return out


def solid_version(sim: Simulation) -> tuple:
    """Solids change only where levee failure breaks them (other effects add and remove water
    only): its list of breaches identifies the current solid set, also after a rollback."""
    entry = sim.state.effects.get("levee_failure")
    return tuple((b["structure"], b["patch"]) for b in entry["breaches"]) if entry else ()


class Solids:
    """The lattice sites of the state's solid particles, rebuilt when they change."""

    def __init__(self, lattice: SiteLattice) -> None:
        self.lattice = lattice
        self._key: tuple | None = None
        self._sites = np.zeros((0, lattice.origin.size), np.int64)
        self._set: SiteSet | None = None

    def _refresh(self, sim: Simulation) -> None:
        key = solid_version(sim)
        if key != self._key:
            st = sim.state
            self._sites = self.lattice.index(st.position[is_solid(st.kind)])
            self._set = SiteSet(self._sites)
            self._key = key

    def sites(self, sim: Simulation) -> np.ndarray:
        self._refresh(sim)
        return self._sites

    def set(self, sim: Simulation) -> SiteSet:
        self._refresh(sim)
        return self._set


def group_of(particles: ParticleSet, ident: np.ndarray) -> np.ndarray:
    """Group index of state particles from their idents (NO_GROUP for particles an effect
    added after the initial model, e.g. inflow water)."""
    out = np.full(ident.shape, NO_GROUP, dtype=np.int64)
    if particles.group is None:
        return out
    known = ident < particles.group.size
    out[known] = particles.group[ident[known]]
    return out


def standing(sim: Simulation, particles: ParticleSet, name: str) -> np.ndarray:
    """State indices of the named obstacle's or structure's particles that are still solid."""
    st = sim.state
    if name not in particles.groups:  # a structure that gave no particles at this dx
        return np.zeros(0, dtype=np.int64)
    mine = group_of(particles, st.ident) == particles.groups.index(name)
    return np.flatnonzero(mine & is_solid(st.kind))


@dataclass
class Probes:
    point: np.ndarray  # (m, d) face centres
    normal: np.ndarray  # (m, d) unit normals, out of the solid
    site: np.ndarray  # (m, d) int: the solid site each face belongs to
    direction: np.ndarray  # (m,) int: 2 a + (1 if the normal is +e_a else 0)
    area: float

    def __len__(self) -> int:
        return len(self.direction)


def _steps(d: int) -> np.ndarray:
    """Integer unit vectors of the 2d face directions, direction 2 a + s -> (2 s - 1) e_a."""
    steps = np.zeros((2 * d, d), dtype=np.int64)
    for a in range(d):
        steps[2 * a, a], steps[2 * a + 1, a] = -1, 1
    return steps


def faces(lattice: SiteLattice, sites: np.ndarray, solid: SiteSet,
          directions: np.ndarray | None = None) -> Probes:
    """Probes on the faces of `sites` (in every direction, or the one given per site) whose
    neighbouring site across the face holds no solid particle."""
    d = lattice.origin.size
    steps = _steps(d)
    if directions is None:
        directions = np.tile(np.arange(2 * d), len(sites))
        sites = np.repeat(sites, 2 * d, axis=0)
    step = steps[directions]
    keep = ~solid.contains(sites + step)
    sites, directions, step = sites[keep], directions[keep], step[keep]
    normal = step.astype(np.float64)
    point = lattice.centre(sites) + 0.5 * lattice.dx * normal
    return Probes(point=point, normal=normal, site=sites, direction=directions,
                  area=lattice.dx ** (d - 1))


def side_sites(lattice: SiteLattice, side: str) -> tuple[np.ndarray, int]:
    """The wall sites just outside a domain side, and the face direction into the domain."""
    d = lattice.origin.size
    a, plus = "xyz".index(side[1]), side[0] == "+"
    axes = [np.arange(lattice.cells[b]) for b in range(d)]
    axes[a] = np.array([lattice.cells[a] if plus else -1])
    grids = np.meshgrid(*axes, indexing="ij")
    sites = np.stack([g.ravel() for g in grids], axis=1).astype(np.int64)
    return sites, 2 * a + (0 if plus else 1)


def side_centre(lattice: SiteLattice, side: str) -> np.ndarray:
    a = "xyz".index(side[1])
    c = lattice.origin + 0.5 * lattice.cells * lattice.dx
    c[a] = lattice.origin[a] + (lattice.cells[a] * lattice.dx if side[0] == "+" else 0.0)
    return c


def side_probes(lattice: SiteLattice, side: str, solid: SiteSet) -> Probes:
    sites, direction = side_sites(lattice, side)
    return faces(lattice, sites, solid, np.full(len(sites), direction))


@nb.njit(cache=True, parallel=True)
def _shepard(points, point_cells, pos, pressure, cell_start, order, shape, h, volume, rho_g,
             cover_min):
    m, dim = points.shape
    out = np.zeros(m)
    cover = np.zeros(m)
    r2max = 9.0 * h * h
    for s in nb.prange(m):
        sw = 0.0
        swp = 0.0
        for off in range(3**dim):
            lin = offset_cell(point_cells[s], off, shape, 1)
            if lin < 0:
                continue
            for k in range(cell_start[lin], cell_start[lin + 1]):
                j = order[k]
                r2 = 0.0
                jump = 0.0
                for a in range(dim):
                    dd = points[s, a] - pos[j, a]
                    r2 += dd * dd
                    jump += rho_g[a] * dd
                if r2 < r2max:
                    w = kernel(np.sqrt(r2), h, dim)
                    sw += w
                    swp += w * (pressure[j] + jump)
        cover[s] = volume * sw
        if cover[s] >= cover_min:
            out[s] = max(swp / sw, 0.0)
    return out, cover


class Water:
    """The state's water particles, binned in the simulation's cell grid, for reading the
    pressure at arbitrary points."""

    def __init__(self, sim: Simulation) -> None:
        st = sim.state
        mask = is_water(st.kind)
        self.pos = np.ascontiguousarray(st.position[mask])
        self.pressure = np.ascontiguousarray(st.pressure[mask])
        self.sim = sim
        g = sim.grid
        cells = cell_index(self.pos, g.origin, g.size, g.shape)
        self.cell_start, self.order = bin_particles(cells, g.n_cells)

    def pressure_at(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(p, cover) at the points: the clipped hydrostatic Shepard value, and V sum W."""
        sim, g = self.sim, self.sim.grid
        points = np.ascontiguousarray(points, dtype=np.float64)
        cells = cell_index(points, g.origin, g.size, g.shape)
        return _shepard(points, cells, self.pos, self.pressure, self.cell_start, self.order,
                        g.shape, sim.h, sim.volume, sim.rho_g, COVER_MIN)


def force_moment(probes: Probes, p: np.ndarray, centre: np.ndarray) -> tuple[np.ndarray,
                                                                              np.ndarray]:
    """Pressure force on the solid and its moment about `centre` (a scalar, the z component,
    in 2-D; a vector in 3-D)."""
    f = -(p * probes.area)[:, None] * probes.normal
    r = probes.point - centre
    if probes.point.shape[1] == 2:
        moment = np.array([np.sum(r[:, 0] * f[:, 1] - r[:, 1] * f[:, 0])])
    else:
        moment = np.cross(r, f).sum(axis=0)
    return f.sum(axis=0), moment
