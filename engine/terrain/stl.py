"""Read an STL file (binary or ASCII) with every check done before the mesh is used.

A terrain is normally an open height-field surface; closed solids are for structures (levees,
buildings). Every failure raises TerrainError with a message that names the problem, so the
upload endpoint and the CLI can show it verbatim and store nothing.
"""

from __future__ import annotations

import io
import struct
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

from engine.errors import TerrainError

DEFAULT_MAX_TRIANGLES = 5_000_000
# A real coast spans at most a few hundred km; larger extents mean wrong units (mm, cm).
MAX_HORIZONTAL_EXTENT = 1.0e6
# Everest to the Mariana trench is about 20 km.
MAX_VERTICAL_EXTENT = 2.0e4
# Beyond this magnitude float32 STL coordinates are no better than ~8 m.
MAX_COORDINATE = 1.0e8
# Relative area (to the squared bounding-box diagonal) below which a face has no area.
DEGENERATE_REL_AREA = 1e-14
_HEADER = 84
_RECORD = 50


def _fail(path: Path | str, what: str) -> TerrainError:
    return TerrainError(f"{Path(path).name}: {what}")


def _looks_like_text(head: bytes) -> bool:
    if b"\x00" in head:
        return False
    try:
        head.decode("ascii")
    except UnicodeDecodeError:
        return False
    return True


def sniff_stl(path: Path, max_triangles: int) -> dict[str, Any]:
    """Byte-level checks, before any parsing: format, declared size, triangle-count limit."""
    if not path.is_file():
        raise _fail(path, "file not found")
    size = path.stat().st_size
    if size == 0:
        raise _fail(path, "empty file (0 bytes): not an STL")
    with path.open("rb") as f:
        head = f.read(1024)
    starts_solid = head.lstrip().lower().startswith(b"solid")
    declared = struct.unpack("<I", head[80:84])[0] if size >= _HEADER else None
    expected = _HEADER + _RECORD * declared if declared is not None else None
    # A binary file whose size matches its header is binary even if the header says "solid"
    # (SolidWorks writes such headers).
    if expected is not None and size == expected:
        if declared == 0:
            raise _fail(path, "binary STL with 0 triangles: the file holds no surface")
        if declared > max_triangles:
            raise _fail(
                path,
                f"triangle count {declared} exceeds the limit of {max_triangles} triangles "
                "(coarsen the terrain, e.g. `runup terrain build --cell`)",
            )
        return {"format": "binary", "declared_triangles": declared, "bytes": size}
    if starts_solid and _looks_like_text(head):
        with path.open("rb") as f:
            text = f.read()
        n = len(text.split(b"endfacet")) - 1
        if n == 0:
            hint = ""
            if declared is not None:
                hint = (
                    f"; read as binary, its header declares {declared} triangles "
                    f"({expected} bytes) but the file has {size} bytes"
                )
            raise _fail(path, f"not an STL: starts with 'solid' but has no facets{hint}")
        if n > max_triangles:
            raise _fail(path, f"triangle count {n} exceeds the limit of {max_triangles} triangles")
        return {"format": "ascii", "declared_triangles": n, "bytes": size}
    if size < _HEADER:
        raise _fail(
            path,
            f"not an STL: {size} bytes is shorter than a binary STL header (84 bytes) "
            "and the file does not start with 'solid'",
        )
    if _looks_like_text(head):
        raise _fail(path, "not an STL: a text file that does not start with 'solid'")
    assert declared is not None and expected is not None
    whole = (size - _HEADER) // _RECORD
    if size < expected:
        raise _fail(
            path,
            f"truncated binary STL: header declares {declared} triangles "
            f"(84 + 50*{declared} = {expected} bytes) but the file has only {size} bytes "
            f"({whole} whole triangles)",
        )
    raise _fail(
        path,
        f"triangle count mismatch: header declares {declared} triangles "
        f"(84 + 50*{declared} = {expected} bytes) but the file has {size} bytes "
        f"(room for {whole} triangles); not a valid binary STL",
    )


