"""The built-in demo terrain: a Taro-like valley mouth (Taro district, Miyako, the seed's case).

A bay with a sloping sea floor opens onto a low town plain between hills; an X-shaped levee about
10 m high crosses the plain (two straight levees crossing, as at Taro: the seaward one collapsed
in 2011, so each is its own named structure and can be made breakable later). The ground is
written through the same grid -> Delaunay -> STL pipeline as user data, with a finer grid along
the shore (multi-resolution); the levees are closed solids (structures).

The scene is still water for now: the seed's inflow (3 m high at 10 m/s) is added once the
inflow effect exists.

Sizes: "demo" (480 m x 320 m, dx 4 m, ~40k particles) for `runup demo`, "small" (half the
horizontal size, dx 4 m, a few thousand particles) for tests.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Literal

import numpy as np
import trimesh

from engine.terrain.delaunay import FineRegion, build_surface, write_stl
from engine.terrain.grid import Grid

Size = Literal["demo", "small"]
_SIZES: dict[str, dict[str, float]] = {
    # scale: horizontal scale of the whole site; dx: particle spacing; cell: terrain grid cell
    "demo": {"scale": 1.0, "dx": 4.0, "cell": 8.0},
    "small": {"scale": 0.5, "dx": 4.0, "cell": 8.0},
}
LENGTH, WIDTH = 480.0, 320.0  # site size at scale 1 (m)
SHORE = 160.0  # shoreline x at scale 1
Z_MIN, Z_MAX = -24.0, 28.0  # domain bottom and top (m)
CREST = 13.0  # levee crest: ~10 m above the plain there


def _smoothstep(t: np.ndarray) -> np.ndarray:
    t = np.clip(t, 0.0, 1.0)
    return t * t * (3 - 2 * t)


def ground(x: np.ndarray, y: np.ndarray, scale: float = 1.0) -> np.ndarray:
    """Ground height (m) of the site; x runs from the open sea (x = 0) inland, y across."""
    u = np.asarray(x, dtype=np.float64) / scale
    v = np.asarray(y, dtype=np.float64) / scale
    sea = -20.0 + 20.0 * u / SHORE  # 1:8 sea floor up to the shoreline
    beach = 2.0 * _smoothstep((u - SHORE) / 30.0)  # 0 -> 2 m over 30 m
    plain = 3.0 * np.clip((u - SHORE - 30.0) / (LENGTH - SHORE - 30.0), 0, 1)
    base = np.where(u < SHORE, sea, beach + plain)
    # The valley is 180 m wide on the plain and opens to 300 m at the sea: headlands both sides.
    half = 90.0 + 60.0 * np.clip((SHORE - u) / SHORE, 0, 1)
    d = np.abs(v - WIDTH / 2) - half
    return base + 50.0 * _smoothstep(d / 70.0)


def levee_prism(
    p0: tuple[float, float],
    p1: tuple[float, float],
    crest: float,
    bottom: float,
    crest_width: float,
    base_width: float,
) -> trimesh.Trimesh:
    """A straight levee from p0 to p1: trapezoidal section (widths at crest and bottom), a
    closed (watertight) solid."""
    a, b = np.asarray(p0, float), np.asarray(p1, float)
    t = (b - a) / np.linalg.norm(b - a)
    n = np.array([-t[1], t[0]])
    cw, bw = crest_width / 2, base_width / 2
    section = [(-bw, bottom), (bw, bottom), (cw, crest), (-cw, crest)]
    ring0 = [np.r_[a + s * n, z] for s, z in section]
    ring1 = [np.r_[b + s * n, z] for s, z in section]
    v = np.array(ring0 + ring1)
    faces = [[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7]]  # end caps
    for k in range(4):
        m = (k + 1) % 4
        faces += [[k, m, 4 + m], [k, 4 + m, 4 + k]]
    mesh = trimesh.Trimesh(v, np.array(faces), process=True)
    mesh.fix_normals()
    return mesh


def _levee_lines(scale: float) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Two levees crossing at the middle of the plain (an X in plan), ends in the hills."""
    c = np.array([300.0 * scale, WIDTH / 2 * scale])
    half = 170.0 * scale
    out = {}
    for name, angle in (("levee_seaward", 25.0), ("levee_landward", -25.0)):
        r = np.radians(angle)
        d = np.array([np.sin(r), np.cos(r)]) * half
        out[name] = (c - d, c + d)
    return out


def demo_levees(scale: float = 1.0) -> dict[str, trimesh.Trimesh]:
    """The X levee as two closed solids (structures)."""
    # Crest 13 m (10 m above the plain), 4 m wide, 1:1 slopes, base buried at z = 0.
    return {
        name: levee_prism(tuple(a), tuple(b), CREST, 0.0, 4.0, 4.0 + 2 * CREST)
        for name, (a, b) in _levee_lines(scale).items()
    }


