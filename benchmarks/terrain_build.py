"""Terrain particle-model build: particle counts and times, demo terrain and Monai at two dx.

    /work/venv/bin/python benchmarks/terrain_build.py [--out runs/terrain_build.json]

For each case: write the terrain STL (grid -> Delaunay -> STL), then time reading it with all
checks, rasterising the ground onto the lattice columns and the whole build_terrain_model call
(walls, structures, sea connectivity). Also the ground rasteriser alone on 1000 x 1000 columns.
Single process; numbers are for this machine (2 shared cores).
"""

from __future__ import annotations

import argparse
import json
import platform
import tempfile
import time
from pathlib import Path

import numpy as np

from engine.scene import load_scene
from engine.terrain import model as terrain_model
from engine.terrain.demo import write_demo
from engine.terrain.heightfield import HeightField
from engine.terrain.monai import bathymetry_path, write_monai
from engine.terrain.stl import read_stl


def _case(name: str, scene_path: Path, write_s: float) -> dict:
    data = json.loads(scene_path.read_text())
    scene = load_scene(data)
    stl = terrain_model.resolve_path(scene.terrain.stl)
    t = time.perf_counter()
    mesh = read_stl(stl)
    read_s = time.perf_counter() - t
    terrain_model._HEIGHT_CACHE.clear()  # time the full build from the file
    t = time.perf_counter()
    m = terrain_model.build_terrain_model(scene)
    build_s = time.perf_counter() - t
    t = time.perf_counter()
    est = terrain_model.estimate_terrain_particles(scene)
    est_s = time.perf_counter() - t
    n_struct = sum(len(v) for v in m.structure_walls.values())
    row = {
        "case": name,
        "dx": scene.dx,
        "lattice": list(m.lattice.shape),
        "columns": m.lattice.columns,
        "stl_triangles": int(len(mesh.faces)),
        "stl_bytes": stl.stat().st_size,
        "n_fluid": len(m.fluid),
        "n_wall": len(m.wall),
        "n_structure": n_struct,
        "n_total": len(m.fluid) + len(m.wall) + n_struct,
        "estimate_fluid_wall": list(est),
        "seconds_write_stl": round(write_s, 3),
        "seconds_read_checks": round(read_s, 3),
        "seconds_ground": m.info["seconds_ground"],
        "seconds_build": round(build_s, 3),
        "seconds_estimate_cached": round(est_s, 4),
    }
    print(
        f"{name:>16} dx={scene.dx:<6g} lattice {m.lattice.shape}: fluid {row['n_fluid']:>7,} "
        f"wall {row['n_wall']:>7,} structure {n_struct:>6,}  build {build_s:6.2f} s "
        f"(read+checks {read_s:.2f} s, ground {m.info['seconds_ground']:.2f} s), "
        f"STL {row['stl_triangles']:,} triangles written in {write_s:.2f} s"
    )
    return row


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="runs/terrain_build.json")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for dx in (4.0, 2.0):
            t = time.perf_counter()
            p = write_demo(Path(tmp) / f"demo_{dx:g}", "demo")
            w = time.perf_counter() - t
            data = json.loads(p.read_text())
            data["dx"] = dx
            p.write_text(json.dumps(data))
            rows.append(_case("taro_demo", p, w))
        if bathymetry_path().is_file():
            for dx in (0.05, 0.025):
                t = time.perf_counter()
                p = write_monai(Path(tmp) / f"monai_{dx:g}", dx)
                rows.append(_case("monai_valley", p, time.perf_counter() - t))
            mesh = read_stl(Path(tmp) / "monai_0.025" / "monai_valley" / "terrain.stl")
            xs = np.linspace(0.001, 5.48, 1000)
            ys = np.linspace(0.001, 3.40, 1000)
            t = time.perf_counter()
            hf = HeightField.from_mesh(mesh, xs, ys)
            s = time.perf_counter() - t
            assert np.isfinite(hf.z).all()
            print(f"ground rasteriser: {len(mesh.faces):,} triangles onto 1e6 columns in {s:.2f} s")
            rows.append(
                {
                    "case": "heights_1e6_columns_monai",
                    "triangles": int(len(mesh.faces)),
                    "seconds": round(s, 3),
                }  # fmt: skip
            )
        else:
            print(f"Monai skipped: {bathymetry_path()} not found")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"machine": platform.platform(), "cases": rows}, indent=2) + "\n")
    print(f"written {out}")


if __name__ == "__main__":
    main()
