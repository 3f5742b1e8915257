"""Checking an uploaded terrain before it is kept.

The terrain code (`engine.terrain.stl.inspect_stl`) does the real validation; until it is
importable, trimesh is the fallback. A quick sniff first tells "not an STL at all" (415) from
"an STL that is broken" (422).
"""

from __future__ import annotations

import dataclasses
import struct
from pathlib import Path
from typing import Any

from engine.errors import TerrainError


class NotAnStl(ValueError):
    pass


def sniff_stl(path: Path) -> str:
    """'ascii' or 'binary', or raise NotAnStl."""
    size = path.stat().st_size
    with path.open("rb") as f:
        head = f.read(1024)
    if head.lstrip().lower().startswith(b"solid") and (b"facet" in head or size < 1024):
        return "ascii"
    if size >= 84:
        (count,) = struct.unpack("<I", head[80:84])
        if size == 84 + 50 * count:
            return "binary"
    raise NotAnStl("the file is neither an ASCII nor a binary STL")


def _plain(value: Any) -> Any:
    """Make the terrain code's report JSON-friendly, whatever type it returns."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        value = dataclasses.asdict(value)
    elif hasattr(value, "model_dump"):
        value = value.model_dump()
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if hasattr(value, "tolist"):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    return value


def inspect_terrain(path: Path, max_triangles: int) -> dict[str, Any]:
    """{bounds, triangles, checks, ...}; raises NotAnStl or TerrainError."""
    sniff_stl(path)
    try:
        from engine.terrain.stl import inspect_stl
    except ImportError:
        return _trimesh_inspect(path, max_triangles)
    try:
        info = _plain(inspect_stl(path, max_triangles))
    except TerrainError:
        raise
    except (ValueError, OSError, struct.error) as exc:
        raise TerrainError(f"unreadable STL: {exc}") from None
    return info if isinstance(info, dict) else {"info": info}


def _trimesh_inspect(path: Path, max_triangles: int) -> dict[str, Any]:
    import trimesh

    try:
        mesh = trimesh.load(str(path), file_type="stl", force="mesh", process=False)
    except Exception as exc:  # noqa: BLE001 - trimesh raises many types for a bad file
        raise TerrainError(f"unreadable STL: {exc}") from None
    n = int(len(mesh.faces))
    if n == 0:
        raise TerrainError("the STL has no triangles")
    if n > max_triangles:
        raise TerrainError(f"{n} triangles, over the limit of {max_triangles}")
    lo, hi = mesh.bounds
    return {
        "bounds": {"min": lo.tolist(), "max": hi.tolist()},
        "triangles": n,
        "checks": {"watertight": bool(mesh.is_watertight)},
    }