def ground_with_levees(x: np.ndarray, y: np.ndarray, scale: float = 1.0) -> np.ndarray:
    """The ground with the X levee baked into the height field (one STL, no structures)."""
    z = ground(x, y, scale)
    p = np.stack([np.asarray(x, float), np.asarray(y, float)], axis=-1)
    for a, b in _levee_lines(scale).values():
        t = b - a
        length = np.linalg.norm(t)
        t = t / length
        s = (p - a) @ t
        d = np.abs((p - a) @ np.array([-t[1], t[0]]))
        top = CREST - np.maximum(d - 2.0, 0.0)  # 4 m crest, 1:1 slopes
        z = np.where((s >= 0) & (s <= length), np.maximum(z, top), z)
    return z


def write_demo_stl(dest: str | Path, size: Size = "demo") -> Path:
    """One STL of the demo site with the levee baked into the ground, on a 2 m grid where the
    levee is (multi-resolution, as the seed does); for the service's preloaded terrain."""
    p = _SIZES[size]
    s, cell = p["scale"], p["cell"]
    fine = cell / 4
    fx = np.arange(-cell, LENGTH * s + 2 * cell - 1e-9, fine)
    fy = np.arange(-cell, WIDTH * s + 2 * cell - 1e-9, fine)
    FX, FY = np.meshgrid(fx, fy, indexing="ij")
    source = Grid(float(fx[0]), float(fy[0]), fine, ground_with_levees(FX, FY, s))
    region = FineRegion("levee", 200 * s, 0.0, 400 * s, WIDTH * s, fine)
    mesh, _ = build_surface(None, source, cell=cell, fine_regions=[region])
    return write_stl(mesh, dest)


def demo_scene_dict(size: Size, stl_refs: dict[str, str]) -> dict[str, Any]:
    p = _SIZES[size]
    s = p["scale"]
    return {
        "version": 1,
        "name": (
            f"Taro-like valley mouth ({size}), still water; the seed's inflow (3 m, 10 m/s) "
            "comes with the inflow effect"
        ),
        "dimensions": 3,
        "domain": {"min": [0.0, 0.0, Z_MIN], "max": [LENGTH * s, WIDTH * s, Z_MAX]},
        "terrain": {"stl": stl_refs["terrain"]},
        "still_water_level": 0.0,
        "structures": [
            {"name": n, "stl": stl_refs[n]} for n in ("levee_seaward", "levee_landward")
        ],
        "dx": p["dx"],
        "duration": 2.0,
        "time_step": {"cfl": 0.25},
        "outputs": {"frames": [0.0, 1.0, 2.0]},
    }


def write_demo(
    out_dir: str | Path, size: Size = "demo", *, relative_to: str | Path | None = None
) -> Path:
    """Write the demo's STL files into out_dir/taro_demo[_small]/ and the scene JSON beside
    them; returns the scene path. STL references in the scene are relative to `relative_to`
    (e.g. the repository root, for the committed example) or absolute."""
    p = _SIZES[size]
    s, cell = p["scale"], p["cell"]
    stem = "taro_demo" if size == "demo" else f"taro_demo_{size}"
    out = Path(out_dir)
    folder = out / stem
    folder.mkdir(parents=True, exist_ok=True)
    # Terrain nodes a cell beyond the domain so the surface covers it with margin.
    xs = np.arange(-cell, LENGTH * s + 2 * cell, cell)
    ys = np.arange(-cell, WIDTH * s + 2 * cell, cell)
    fine_cell = cell / 2
    fx = np.arange(xs[0], xs[-1] + 1e-9, fine_cell)
    fy = np.arange(ys[0], ys[-1] + 1e-9, fine_cell)
    FX, FY = np.meshgrid(fx, fy, indexing="ij")
    source = Grid(float(fx[0]), float(fy[0]), fine_cell, ground(FX, FY, s))
    shore = FineRegion("shore", (SHORE - 24) * s, 0.0, (SHORE + 48) * s, WIDTH * s, fine_cell)
    mesh, meta = build_surface(None, source, cell=cell, fine_regions=[shore])
    paths = {"terrain": write_stl(mesh, folder / "terrain.stl")}
    for name, solid in demo_levees(s).items():
        paths[name] = write_stl(solid, folder / f"{name}.stl")
    if relative_to is not None:
        root = Path(relative_to).resolve()
        refs = {k: str(v.resolve().relative_to(root)) for k, v in paths.items()}
    else:
        refs = {k: str(v.resolve()) for k, v in paths.items()}
    scene = demo_scene_dict(size, refs)
    scene_path = out / f"{stem}.json"
    scene_path.write_text(json.dumps(scene, indent=2) + "\n")
    return scene_path
