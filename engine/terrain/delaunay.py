"""Structured grids -> Delaunay surface -> STL, with finer grids inside named regions.

Multi-resolution without cracks: each fine region is snapped outward to coarse grid lines and
its cell made an integer divisor of the coarse cell, so the fine nodes on the region's boundary
include the coarse nodes there. The coarse nodes inside (and on) the region are dropped, and one
Delaunay triangulation of the union of nodes is taken: a single planar triangulation, so every
interior edge is shared by two triangles and the join has no gap or T-junction by construction.
Each node keeps its own grid's height.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import trimesh
from scipy.spatial import Delaunay

from engine.errors import TerrainError
from engine.terrain.grid import Grid, load_source, points_to_grid, resample, write_sidecar


@dataclass(frozen=True)
class FineRegion:
    name: str
    x0: float
    y0: float
    x1: float
    y1: float
    cell: float

    @classmethod
    def parse(cls, text: str) -> FineRegion:
        """'name:x0,y0,x1,y1:cell', as given to `runup terrain build --fine-region`."""
        try:
            name, box, cell = text.split(":")
            x0, y0, x1, y1 = (float(v) for v in box.split(","))
            region = cls(name, x0, y0, x1, y1, float(cell))
        except ValueError as exc:
            raise TerrainError(
                f"fine region {text!r}: expected name:x0,y0,x1,y1:cell, e.g. levee:0,0,100,50:0.5"
            ) from exc
        if not (x1 > x0 and y1 > y0 and region.cell > 0):
            raise TerrainError(f"fine region {text!r}: need x1 > x0, y1 > y0 and cell > 0")
        return region


def triangulate_nodes(nodes: np.ndarray) -> trimesh.Trimesh:
    """Delaunay triangulation (in x-y) of nodes with heights; faces wound counter-clockwise
    seen from above, so normals point up."""
    if len(nodes) < 3:
        raise TerrainError("a surface needs at least 3 nodes")
    try:
        tri = Delaunay(nodes[:, :2])
    except Exception as exc:  # qhull errors: collinear or duplicate-only input
        raise TerrainError(f"Delaunay triangulation failed: {exc}") from exc
    faces = tri.simplices.astype(np.int64)
    p = nodes[:, :2][faces]
    area2 = (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - (p[:, 2, 0] - p[:, 0, 0]) * (
        p[:, 1, 1] - p[:, 0, 1]
    )
    faces[area2 < 0] = faces[area2 < 0][:, [0, 2, 1]]
    return trimesh.Trimesh(vertices=nodes, faces=faces, process=False)


def grid_to_mesh(grid: Grid) -> trimesh.Trimesh:
    return triangulate_nodes(grid.nodes())


def snap_region(
    region: FineRegion, coarse: Grid
) -> tuple[tuple[float, float, float, float], float]:
    """The region's bounds snapped outward to coarse nodes (clipped to the grid) and a fine cell
    that divides the coarse cell."""
    c = coarse.cell
    bx0, by0, bx1, by1 = coarse.bounds
    i0 = max(math.floor((region.x0 - coarse.x0) / c + 1e-9), 0)
    j0 = max(math.floor((region.y0 - coarse.y0) / c + 1e-9), 0)
    i1 = min(math.ceil((region.x1 - coarse.x0) / c - 1e-9), coarse.z.shape[0] - 1)
    j1 = min(math.ceil((region.y1 - coarse.y0) / c - 1e-9), coarse.z.shape[1] - 1)
    if i1 <= i0 or j1 <= j0:
        raise TerrainError(f"fine region {region.name!r} lies outside the terrain grid")
    ratio = max(1, math.ceil(c / region.cell - 1e-9))
    bounds = (coarse.x0 + i0 * c, coarse.y0 + j0 * c, coarse.x0 + i1 * c, coarse.y0 + j1 * c)
    return bounds, c / ratio


def multires_nodes(coarse: Grid, fines: list[Grid]) -> np.ndarray:
    """Coarse nodes outside every fine grid's closed rectangle, plus all fine nodes (a node
    shared by two overlapping fine grids is kept once, from the first)."""
    nodes = coarse.nodes()
    keep = np.ones(len(nodes), dtype=bool)
    eps = 1e-9 * coarse.cell
    for g in fines:
        x0, y0, x1, y1 = g.bounds
        keep &= ~(
            (nodes[:, 0] >= x0 - eps)
            & (nodes[:, 0] <= x1 + eps)
            & (nodes[:, 1] >= y0 - eps)
            & (nodes[:, 1] <= y1 + eps)
        )
    parts = [nodes[keep]] + [g.nodes() for g in fines]
    allnodes = np.concatenate(parts)
    finest = min([coarse.cell] + [g.cell for g in fines])
    key = np.rint(allnodes[:, :2] / (1e-3 * finest)).astype(np.int64)
    _, first = np.unique(key, axis=0, return_index=True)
    return allnodes[np.sort(first)]


def build_surface(
    points: np.ndarray | None,
    grid: Grid | None,
    cell: float | None = None,
    fine_regions: tuple[FineRegion, ...] | list[FineRegion] = (),
) -> tuple[trimesh.Trimesh, dict[str, Any]]:
    """Points or a DEM grid -> coarse grid (+ fine grids in regions) -> Delaunay surface."""
    if grid is None and points is None:
        raise TerrainError("no terrain source given")
    if grid is not None:
        coarse = grid if cell is None or math.isclose(cell, grid.cell) else resample(grid, cell)
    else:
        assert points is not None
        if cell is None:
            area = np.ptp(points[:, 0]) * np.ptp(points[:, 1])
            cell = float(np.sqrt(area / len(points)))
        coarse = points_to_grid(points, cell)
    fines = []
    regions = []
    for region in fine_regions:
        bounds, fcell = snap_region(region, coarse)
        if grid is not None:
            fine = resample(grid, fcell, bounds)
        else:
            assert points is not None
            margin = fcell
            sel = (
                (points[:, 0] >= bounds[0] - margin)
                & (points[:, 0] <= bounds[2] + margin)
                & (points[:, 1] >= bounds[1] - margin)
                & (points[:, 1] <= bounds[3] + margin)
            )
            fine = (
                points_to_grid(points[sel], fcell, bounds)
                if sel.sum() >= 3
                else resample(coarse, fcell, bounds)
            )
        fines.append(fine)
        regions.append({"name": region.name, "bounds": list(bounds), "cell": fcell})
    nodes = multires_nodes(coarse, fines) if fines else coarse.nodes()
    mesh = triangulate_nodes(nodes)
    meta = {
        "crs": coarse.crs,
        "cell": coarse.cell,
        "fine_regions": regions,
        "nodes": int(len(nodes)),
        "triangles": int(len(mesh.faces)),
        "bounds": {"min": mesh.bounds[0].tolist(), "max": mesh.bounds[1].tolist()},
    }
    return mesh, meta


def write_stl(mesh: trimesh.Trimesh, path: str | Path) -> Path:
    """Binary STL (float32 coordinates)."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_bytes(trimesh.exchange.stl.export_stl(mesh))
    return p


def terrain_build(
    source: str | Path,
    out: str | Path,
    cell: float | None = None,
    fine_regions: tuple[FineRegion, ...] | list[FineRegion] = (),
) -> dict[str, Any]:
    """The `runup terrain build` pipeline as a function (for the service): source file (x y z
    text, LAS, or DEM raster) -> STL at `out`, plus a <stem>.meta.json sidecar with the CRS."""
    points, grid = load_source(source)
    mesh, meta = build_surface(points, grid, cell, fine_regions)
    path = write_stl(mesh, out)
    meta["source"] = str(source)
    meta["stl"] = str(path)
    meta["sidecar"] = str(write_sidecar(path, meta))
    return meta