def _parse(path: Path, fmt: str) -> trimesh.Trimesh:
    try:
        with path.open("rb") as f:
            data = io.BytesIO(f.read())
        # NaN coordinates are reported by check_triangles; silence numpy while trimesh
        # computes normals from them.
        with np.errstate(invalid="ignore", divide="ignore"):
            mesh = trimesh.load_mesh(data, file_type="stl", process=False)
    except Exception as exc:  # trimesh raises many types; the user needs one clear error
        raise _fail(path, f"not a readable {fmt} STL: {exc}") from exc
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise _fail(path, f"not an STL: no triangles could be read ({fmt})")
    return mesh


def check_triangles(
    triangles: np.ndarray, name: str | Path = "mesh"
) -> tuple[np.ndarray, dict[str, Any]]:
    """Numeric checks on (n, 3, 3) triangles: finite, non-degenerate, sane bounds.

    Returns the kept triangles and a checks dict. Degenerate faces are dropped (they carry no
    surface), but if all are degenerate there is nothing to use.
    """
    tri = np.asarray(triangles, dtype=np.float64)
    bad = ~np.isfinite(tri).all(axis=(1, 2))
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise _fail(
            name,
            f"{int(bad.sum())} triangles have non-finite coordinates (NaN or inf), "
            f"first at triangle {k}: {tri[k].tolist()}",
        )
    lo = tri.reshape(-1, 3).min(axis=0)
    hi = tri.reshape(-1, 3).max(axis=0)
    diag2 = float(np.sum((hi - lo) ** 2))
    area2 = np.sum(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]) ** 2, axis=1)
    degenerate = area2 <= (2.0 * DEGENERATE_REL_AREA * diag2) ** 2
    if degenerate.all():
        raise _fail(name, f"all {len(tri)} triangles are degenerate (zero area): no surface to use")
    tri = tri[~degenerate]
    lo = tri.reshape(-1, 3).min(axis=0)
    hi = tri.reshape(-1, 3).max(axis=0)
    ext = hi - lo
    maxabs = float(np.abs(np.concatenate([lo, hi])).max())
    if maxabs > MAX_COORDINATE:
        raise _fail(name, f"coordinates up to {maxabs:.3g}: absurd for metres (wrong units?)")
    if max(ext[0], ext[1]) > MAX_HORIZONTAL_EXTENT:
        raise _fail(
            name,
            f"horizontal extent {max(ext[0], ext[1]):.3g} m exceeds {MAX_HORIZONTAL_EXTENT:.0e} m: "
            "are the units millimetres or centimetres? Runup expects metres",
        )
    if ext[2] > MAX_VERTICAL_EXTENT:
        raise _fail(
            name,
            f"vertical extent {ext[2]:.3g} m exceeds {MAX_VERTICAL_EXTENT:.0e} m: wrong units?",
        )
    warnings: list[str] = []
    # Binary STL stores float32: large map coordinates (UTM) lose precision.
    resolution = float(np.spacing(np.float32(maxabs)))
    if resolution > 1e-2:
        warnings.append(
            f"coordinates up to {maxabs:.3g} m are stored as float32 with only "
            f"{resolution:.2g} m resolution; shift the origin near the site"
        )
    checks = {
        "finite": True,
        "degenerate_dropped": int(degenerate.sum()),
        "bounds_sane": True,
        "warnings": warnings,
    }
    return tri, checks


def _shape_checks(mesh: trimesh.Trimesh) -> dict[str, Any]:
    edges = mesh.edges_sorted.astype(np.int64)
    # One int64 key per edge: 1-D unique is several times faster than unique rows.
    keys = edges[:, 0] * (int(edges.max(initial=0)) + 1) + edges[:, 1]
    _, counts = np.unique(keys, return_counts=True)
    open_edges = int(np.sum(counts == 1))
    watertight = open_edges == 0 and bool(np.all(counts == 2))
    # A height field: every face seen from above or below, never vertical, one sheet.
    nz = mesh.face_normals[:, 2] if len(mesh.faces) else np.zeros(0)
    up = int(np.sum(nz > 1e-9))
    down = int(np.sum(nz < -1e-9))
    if watertight:
        kind = "closed solid"
    elif down == 0 or up == 0:
        kind = "height field"
    else:
        kind = "open surface"
    return {"watertight": watertight, "open_edges": open_edges, "kind": kind}


