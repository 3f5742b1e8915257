"""Initial particle model of a scene: fluid and wall particles on one lattice.

The lattice is x = domain.min + (i + 1/2) dx on every axis. Wall particles fill
`scene.wall_layers` layers outside every closed side of the domain box, its faces rounded to
the lattice (tank_faces), so that fluid next to a wall has full kernel support, and the inside
of obstacle boxes; fluid fills the fluid boxes minus the
obstacles. Terrain scenes add the terrain model's particles (engine.terrain).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from engine.errors import SceneError
from engine.scene import SIDES, Box, Scene
from engine.terrain.lattice import lattice_cells

FLUID, WALL, STRUCTURE, BUFFER = 0, 1, 2, 3  # BUFFER: the inflow's (engine.effects.inflow)
NO_GROUP = -1
DEFAULT_MAX_PARTICLES = 5_000_000


@dataclass
class ParticleSet:
    position: np.ndarray  # (N, d)
    kind: np.ndarray  # (N,) int8: FLUID, WALL, STRUCTURE
    terrain: Any = None  # engine.terrain.model.TerrainModel for terrain scenes
    # Wall particles of named obstacles and structures: group[k] indexes groups (NO_GROUP
    # for the rest). A state's particle k of the initial model is group[state.ident[k]].
    group: np.ndarray | None = None
    groups: tuple[str, ...] = ()

    def members(self, name: str) -> np.ndarray:
        """Initial-model indices of the wall particles of a named obstacle or structure."""
        return np.flatnonzero(self.group == self.groups.index(name))

    @property
    def n_fluid(self) -> int:
        return int(np.count_nonzero(self.kind == FLUID))


def _axis_range(lo: float, hi: float, origin: float, dx: float) -> np.ndarray:
    """Lattice indices i with origin + (i + 1/2) dx inside [lo, hi]; at least one index, so a
    box thinner than dx still gets a layer of particles."""
    first = int(np.ceil((lo - origin) / dx - 0.5 - 1e-9))
    last = int(np.floor((hi - origin) / dx - 0.5 + 1e-9))
    if last < first:
        first = last = int(np.floor((0.5 * (lo + hi) - origin) / dx))
    return np.arange(first, last + 1)


def _index_box(box: Box, origin: np.ndarray, dx: float) -> list[tuple[int, int]]:
    """The box's lattice sites as a half-open index range [first, last + 1) per axis."""
    out = []
    for lo, hi, o in zip(box.min, box.max, origin, strict=True):
        idx = _axis_range(lo, hi, o, dx)
        out.append((int(idx[0]), int(idx[-1]) + 1))
    return out


def union_counts(fluid: list[Box], obstacles: list[Box], origin: np.ndarray,
                 dx: float) -> tuple[int, int]:
    """(fluid sites, obstacle sites) of the lattice, as build_particles makes them: the union
    of the obstacle boxes, and the union of the fluid boxes minus the obstacles; counted on the
    grid of the boxes' own index bounds (no site is allocated), so overlapping boxes (a
    staircase of steps, a fluid box over a beach) are counted once."""
    boxes = [_index_box(b, origin, dx) for b in (*fluid, *obstacles)]
    if not boxes:
        return 0, 0
    d = len(boxes[0])
    cuts = [np.unique([v for b in boxes for v in b[a]]) for a in range(d)]
    grids = np.meshgrid(*[c[:-1] for c in cuts], indexing="ij")
    covered = []
    for group in (boxes[: len(fluid)], boxes[len(fluid):]):
        inside = np.zeros(grids[0].shape, dtype=bool)
        for b in group:
            inside |= np.logical_and.reduce([(g >= b[a][0]) & (g < b[a][1])
                                             for a, g in enumerate(grids)])
        covered.append(inside)
    volume = np.ones(grids[0].shape, dtype=np.float64)
    for a, c in enumerate(cuts):
        shape = [1] * d
        shape[a] = c.size - 1
        volume = volume * np.diff(c).astype(np.float64).reshape(shape)
    return int(volume[covered[0] & ~covered[1]].sum()), int(volume[covered[1]].sum())


def _lattice_points(box: Box, origin: np.ndarray, dx: float) -> np.ndarray:
    axes = [origin[a] + (_axis_range(lo, hi, origin[a], dx) + 0.5) * dx
            for a, (lo, hi) in enumerate(zip(box.min, box.max, strict=True))]
    grids = np.meshgrid(*axes, indexing="ij")
    return np.stack([g.ravel() for g in grids], axis=1)


def _inside_any(points: np.ndarray, boxes: list[Box]) -> np.ndarray:
    inside = np.zeros(points.shape[0], dtype=bool)
    for box in boxes:
        lo, hi = np.asarray(box.min), np.asarray(box.max)
        inside |= np.all((points >= lo) & (points <= hi), axis=1)
    return inside


