"""The particle model of a terrain scene: fluid over the ground, wall layers under it.

All particles sit on the scene lattice (engine.terrain.lattice), so fluid and wall particles are
never closer than dx to each other and the union of fluid and walls is a perfect lattice near the
ground (no initial density error). Per lattice column with ground height zt:
- solid: lattice points at or below zt (or inside a structure);
- fluid: points above zt, below the still-water level and inside the domain, outside structures,
  and (fill="sea") connected to the sea, i.e. to the water over the deepest ground: a low plain
  behind a levee stays dry instead of being filled to sea level;
- wall: solid points within `wall_layers` cells (>= 3h) of any non-solid point, in every column,
  so any water that arrives later has full kernel support. The engine only activates walls near
  fluid, so dry land costs nothing there. Domain-box walls are the engine's, not ours.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
from scipy import ndimage

from engine.errors import SceneError, TerrainError
from engine.scene import Scene
from engine.terrain.heightfield import HeightField
from engine.terrain.lattice import Lattice, scene_lattice
from engine.terrain.solid import Block, voxelise_solid
from engine.terrain.stl import DEFAULT_MAX_TRIANGLES, check_terrain_covers, read_stl

_REPO = Path(__file__).resolve().parents[2]
# Above this many lattice columns the estimate samples a coarser grid instead of the lattice.
_EXACT_ESTIMATE_COLUMNS = 2_000_000
# 3-D connectivity labelling above this many cells falls back to column (2-D) connectivity.
_MAX_LABEL_CELLS = 60_000_000


@dataclass
class TerrainModel:
    fluid: np.ndarray  # (Nf, 3) float64
    wall: np.ndarray  # (Nw, 3) terrain wall particles
    structure_walls: dict[str, np.ndarray]  # name -> (n, 3) structure particles
    height: HeightField  # ground height at the lattice columns
    lattice: Lattice
    still_water_level: float
    info: dict[str, Any] = field(default_factory=dict)

    def height_at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return self.height.at(x, y)


def resolve_path(ref: str, base_dir: str | Path | None = None) -> Path:
    """A scene's STL reference: absolute, else relative to base_dir (the scene file's folder),
    the working directory, or the repository root (where examples/ lives)."""
    p = Path(ref).expanduser()
    if p.is_absolute():
        return p
    candidates = [Path(base_dir) / p] if base_dir is not None else []
    candidates += [Path.cwd() / p, _REPO / p]
    for c in candidates:
        if c.is_file():
            return c
    tried = ", ".join(str(c) for c in candidates)
    hint = ""
    if "examples/" in p.as_posix():
        hint = "; the example terrains are written by `runup terrain demo` / `runup terrain monai`"
    raise TerrainError(f"terrain file {ref!r} not found (tried {tried}){hint}")


# A scene is usually estimated and then built: keep the last ground heights.
_HEIGHT_CACHE: dict[tuple, HeightField] = {}


def _ground(scene: Scene, lat: Lattice, base_dir: str | Path | None, max_triangles: int):  # noqa: ANN202
    path = resolve_path(scene.terrain.stl, base_dir)
    st = path.stat()
    key = (str(path), st.st_mtime_ns, st.st_size, lat, max_triangles)
    if key in _HEIGHT_CACHE:
        return _HEIGHT_CACHE[key]
    mesh = read_stl(path, max_triangles)
    check_terrain_covers(mesh, scene.domain)
    hf = HeightField.from_mesh(mesh, lat.xs, lat.ys)
    if hf.missing.any():
        i, j = np.argwhere(hf.missing)[0]
        raise TerrainError(
            f"the terrain does not cover the domain's x-y footprint: {int(hf.missing.sum())} of "
            f"{lat.columns} lattice columns have no terrain under them, e.g. at "
            f"x={lat.xs[i]:g}, y={lat.ys[j]:g} (a hole in the surface?)"
        )
    _HEIGHT_CACHE.clear()
    _HEIGHT_CACHE[key] = hf
    return hf


def _first_above(zs: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Index of the first lattice level strictly above z (points at z itself are solid)."""
    return np.searchsorted(zs, z, side="right")


def _wall_floor(ka: np.ndarray, nz: int, r: int) -> np.ndarray:
    """Lowest wall level per column: a solid point (c, k) is a wall if some non-solid point lies
    within r cells; the nearest non-solid point of column c' is its lowest one, ka(c')."""
    nx, ny = ka.shape
    big = np.iinfo(np.int64).max // 4
    air = np.where(ka < nz, ka, big).astype(np.int64)  # a column with no air gives no walls
    padded = np.full((nx + 2 * r, ny + 2 * r), big, dtype=np.int64)
    padded[r : r + nx, r : r + ny] = air
    kw = np.full((nx, ny), big, dtype=np.int64)
    for di in range(-r, r + 1):
        for dj in range(-r, r + 1):
            d2 = di * di + dj * dj
            if d2 > r * r:
                continue
            reach = int(np.floor(np.sqrt(r * r - d2) + 1e-9))
            shifted = padded[r + di : r + di + nx, r + dj : r + dj + ny]
            np.minimum(kw, shifted - reach, out=kw)
    return np.clip(kw, 0, nz)