def read_stl(
    path: str | Path,
    max_triangles: int = DEFAULT_MAX_TRIANGLES,
    *,
    solid: bool = False,
) -> trimesh.Trimesh:
    """Read and check an STL; returns a mesh with degenerate faces dropped and vertices merged.

    solid=True demands a closed (watertight) solid, as structures must be.
    """
    mesh, _ = _read_checked(Path(path), max_triangles, solid=solid)
    return mesh


def _read_checked(
    path: Path, max_triangles: int, *, solid: bool
) -> tuple[trimesh.Trimesh, dict[str, Any]]:
    info = sniff_stl(path, max_triangles)
    raw = _parse(path, info["format"])
    tri, checks = check_triangles(raw.triangles, path)
    mesh = trimesh.Trimesh(**trimesh.triangles.to_kwargs(tri), process=True, validate=False)
    checks.update(_shape_checks(mesh))
    checks["format"] = info["format"]
    checks["size_ok"] = True
    if solid and not checks["watertight"]:
        raise _fail(
            path,
            f"a structure must be a closed solid, but the surface has {checks['open_edges']} "
            "open edges (not watertight)",
        )
    return mesh, checks


def inspect_stl(path: str | Path, max_triangles: int = DEFAULT_MAX_TRIANGLES) -> dict[str, Any]:
    """What the upload endpoint returns: bounds, triangles and the checks that passed.

    Raises TerrainError (nothing should be stored) when the file is unusable.
    """
    mesh, checks = _read_checked(Path(path), max_triangles, solid=False)
    lo, hi = mesh.bounds
    return {
        "bounds": {"min": [float(v) for v in lo], "max": [float(v) for v in hi]},
        "triangles": int(len(mesh.faces)),
        "checks": checks,
    }


def check_terrain_covers(mesh: trimesh.Trimesh, domain: Any, samples: int = 64) -> None:
    """Error unless the terrain lies under the whole x-y footprint of the domain.

    Checks the bounds first, then samples a grid of columns (holes inside the bounds are caught
    again, column by column, when the particle model is built).
    """
    from engine.terrain.raster import surface_heights

    dmin: Sequence[float] = domain.min
    dmax: Sequence[float] = domain.max
    lo, hi = mesh.bounds
    tol = 1e-6 * max(dmax[0] - dmin[0], dmax[1] - dmin[1])
    short = []
    for axis, name in ((0, "x"), (1, "y")):
        if lo[axis] > dmin[axis] + tol:
            short.append(f"{name} from {dmin[axis]:g} to {lo[axis]:g}")
        if hi[axis] < dmax[axis] - tol:
            short.append(f"{name} from {hi[axis]:g} to {dmax[axis]:g}")
    if short:
        raise TerrainError(
            "the terrain does not cover the domain's x-y footprint: terrain spans "
            f"x [{lo[0]:g}, {hi[0]:g}], y [{lo[1]:g}, {hi[1]:g}], domain x [{dmin[0]:g}, "
            f"{dmax[0]:g}], y [{dmin[1]:g}, {dmax[1]:g}]; uncovered: " + ", ".join(short)
        )
    # Sample strictly inside the footprint (cell centres of a samples x samples grid).
    sx = (dmax[0] - dmin[0]) / samples
    sy = (dmax[1] - dmin[1]) / samples
    xs = dmin[0] + (np.arange(samples) + 0.5) * sx
    ys = dmin[1] + (np.arange(samples) + 0.5) * sy
    z = surface_heights(mesh.vertices, mesh.faces, xs, ys)
    missing = ~np.isfinite(z)
    if missing.any():
        i, j = np.argwhere(missing)[0]
        raise TerrainError(
            f"the terrain does not cover the domain's x-y footprint: {missing.mean():.1%} of "
            f"sampled columns have no terrain under them, e.g. at x={xs[i]:g}, y={ys[j]:g} "
            "(a hole in the surface?)"
        )