def tank_faces(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """The faces of the tank the wall particles make: the domain box rounded to a whole number
    of spacings from domain.min (engine.terrain.lattice.lattice_cells). A domain 3.22 m long at
    dx = 0.06 m has its end wall's face at 3.24 m, where fluid particles can rest at 3.21 m
    and move beyond 3.22 m without touching the wall."""
    lo = np.asarray(scene.domain.min, dtype=np.float64)
    return lo, lo + lattice_cells(scene) * scene.dx


def _wall_shell(scene: Scene) -> np.ndarray:
    """Wall particles outside the closed sides of the domain box; beyond the inflow side, the
    continuation of the other sides' walls under and beside the inflow buffer."""
    d, dx, layers = scene.dimensions, scene.dx, scene.wall_layers
    lo, hi = tank_faces(scene)
    n = lattice_cells(scene)
    axes = [lo[a] + (np.arange(-layers, n[a] + layers) + 0.5) * dx for a in range(d)]
    grids = np.meshgrid(*axes, indexing="ij")
    pts = np.stack([g.ravel() for g in grids], axis=1)
    below, above = pts < lo, pts > hi
    outside_closed = np.zeros(pts.shape[0], dtype=bool)
    outside_open = np.zeros(pts.shape[0], dtype=bool)
    inflow = scene.effects.inflow.side if scene.effects.inflow is not None else None
    for a in range(d):
        for sign, mask in (("-", below[:, a]), ("+", above[:, a])):
            side = f"{sign}{'xyz'[a]}"
            if side == inflow:  # no wall, but the bed and sides go on under the buffer
                continue
            if side in scene.domain.open_sides:
                outside_open |= mask
            else:
                outside_closed |= mask
    return pts[outside_closed & ~outside_open]


def estimate_particle_count(scene: Scene) -> int:
    """Particle count of the scene's model, computed without allocating it."""
    d, dx, layers = scene.dimensions, scene.dx, scene.wall_layers
    origin = np.asarray(scene.domain.min)
    n = np.maximum(np.rint(np.asarray(scene.domain.size) / dx), 1)
    n_fluid, n_obstacle = union_counts(scene.fluid.boxes, scene.obstacles.boxes, origin, dx)
    closed = [s for s in SIDES[: 2 * d] if s not in scene.domain.open_sides]
    shell = float(np.prod(n + 2 * layers) - np.prod(n)) * len(closed) / (2 * d)
    total = n_fluid + n_obstacle + int(shell)
    if scene.terrain is not None:
        from engine.terrain.model import estimate_terrain_particles

        tf, tw = estimate_terrain_particles(scene)
        total += tf + tw
    return total


def check_size(scene: Scene, max_particles: int | None) -> int:
    limit = DEFAULT_MAX_PARTICLES if max_particles is None else max_particles
    count = estimate_particle_count(scene)
    if count > limit:
        raise SceneError(
            "dx", f"the scene needs about {count:,} particles, over the limit of {limit:,}; "
            "increase dx or shrink the domain"
        )
    return count


def build_particles(scene: Scene, max_particles: int | None = None) -> ParticleSet:
    """The scene's initial particles, refused with a SceneError if there are too many or none."""
    check_size(scene, max_particles)
    origin = np.asarray(scene.domain.min, dtype=np.float64)
    dx = scene.dx
    obstacles = scene.obstacles.boxes
    parts, kinds, groups = [], [], []
    names: list[str] = []
    model = None

    def add(points: np.ndarray, kind: int, name: str | None = None) -> None:
        parts.append(points)
        kinds.append(np.full(len(points), kind, dtype=np.int8))
        if name is not None:
            names.append(name)
        groups.append(np.full(len(points), len(names) - 1 if name else NO_GROUP, np.int16))

    # Obstacles first: where a thin obstacle is snapped onto a fluid lattice site, the
    # de-duplication below keeps the wall particle.
    for box in obstacles:
        add(_lattice_points(box, origin, dx), WALL, box.name)
    for box in scene.fluid.boxes:
        pts = _lattice_points(box, origin, dx)
        add(pts[~_inside_any(pts, obstacles)], FLUID)
    if scene.terrain is not None:
        from engine.terrain.model import build_terrain_model

        model = build_terrain_model(scene)
        add(model.fluid, FLUID)
        add(model.wall, WALL)
        for name, walls in model.structure_walls.items():
            add(walls, STRUCTURE, name)
    add(_wall_shell(scene), WALL)
    if scene.effects.inflow is not None:
        from engine.effects.inflow import buffer_bed

        add(buffer_bed(scene, model), WALL)
    position = np.concatenate(parts).astype(np.float64)
    kind = np.concatenate(kinds)
    group = np.concatenate(groups)
    # Several fluid boxes may overlap: keep one particle per lattice site.
    key = np.rint((position - origin) / dx - 0.5).astype(np.int64)
    _, first = np.unique(key, axis=0, return_index=True)
    first.sort()
    position, kind, group = position[first], kind[first], group[first]
    if not np.any(kind == FLUID) and scene.effects.inflow is None:
        raise SceneError("fluid", "no fluid particles were created (fluid boxes lie inside "
                         "obstacles or are empty at this dx)")
    return ParticleSet(position=position, kind=kind, terrain=model, group=group,
                       groups=tuple(names))
