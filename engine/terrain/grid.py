"""Scattered points and DEM rasters to a structured grid of heights (the seed's first step).

A Grid holds node heights z[i, j] at (x0 + i * cell, y0 + j * cell). Points are gridded by the
mean of the points nearest to each node (a per-cell average: it smooths dense LiDAR and keeps
sparse soundings), and nodes no point falls on are filled by linear interpolation over the filled
nodes, then nearest-neighbour outside their convex hull.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.interpolate import griddata

from engine.errors import TerrainError

RASTER_SUFFIXES = {".tif", ".tiff", ".asc", ".img", ".dem", ".vrt", ".grd", ".bil", ".flt"}
LAS_SUFFIXES = {".las", ".laz"}
MAX_NODES = 50_000_000


@dataclass
class Grid:
    x0: float
    y0: float
    cell: float
    z: np.ndarray  # (nx, ny) node heights, x index first
    crs: str | None = None

    @property
    def xs(self) -> np.ndarray:
        return self.x0 + np.arange(self.z.shape[0]) * self.cell

    @property
    def ys(self) -> np.ndarray:
        return self.y0 + np.arange(self.z.shape[1]) * self.cell

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        return (self.x0, self.y0, float(self.xs[-1]), float(self.ys[-1]))

    def nodes(self) -> np.ndarray:
        """(nx * ny, 3) node coordinates with heights."""
        X, Y = np.meshgrid(self.xs, self.ys, indexing="ij")
        return np.stack([X.ravel(), Y.ravel(), self.z.ravel()], axis=1)


def _check_points(points: np.ndarray, source: str) -> np.ndarray:
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] < 3:
        raise TerrainError(f"{source}: expected x y z columns, got shape {pts.shape}")
    pts = pts[:, :3]
    bad = ~np.isfinite(pts).all(axis=1)
    if bad.all():
        raise TerrainError(f"{source}: no point has finite x, y and z")
    pts = pts[~bad]  # NaN soundings are missing data, not an error, in point files
    if len(pts) < 3:
        raise TerrainError(f"{source}: {len(pts)} usable points; a surface needs at least 3")
    ext = pts.max(axis=0) - pts.min(axis=0)
    if ext[0] <= 0 or ext[1] <= 0:
        raise TerrainError(f"{source}: the points span no area in x-y (extent {ext[:2]})")
    return pts


def read_points(path: str | Path) -> np.ndarray:
    """(n, 3) points from an x y z text file (spaces, tabs, commas or semicolons; header lines
    skipped) or a LAS/LAZ file (laspy)."""
    path = Path(path)
    if not path.is_file():
        raise TerrainError(f"{path}: file not found")
    if path.suffix.lower() in LAS_SUFFIXES:
        try:
            import laspy
        except ImportError as exc:  # pragma: no cover - laspy is a dependency
            raise TerrainError("reading LAS needs the laspy package") from exc
        try:
            las = laspy.read(path)
        except Exception as exc:  # laspy raises several types for a bad file
            raise TerrainError(f"{path.name}: not a readable LAS file: {exc}") from exc
        pts = np.stack([np.asarray(las.x), np.asarray(las.y), np.asarray(las.z)], axis=1)
        return _check_points(pts, path.name)
    text = path.read_text(errors="replace")
    lines = text.splitlines()
    skip = 0
    for line in lines[:20]:
        tokens = line.replace(",", " ").replace(";", " ").split()
        try:
            [float(t) for t in tokens[:3]]
            if len(tokens) >= 3:
                break
        except ValueError:
            pass
        skip += 1
    if skip >= min(len(lines), 20):
        raise TerrainError(f"{path.name}: not an x y z point file: no line starts with 3 numbers")
    body = "\n".join(lines[skip:]).replace(",", " ").replace(";", " ")
    try:
        pts = np.loadtxt(body.splitlines(), usecols=(0, 1, 2), ndmin=2)
    except ValueError as exc:
        raise TerrainError(f"{path.name}: not an x y z point file: {exc}") from exc
    return _check_points(pts, path.name)


def fill_holes(grid: Grid) -> Grid:
    """Fill NaN nodes: linear over the known nodes, nearest outside their hull."""
    z = grid.z.copy()
    hole = ~np.isfinite(z)
    if not hole.any():
        return grid
    if hole.all():
        raise TerrainError("the grid has no node with a height")
    X, Y = np.meshgrid(grid.xs, grid.ys, indexing="ij")
    known = np.stack([X[~hole], Y[~hole]], axis=1)
    want = np.stack([X[hole], Y[hole]], axis=1)
    vals = z[~hole]
    filled = np.full(len(want), np.nan)
    if len(known) >= 3:
        try:
            filled = griddata(known, vals, want, method="linear")
        except Exception:  # collinear known nodes: qhull fails; nearest below
            pass
    rest = ~np.isfinite(filled)
    if rest.any():
        filled[rest] = griddata(known, vals, want[rest], method="nearest")
    z[hole] = filled
    return Grid(grid.x0, grid.y0, grid.cell, z, grid.crs)


def points_to_grid(
    points: np.ndarray,
    cell: float,
    bounds: tuple[float, float, float, float] | None = None,
    crs: str | None = None,
) -> Grid:
    """Mean height of the points nearest to each node; holes filled. bounds = (x0, y0, x1, y1),
    default the points' extent; the nodes start at (x0, y0)."""
    if not (cell > 0 and np.isfinite(cell)):
        raise TerrainError(f"grid cell must be a positive number, got {cell}")
    pts = _check_points(points, "points")
    if bounds is None:
        lo, hi = pts[:, :2].min(axis=0), pts[:, :2].max(axis=0)
        bounds = (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))
    x0, y0, x1, y1 = bounds
    # Enough nodes to cover the bounds (the last node may lie up to a cell beyond them).
    nx = int(np.ceil((x1 - x0) / cell - 1e-6)) + 1
    ny = int(np.ceil((y1 - y0) / cell - 1e-6)) + 1
    if nx * ny > MAX_NODES:
        raise TerrainError(f"a {nx} x {ny} grid at cell {cell:g} is too large; use a coarser cell")
    if nx < 2 or ny < 2:
        raise TerrainError(f"the grid at cell {cell:g} has fewer than 2 nodes along an axis")
    i = np.rint((pts[:, 0] - x0) / cell).astype(np.int64)
    j = np.rint((pts[:, 1] - y0) / cell).astype(np.int64)
    ok = (i >= 0) & (i < nx) & (j >= 0) & (j < ny)
    flat = i[ok] * ny + j[ok]
    total = np.bincount(flat, weights=pts[ok, 2], minlength=nx * ny)
    count = np.bincount(flat, minlength=nx * ny)
    with np.errstate(invalid="ignore", divide="ignore"):
        z = (total / count).reshape(nx, ny)
    if not np.isfinite(z).any():
        raise TerrainError("no point falls inside the grid bounds")
    return fill_holes(Grid(x0, y0, cell, z, crs))


