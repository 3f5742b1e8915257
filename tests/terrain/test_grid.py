"""Points and DEM rasters -> grid -> Delaunay -> STL, and the multi-resolution join."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from engine.errors import TerrainError
from engine.terrain.delaunay import (
    FineRegion,
    build_surface,
    grid_to_mesh,
    terrain_build,
    write_stl,
)
from engine.terrain.grid import Grid, points_to_grid, read_points, read_raster
from engine.terrain.raster import surface_heights
from engine.terrain.stl import read_stl


def _wavy(x, y):  # noqa: ANN001, ANN202
    return 2.0 + 0.5 * np.sin(0.7 * x) * np.cos(0.4 * y) + 0.05 * x


def _grid(cell: float = 1.0) -> Grid:
    xs = np.arange(0, 20 + 1e-9, cell)
    ys = np.arange(0, 10 + 1e-9, cell)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    return Grid(0.0, 0.0, cell, _wavy(X, Y))


def test_grid_delaunay_stl_round_trip_reproduces_node_heights(tmp_path: Path) -> None:
    g = _grid(0.5)
    stl = write_stl(grid_to_mesh(g), tmp_path / "g.stl")
    mesh = read_stl(stl)
    assert len(mesh.faces) == 2 * (g.z.shape[0] - 1) * (g.z.shape[1] - 1)
    z = surface_heights(mesh.vertices, mesh.faces, g.xs, g.ys)
    # STL stores float32: heights near 2.5 are exact to ~2.4e-7.
    np.testing.assert_allclose(z, g.z, atol=1e-6)


def _edges(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    e = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    return np.unique(e, axis=0, return_counts=True)


def test_multiresolution_join_has_no_gap(tmp_path: Path) -> None:
    fine_src = _grid(0.25)
    region = FineRegion("levee", 5.3, 3.1, 12.7, 7.2, 0.3)  # snapped to [5, 13] x [3, 8], 0.25
    mesh, meta = build_surface(None, fine_src, cell=1.0, fine_regions=[region])
    assert meta["fine_regions"][0]["bounds"] == [5.0, 3.0, 13.0, 8.0]
    assert meta["fine_regions"][0]["cell"] == 0.25
    v, f = mesh.vertices, mesh.faces
    edges, counts = _edges(f)
    # The only boundary edges (used by one triangle) are on the outer rectangle: no crack.
    b = v[edges[counts == 1]]
    on_outer = (np.isclose(b[..., 0], 0) | np.isclose(b[..., 0], 20)).all(axis=1) | (
        np.isclose(b[..., 1], 0) | np.isclose(b[..., 1], 10)
    ).all(axis=1)
    assert on_outer.all()
    assert counts.max() == 2
    # Every edge along the fine patch's boundary is shared by two triangles.
    mid = v[edges].mean(axis=1)
    on_patch = (
        (np.isclose(mid[:, 0], 5) | np.isclose(mid[:, 0], 13)) & (mid[:, 1] > 3) & (mid[:, 1] < 8)
    ) | ((np.isclose(mid[:, 1], 3) | np.isclose(mid[:, 1], 8)) & (mid[:, 0] > 5) & (mid[:, 0] < 13))
    assert on_patch.sum() >= 2 * (32 + 20) and np.all(counts[on_patch] == 2)
    # The surface covers the footprint exactly once (projected areas add up).
    p = v[f][:, :, :2]
    a, b = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    area = 0.5 * np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
    assert area.sum() == pytest.approx(200.0)
    # And it is one sheet: every column has a height, and fine nodes carry the fine heights.
    stl = write_stl(mesh, tmp_path / "mr.stl")
    m2 = read_stl(stl)
    xs = np.arange(5, 13 + 1e-9, 0.25)
    ys = np.arange(3, 8 + 1e-9, 0.25)
    z = surface_heights(m2.vertices, m2.faces, xs, ys)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    np.testing.assert_allclose(z, _wavy(X, Y), atol=1e-5)


def test_points_to_grid_averages_and_fills_holes() -> None:
    rng = np.random.default_rng(0)
    pts = rng.uniform([0, 0], [10, 10], size=(4000, 2))
    z = 0.3 * pts[:, 0] - 0.1 * pts[:, 1] + 1
    # Cut a hole: no points in [4, 6] x [4, 6].
    keep = ~((np.abs(pts[:, 0] - 5) < 1) & (np.abs(pts[:, 1] - 5) < 1))
    g = points_to_grid(np.c_[pts[keep], z[keep]], 0.5, (0, 0, 10, 10))
    assert np.isfinite(g.z).all()
    X, Y = np.meshgrid(g.xs, g.ys, indexing="ij")
    np.testing.assert_allclose(g.z, 0.3 * X - 0.1 * Y + 1, atol=0.12)


def test_xyz_text_with_header_and_commas(tmp_path: Path) -> None:
    p = tmp_path / "pts.csv"
    X, Y = np.meshgrid(np.arange(0, 5.1, 0.5), np.arange(0, 3.1, 0.5), indexing="ij")
    rows = [f"{x},{y},{0.2 * x:.4f}" for x, y in zip(X.ravel(), Y.ravel(), strict=True)]
    p.write_text("x,y,z\n" + "\n".join(rows) + "\n")
    pts = read_points(p)
    assert pts.shape == (X.size, 3)
    meta = terrain_build(p, tmp_path / "out" / "t.stl", cell=0.5)
    mesh = read_stl(meta["stl"])
    assert mesh.bounds.tolist() == [[0, 0, 0], [5, 3, 1]]


def test_not_a_point_file(tmp_path: Path) -> None:
    p = tmp_path / "bad.xyz"
    p.write_text("this is\nnot a point\nfile at all\n")
    with pytest.raises(TerrainError, match="not an x y z point file"):
        read_points(p)


def test_fine_region_syntax() -> None:
    r = FineRegion.parse("levee:10,20,30,40:0.5")
    assert (r.name, r.x0, r.y1, r.cell) == ("levee", 10.0, 40.0, 0.5)
    with pytest.raises(TerrainError, match="expected name:x0,y0,x1,y1:cell"):
        FineRegion.parse("levee:10,20,30:0.5")


def test_geotiff_with_crs_and_nodata(tmp_path: Path) -> None:
    rasterio = pytest.importorskip("rasterio")
    from rasterio.transform import from_origin

    z = np.tile(np.arange(8, dtype=np.float32), (6, 1))  # rows north to south, z = column
    z[2, 3] = -9999.0
    path = tmp_path / "dem.tif"
    with rasterio.open(
        path,
        "w",
        driver="GTiff",
        height=6,
        width=8,
        count=1,
        dtype="float32",
        crs="EPSG:32654",
        transform=from_origin(500000.0, 4400060.0, 10.0, 10.0),
        nodata=-9999.0,
    ) as dst:
        dst.write(z, 1)
    g = read_raster(path)
    assert g.cell == 10.0 and g.z.shape == (8, 6)
    assert (g.x0, g.y0) == (500005.0, 4400005.0)
    np.testing.assert_allclose(g.z[:, 0], np.arange(8))  # the nodata pixel was filled
    assert np.isfinite(g.z).all()
    meta = terrain_build(path, tmp_path / "dem.stl")
    side = json.loads((tmp_path / "dem.meta.json").read_text())
    assert "32654" in side["crs"] or "UTM zone 54N" in side["crs"]
    assert meta["triangles"] == 2 * 7 * 5


def test_ascii_grid(tmp_path: Path) -> None:
    pytest.importorskip("rasterio")
    p = tmp_path / "dem.asc"
    p.write_text(
        "ncols 4\nnrows 3\nxllcorner 0\nyllcorner 0\ncellsize 2\nNODATA_value -9999\n"
        "3 3 3 3\n2 2 -9999 2\n1 1 1 1\n"
    )
    g = read_raster(p)
    assert (g.x0, g.y0, g.cell) == (1.0, 1.0, 2.0)
    np.testing.assert_allclose(g.z[0], [1, 2, 3])
    assert np.isfinite(g.z).all()


def test_las_points(tmp_path: Path) -> None:
    laspy = pytest.importorskip("laspy")
    header = laspy.LasHeader(point_format=3, version="1.2")
    header.scales = np.array([0.01, 0.01, 0.01])
    las = laspy.LasData(header)
    X, Y = np.meshgrid(np.arange(0, 10.0, 0.5), np.arange(0, 6.0, 0.5), indexing="ij")
    las.x, las.y, las.z = X.ravel(), Y.ravel(), 0.1 * X.ravel()
    path = tmp_path / "pts.las"
    las.write(path)
    pts = read_points(path)
    assert pts.shape == (X.size, 3)
    meta = terrain_build(path, tmp_path / "las.stl", cell=1.0)
    assert meta["triangles"] > 0