def _column_runs(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Lattice indices (i, j, k) with lo[i, j] <= k < hi[i, j]."""
    n = np.maximum(hi - lo, 0)
    flat = n.ravel()
    cols = np.repeat(np.arange(flat.size), flat)
    offs = np.arange(cols.size) - np.repeat(np.cumsum(flat) - flat, flat)
    k = lo.ravel()[cols] + offs
    i, j = np.divmod(cols, n.shape[1])
    return i, j, k


def _no_fluid(scene: Scene, hf: HeightField, lat: Lattice, why: str = "") -> SceneError:
    swl = scene.still_water_level
    zmin, zmax = float(np.nanmin(hf.z)), float(np.nanmax(hf.z))
    if swl <= zmin:
        msg = (
            f"no fluid particles were created: still_water_level {swl:g} is below the terrain "
            f"everywhere in the domain (ground from {zmin:g} to {zmax:g})"
        )
    elif swl <= lat.origin[2]:
        msg = (
            f"no fluid particles were created: still_water_level {swl:g} is below the domain "
            f"bottom z = {lat.origin[2]:g}"
        )
    else:
        msg = f"no fluid particles were created at dx = {lat.dx:g}: " + (
            why or f"the water over the ground (lowest {zmin:g}) is thinner than half a particle"
        )
    return SceneError("still_water_level", msg)


def _structures(
    scene: Scene, lat: Lattice, base_dir: str | Path | None, max_triangles: int
) -> list[tuple[str, Block]]:
    pad = scene.wall_layers + 1
    out = []
    for s in scene.structures:
        mesh = read_stl(resolve_path(s.stl, base_dir), max_triangles, solid=True)
        block = voxelise_solid(mesh, lat, scene.wall_layers, pad)
        if block is not None:
            out.append((s.name, block))
    return out


def _sea(fluid: np.ndarray, hf: HeightField) -> np.ndarray:
    """Keep the water body connected to the water over the deepest wet ground."""
    cells = fluid.size
    if cells <= _MAX_LABEL_CELLS:
        labels, n = ndimage.label(fluid)
        if n <= 1:
            return fluid
        # The deepest wet point: the lowest fluid level, over the lowest ground there.
        k = int(np.argmax(fluid.any(axis=(0, 1))))
        zl = np.where(fluid[:, :, k], hf.z, np.inf)
        i, j = np.unravel_index(int(np.argmin(zl)), zl.shape)
        return labels == labels[i, j, k]
    # Column connectivity: every column's water reaches the same top level.
    wet = fluid.any(axis=2)
    labels, n = ndimage.label(wet)
    if n <= 1:
        return fluid
    zl = np.where(wet, hf.z, np.inf)
    i, j = np.unravel_index(int(np.argmin(zl)), zl.shape)
    return fluid & (labels == labels[i, j])[:, :, None]


def _check_scene(scene: Scene) -> None:
    if scene.dimensions != 3:
        raise SceneError("dimensions", "a terrain scene is 3-D (dimensions = 3)")
    top = scene.domain.max[2]
    if scene.still_water_level is not None and scene.still_water_level > top:
        raise SceneError(
            "still_water_level",
            f"{scene.still_water_level:g} is above the domain top z = {top:g}: the water would "
            "fill the box to its lid; raise domain.max[2]",
        )


def build_terrain_model(
    scene: Scene,
    *,
    base_dir: str | Path | None = None,
    max_triangles: int = DEFAULT_MAX_TRIANGLES,
    fill: Literal["sea", "all"] = "sea",
) -> TerrainModel:
    """Fluid, terrain-wall and structure particles of a terrain scene.

    Raises TerrainError for an unusable terrain file and SceneError when no fluid particle
    would be created.
    """
    if scene.terrain is None or scene.still_water_level is None:
        raise SceneError("terrain", "the scene has no terrain")
    t0 = time.perf_counter()
    _check_scene(scene)
    lat = scene_lattice(scene)
    nx, ny, nz = lat.shape
    zs = lat.zs
    hf = _ground(scene, lat, base_dir, max_triangles)
    t_ground = time.perf_counter() - t0
    ka = np.clip(_first_above(zs, hf.z), 0, nz)
    swl = float(scene.still_water_level)
    ktop = int(np.clip(np.searchsorted(zs, swl, side="left"), 0, nz))
    blocks = _structures(scene, lat, base_dir, max_triangles)

    # Fluid: the levels [kmin, ktop) of every column, then cut and filled.
    wet = ka < ktop
    if not wet.any():
        raise _no_fluid(scene, hf, lat)
    kmin = int(ka[wet].min())
    levels = np.arange(kmin, ktop)
    fluid = (levels[None, None, :] >= ka[:, :, None]) & wet[:, :, None]
    occupied = np.zeros_like(fluid)
    for _, b in blocks:
        occupied |= b.paste((0, 0, kmin), fluid.shape)
    fluid &= ~occupied
    if not fluid.any():
        raise _no_fluid(scene, hf, lat, "all the water lies inside structures")
    n_all = int(fluid.sum())
    if fill == "sea":
        fluid = _sea(fluid, hf)
    fi, fj, fk = np.nonzero(fluid)
    fk = fk + kmin

    # Terrain walls, minus points that belong to a structure.
    ti, tj, tk = _column_runs(_wall_floor(ka, nz, scene.wall_layers), ka)
    keep = np.ones(len(ti), dtype=bool)
    for _, b in blocks:
        keep &= ~b.contains(ti, tj, tk)
    ti, tj, tk = ti[keep], tj[keep], tk[keep]

    # Structure walls: structure points within wall_layers cells of open space (EDT in a block).
    structure_walls: dict[str, np.ndarray] = {}
    claimed: list[Block] = []
    for name, b in blocks:
        shape = b.mask.shape
        others = np.zeros(shape, dtype=bool)
        for _, o in blocks:
            others |= o.paste(b.lo, shape)
        kk = np.arange(b.lo[2], b.lo[2] + shape[2])
        ground = (
            kk[None, None, :] < ka[b.lo[0] : b.lo[0] + shape[0], b.lo[1] : b.lo[1] + shape[1], None]
        )
        open_space = ~(ground | others)
        dist = ndimage.distance_transform_edt(~open_space) if open_space.any() else None
        mask = b.mask.copy()
        for c in claimed:  # overlapping structures: the first one named keeps the point
            mask &= ~c.paste(b.lo, shape)
        if dist is not None:
            mask &= dist <= scene.wall_layers + 1e-9
        else:
            mask[:] = False
        claimed.append(b)
        si, sj, sk = np.nonzero(mask)
        pts = lat.points(si + b.lo[0], sj + b.lo[1], sk + b.lo[2])
        structure_walls[name] = np.concatenate([structure_walls.get(name, np.zeros((0, 3))), pts])

    info = {
        "lattice": list(lat.shape),
        "n_fluid": len(fi),
        "n_wall": len(ti),
        "n_structure": {k: len(v) for k, v in structure_walls.items()},
        "fluid_dropped_not_connected_to_sea": n_all - len(fi),
        "ground_min": float(np.nanmin(hf.z)),
        "ground_max": float(np.nanmax(hf.z)),
        "seconds_ground": round(t_ground, 3),
        "seconds_total": round(time.perf_counter() - t0, 3),
    }
    return TerrainModel(
        fluid=lat.points(fi, fj, fk),
        wall=lat.points(ti, tj, tk),
        structure_walls=structure_walls,
        height=hf,
        lattice=lat,
        still_water_level=swl,
        info=info,
    )


def estimate_terrain_particles(
    scene: Scene,
    *,
    base_dir: str | Path | None = None,
    max_triangles: int = DEFAULT_MAX_TRIANGLES,
) -> tuple[int, int]:
    """(n_fluid, n_wall) without allocating particles: exact column counts (an upper bound on
    fluid: structures and dry pockets not subtracted) on lattices up to 2e6 columns, else from a
    coarser sample of columns. Structure particles are not counted."""
    if scene.terrain is None or scene.still_water_level is None:
        return 0, 0
    _check_scene(scene)
    lat = scene_lattice(scene)
    nx, ny, nz = lat.shape
    if lat.columns <= _EXACT_ESTIMATE_COLUMNS:
        hf = _ground(scene, lat, base_dir, max_triangles)
        ka = np.clip(_first_above(lat.zs, hf.z), 0, nz)
        ktop = int(np.clip(np.searchsorted(lat.zs, scene.still_water_level, side="left"), 0, nz))
        n_fluid = int(np.maximum(ktop - ka, 0).sum())
        n_wall = int(np.maximum(ka - _wall_floor(ka, nz, scene.wall_layers), 0).sum())
        return n_fluid, n_wall
    # Coarse sample: ~1e6 columns spread over the domain, scaled to the lattice.
    step = int(np.ceil(np.sqrt(lat.columns / 1.0e6)))
    xs, ys = lat.xs[::step], lat.ys[::step]
    mesh = read_stl(resolve_path(scene.terrain.stl, base_dir), max_triangles)
    hf = HeightField.from_mesh(mesh, xs, ys)
    z = np.where(np.isfinite(hf.z), hf.z, np.nanmin(hf.z))
    top = min(scene.still_water_level, scene.domain.max[2])
    depth = np.clip(top - np.maximum(z, scene.domain.min[2]), 0, None)
    scale = lat.columns / z.size
    n_fluid = float(depth.sum() / lat.dx) * scale
    gx, gy = np.gradient(z, step * lat.dx)
    layers = scene.wall_layers * np.sqrt(1 + gx**2 + gy**2)
    inside = (z > scene.domain.min[2]) & (z < scene.domain.max[2])
    n_wall = float(np.where(inside, layers, 0).sum()) * scale
    return int(n_fluid), int(n_wall)
