"""`runup terrain ...`: build an STL from a DEM or points, write the demo or Monai example,
inspect an STL. The service's CLI (service/cli.py) mounts these under its `terrain` command.

    runup terrain build INPUT --out terrain.stl [--cell 2.0] [--fine-region name:x0,y0,x1,y1:cell]
    runup terrain demo  [--out examples] [--size demo|small] [--baked-stl FILE]
    runup terrain monai [--out examples] [--dx 0.025] [--cell C]
    runup terrain inspect FILE.stl [--max-triangles N]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from engine.errors import SceneError, TerrainError
from engine.terrain.stl import DEFAULT_MAX_TRIANGLES

_REPO = Path(__file__).resolve().parents[2]


def _fail(exc: Exception) -> int:
    print(f"terrain error: {exc}", file=sys.stderr)
    return 2


def terrain_build_command(args: argparse.Namespace) -> int:
    from engine.terrain.delaunay import FineRegion, terrain_build

    try:
        regions = [FineRegion.parse(r) for r in (args.fine_region or [])]
        meta = terrain_build(args.input, args.out, args.cell, regions)
    except (TerrainError, OSError) as exc:
        return _fail(exc)
    print(
        f"{meta['stl']}: {meta['triangles']:,} triangles, {meta['nodes']:,} nodes, "
        f"cell {meta['cell']:g}"
        + "".join(f", fine region {r['name']} at {r['cell']:g}" for r in meta["fine_regions"])
    )
    print(f"metadata (CRS, bounds): {meta['sidecar']}")
    return 0


def _relative_root(out: Path) -> Path | None:
    """Scene files inside the repository refer to their STL relative to the repository root
    (the form the committed examples use); elsewhere the paths are absolute."""
    try:
        out.resolve().relative_to(_REPO)
    except ValueError:
        return None
    return _REPO


def demo_terrain_command(args: argparse.Namespace) -> int:
    from engine.terrain.demo import write_demo, write_demo_stl

    out = Path(args.out)
    try:
        scene = write_demo(out, args.size, relative_to=_relative_root(out))
        print(f"demo scene: {scene}")
        if args.baked_stl:
            print(
                f"demo terrain with the levee baked in: {write_demo_stl(args.baked_stl, args.size)}"
            )
    except (TerrainError, SceneError, OSError) as exc:
        return _fail(exc)
    return 0


def monai_terrain_command(args: argparse.Namespace) -> int:
    from engine.terrain.monai import write_monai

    out = Path(args.out)
    try:
        scene = write_monai(out, args.dx, args.cell, relative_to=_relative_root(out))
    except (TerrainError, OSError) as exc:
        return _fail(exc)
    print(f"Monai Valley scene: {scene}")
    return 0


def inspect_terrain_command(args: argparse.Namespace) -> int:
    from engine.terrain.stl import inspect_stl

    try:
        info = inspect_stl(args.stl, args.max_triangles)
    except TerrainError as exc:
        return _fail(exc)
    print(json.dumps(info, indent=2))
    return 0


def terrain_command(args: argparse.Namespace) -> int:
    """Dispatch on the subcommand (for callers that set one func for `terrain`)."""
    func = getattr(args, "terrain_func", None)
    if func is None:
        print("usage: runup terrain {build,demo,monai,inspect} ...", file=sys.stderr)
        return 2
    return int(func(args))


def add_terrain_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the terrain subcommands to `parser` (the `runup terrain` parser)."""
    sub = parser.add_subparsers(dest="terrain_command", metavar="{build,demo,monai,inspect}")

    p = sub.add_parser("build", help="DEM raster or x y z / LAS points -> Delaunay STL")
    p.add_argument("input", help="GeoTIFF / ASCII grid, x y z text, or LAS file")
    p.add_argument("--out", required=True, help="output STL (a <stem>.meta.json goes beside it)")
    p.add_argument(
        "--cell", type=float, help="grid cell (m); default: the raster's, or from the point density"
    )
    p.add_argument(
        "--fine-region",
        action="append",
        metavar="NAME:X0,Y0,X1,Y1:CELL",
        help="a finer grid inside a rectangle (repeatable)",
    )
    p.set_defaults(func=terrain_build_command, terrain_func=terrain_build_command)

    p = sub.add_parser("demo", help="write the Taro-like demo terrain and its scene")
    p.add_argument("--out", default=str(_REPO / "examples"))
    p.add_argument("--size", choices=["demo", "small"], default="demo")
    p.add_argument("--baked-stl", help="also write one STL with the levee in the ground")
    p.set_defaults(func=demo_terrain_command, terrain_func=demo_terrain_command)

    p = sub.add_parser("monai", help="write the Monai Valley terrain and scene")
    p.add_argument("--out", default=str(_REPO / "examples"))
    p.add_argument("--dx", type=float, default=0.025, help="particle spacing (m)")
    p.add_argument("--cell", type=float, help="terrain grid cell (m)")
    p.set_defaults(func=monai_terrain_command, terrain_func=monai_terrain_command)

    p = sub.add_parser("inspect", help="check an STL: bounds, triangles, checks (JSON)")
    p.add_argument("stl")
    p.add_argument("--max-triangles", type=int, default=DEFAULT_MAX_TRIANGLES)
    p.set_defaults(func=inspect_terrain_command, terrain_func=inspect_terrain_command)

    parser.set_defaults(terrain_func=None)
    # service/cli.py uses this as the `terrain` command's func when present.
    parser._runup_func = terrain_command  # type: ignore[attr-defined]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="runup terrain")
    add_terrain_arguments(parser)
    args = parser.parse_args(argv)
    return terrain_command(args)


if __name__ == "__main__":
    raise SystemExit(main())
