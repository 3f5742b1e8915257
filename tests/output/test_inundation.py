from __future__ import annotations

import json
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
import rasterio

from engine.output.inundation import InundationGrid, crs_from_sidecar
from engine.scene import load_scene

DX = 0.05


def slope(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    return 0.1 * x + 0.05 * y


def still_water(eta: float, lo=(0.0, 0.0), hi=(4.0, 2.0)) -> np.ndarray:
    """Particles on a dx lattice between the sloping ground and the level eta, the top layer
    at eta - dx/2 (what a settled ISPH column looks like)."""
    xs = np.arange(lo[0] + DX / 2, hi[0], DX)
    ys = np.arange(lo[1] + DX / 2, hi[1], DX)
    zs = eta - DX / 2 - DX * np.arange(int(eta / DX) + 2)
    X, Y, Z = np.meshgrid(xs, ys, zs, indexing="ij")
    pts = np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1)
    return pts[pts[:, 2] > slope(pts[:, 0], pts[:, 1])]


def test_still_water_depth_field() -> None:
    eta = 0.3
    grid = InundationGrid(0.0, 4.0, 0.0, 2.0, 2 * DX, slope)
    pts = still_water(eta)
    for t in (0.0, 0.1, 0.2):
        grid.update(t, pts, np.zeros_like(pts), DX)
    xx, yy = np.meshgrid(grid.x, grid.y)
    known = np.clip(eta - slope(xx, yy), 0.0, None)
    # Cells whose whole footprint is under water have exactly eta - terrain(centre); the
    # shoreline cells may hold a particle on the wet side only, so skip one cell around it.
    ground_hi = slope(xx + grid.spacing / 2, yy + grid.spacing / 2)
    full = eta - ground_hi > DX
    np.testing.assert_allclose(grid.max_depth[full], known[full], atol=1e-9)
    ground_lo = slope(xx - grid.spacing / 2, yy - grid.spacing / 2)
    assert np.all(grid.max_depth[ground_lo > eta] == 0)  # dry land stays dry
    assert np.all(grid.max_speed == 0) and np.all(grid.max_momentum_flux == 0)
    # All wet cells arrived at the first update
    wet = grid.max_depth > grid.thresholds[0]
    assert np.all(grid.arrival_time[0][wet] == 0.0)
    assert np.all(np.isnan(grid.arrival_time[0][~wet]))


def front(t: float, c: float, h: float, x0: float, length: float) -> tuple[np.ndarray, np.ndarray]:
    """A bore of depth h on flat ground, front at x0 + c t, flowing at speed c; its face ramps
    linearly from 0 to h over `length` behind the front."""
    xf = x0 + c * t
    xs = np.arange(DX / 2, xf, DX)
    ys = np.arange(DX / 2, 0.5, DX)
    zs = np.arange(DX / 2, h, DX)
    X, Y, Z = np.meshgrid(xs, ys, zs, indexing="ij")
    pts = np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1)
    local_h = h * np.clip((xf - pts[:, 0]) / length, 0.0, 1.0)
    pts = pts[pts[:, 2] + DX / 2 <= local_h + 1e-12]
    vel = np.zeros_like(pts)
    vel[:, 0] = c
    return pts, vel


def test_arrival_of_moving_front_within_one_interval() -> None:
    c, h, x0, length, interval = 1.5, 0.6, 0.5, 0.6, 0.1
    thresholds = (0.01, 0.2, 0.4)
    grid = InundationGrid(0.0, 5.0, 0.0, 0.5, 0.1, 0.0, thresholds=thresholds)
    times = np.arange(0.0, 3.0 + 1e-9, interval)
    for t in times:
        grid.update(t, *front(t, c, h, x0, length), DX)
    for j, thr in enumerate(thresholds):
        # depth exceeds thr once the front is length*thr/h past the cell centre
        exact = (grid.x - x0 + length * thr / h) / c
        reached = (exact > 0) & (exact < times[-1] - interval)
        got = grid.arrival_time[j, 0]
        assert np.all(np.abs(got[reached] - exact[reached]) <= interval + 1e-9), thr
        assert np.all(np.isnan(got[exact > times[-1] + interval]))
    # Behind the fully developed front: depth h, speed c, flux h c^2
    behind = grid.x < x0 + c * times[-1] - length - grid.spacing
    np.testing.assert_allclose(grid.max_depth[:, behind], h, atol=DX / 2 + 1e-9)
    np.testing.assert_allclose(grid.max_speed[:, behind], c)
    np.testing.assert_allclose(grid.max_momentum_flux[:, behind], grid.max_depth[:, behind] * c**2)