def read_raster(path: str | Path) -> Grid:
    """A DEM raster (GeoTIFF, ESRI ASCII grid, ... via rasterio) as a Grid at pixel centres;
    nodata pixels become holes and are filled. The CRS is kept (WKT)."""
    import rasterio

    path = Path(path)
    try:
        with rasterio.open(path) as src:
            band = src.read(1, masked=True)
            t = src.transform
            crs = src.crs.to_wkt() if src.crs else None
    except Exception as exc:  # rasterio raises its own hierarchy
        raise TerrainError(f"{path.name}: not a readable raster: {exc}") from exc
    if t.b != 0 or t.d != 0:
        raise TerrainError(f"{path.name}: rotated rasters are not supported")
    if not np.isclose(abs(t.a), abs(t.e), rtol=1e-6):
        raise TerrainError(f"{path.name}: pixels must be square (got {t.a} x {abs(t.e)})")
    z = np.ma.filled(band.astype(np.float64), np.nan)
    z[~np.isfinite(z)] = np.nan
    cell = abs(t.a)
    # Rows run north to south in most rasters: flip to ascending y, then x index first.
    if t.e < 0:
        z = z[::-1]
    y0 = t.f + t.e * (band.shape[0] - 0.5) if t.e < 0 else t.f + 0.5 * t.e
    x0 = t.c + 0.5 * t.a
    return fill_holes(Grid(float(x0), float(y0), cell, z.T.copy(), crs))


def resample(
    grid: Grid, cell: float, bounds: tuple[float, float, float, float] | None = None
) -> Grid:
    """A grid at another cell: node averaging when coarser, linear interpolation when finer."""
    b = bounds or grid.bounds
    pts = grid.nodes()
    if cell >= grid.cell:
        return points_to_grid(pts, cell, b, grid.crs)
    from scipy.interpolate import RegularGridInterpolator

    nx = int(np.ceil((b[2] - b[0]) / cell - 1e-6)) + 1
    ny = int(np.ceil((b[3] - b[1]) / cell - 1e-6)) + 1
    xs = np.clip(b[0] + np.arange(nx) * cell, grid.xs[0], grid.xs[-1])
    ys = np.clip(b[1] + np.arange(ny) * cell, grid.ys[0], grid.ys[-1])
    f = RegularGridInterpolator((grid.xs, grid.ys), grid.z)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    z = f(np.stack([X.ravel(), Y.ravel()], axis=1)).reshape(nx, ny)
    return Grid(b[0], b[1], cell, z, grid.crs)


def load_source(path: str | Path) -> tuple[np.ndarray | None, Grid | None]:
    """(points, None) for point files, (None, grid) for rasters."""
    p = Path(path)
    if p.suffix.lower() in RASTER_SUFFIXES:
        return None, read_raster(p)
    return read_points(p), None


def write_sidecar(stl_path: str | Path, meta: dict[str, Any]) -> Path:
    """Metadata (CRS, source, cells) beside the STL, which cannot hold it: <stem>.meta.json."""
    p = Path(stl_path)
    out = p.with_name(p.stem + ".meta.json")
    out.write_text(json.dumps(meta, indent=2, default=str))
    return out