def test_write_read_geotiff_geojson(tmp_path: Path) -> None:
    grid = InundationGrid(100.0, 104.0, 200.0, 202.0, 2 * DX, slope, crs="EPSG:32654")
    grid.terrain[:] = slope(*np.meshgrid(grid.x - 100.0, grid.y - 200.0))
    pts = still_water(0.3) + [100.0, 200.0, 0.0]  # the same tank, in map coordinates
    grid.update(1.0, pts, np.zeros_like(pts), DX)
    assert grid.wet_mask().sum() > 10
    h5 = tmp_path / "result.h5"
    with h5py.File(h5, "w") as f:
        grid.write(f)
    with h5py.File(h5, "r") as f:
        g = f["inundation"]
        assert g["max_depth"].shape == (grid.ny, grid.nx)
        assert g["arrival_time"].shape == (3, grid.ny, grid.nx)
        np.testing.assert_array_equal(g["thresholds"][()], [0.01, 0.1, 0.5])
        np.testing.assert_array_equal(g.attrs["thresholds"], [0.01, 0.1, 0.5])
        np.testing.assert_allclose(g["x"][()], grid.x)
    again = InundationGrid.read(h5)
    np.testing.assert_array_equal(again.max_depth, grid.max_depth)
    assert again.extent == pytest.approx(grid.extent)

    tif = grid.export_geotiff(tmp_path / "inundation.tif")
    with rasterio.open(tif) as src:
        assert src.count == 6 and src.crs.to_epsg() == 32654
        assert src.descriptions[0] == "max_depth"
        np.testing.assert_allclose(src.read(1), np.flipud(grid.max_depth), rtol=1e-6)
        # north-west corner cell sits at (xmin, ymax)
        x, y = src.xy(0, 0)
        assert (x, y) == pytest.approx((grid.x[0], grid.y[-1]))

    gj = grid.inundated_geojson(0.01)
    assert gj["type"] == "FeatureCollection" and gj["features"]
    json.dumps(gj)
    from rasterio.features import rasterize

    back = rasterize(
        [(f["geometry"], 1) for f in gj["features"]],
        out_shape=(grid.ny, grid.nx),
        transform=grid.transform,
    )
    np.testing.assert_array_equal(np.flipud(back).astype(bool), grid.wet_mask(0.01))


def test_from_scene_box_2d_and_speed() -> None:
    scene = load_scene(
        {
            "dimensions": 2,
            "domain": {"min": [0, 0], "max": [2, 1]},
            "fluid": {"boxes": [{"min": [0, 0], "max": [0.5, 0.4]}]},
            "obstacles": {"boxes": [{"min": [1.0, 0.0], "max": [1.2, 0.1]}]},
            "dx": 0.02,
            "duration": 1,
        }
    )
    grid = InundationGrid.from_scene(scene)
    assert grid.spacing == pytest.approx(0.04) and grid.ny == 1 and grid.nx == 50
    assert grid.terrain[0, 26] == pytest.approx(0.1) and grid.terrain[0, 0] == 0.0
    x = np.arange(0.01, 0.5, 0.02)
    z = np.arange(0.01, 0.4, 0.02)
    X, Z = np.meshgrid(x, z)
    pts = np.stack([X.ravel(), Z.ravel()], axis=1)
    grid.update(0.0, pts, np.zeros_like(pts), 0.02)
    np.testing.assert_allclose(grid.max_depth[0, :12], 0.4)
    assert np.all(grid.max_depth[0, 13:] == 0)


def test_update_is_fast_for_1e5_particles() -> None:
    rng = np.random.default_rng(0)
    grid = InundationGrid(0, 100, 0, 50, 0.5, lambda x, y: 0.01 * x)
    pos = rng.uniform([0, 0, 0], [100, 50, 2], size=(100_000, 3))
    vel = rng.normal(size=(100_000, 3))
    grid.update(0.0, pos, vel, 0.25)  # warm-up
    t0 = time.perf_counter()
    for k in range(5):
        grid.update(0.1 * k, pos, vel, 0.25)
    assert (time.perf_counter() - t0) / 5 < 0.05


def test_crs_from_sidecar(tmp_path: Path) -> None:
    stl = tmp_path / "coast.stl"
    stl.write_text("solid x\nendsolid x\n")
    assert crs_from_sidecar(stl) is None
    (tmp_path / "coast.meta.json").write_text(json.dumps({"crs": "EPSG:6677", "cell": 5}))
    assert crs_from_sidecar(stl) == "EPSG:6677"
    assert crs_from_sidecar(None) is None


def test_checkpoint_resume_equals_uninterrupted(tmp_path: Path) -> None:
    c, h, x0, length = 1.5, 0.6, 0.5, 0.6
    times = np.arange(0.0, 2.0 + 1e-9, 0.1)
    whole = InundationGrid(0.0, 5.0, 0.0, 0.5, 0.1, 0.0, crs="EPSG:32654")
    first = InundationGrid(0.0, 5.0, 0.0, 0.5, 0.1, 0.0, crs="EPSG:32654")
    for t in times:
        whole.update(t, *front(t, c, h, x0, length), DX)
    for t in times[:10]:
        first.update(t, *front(t, c, h, x0, length), DX)
    ckpt = tmp_path / "checkpoint.h5"
    first.write(ckpt)
    resumed = InundationGrid.read(ckpt)
    assert resumed.last_time == pytest.approx(times[9]) and resumed.crs == "EPSG:32654"
    for t in times[10:]:
        resumed.update(t, *front(t, c, h, x0, length), DX)
    for name in ("max_depth", "max_speed", "max_momentum_flux", "arrival_time", "terrain"):
        np.testing.assert_array_equal(getattr(resumed, name), getattr(whole, name), name)
    assert resumed.updates == whole.updates
