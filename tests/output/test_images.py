from __future__ import annotations

import json
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

from engine.output.images import render_images

SIZE = (640, 360)
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _water(img: np.ndarray) -> np.ndarray:
    """Pixels in the water colour map: clearly bluer than red (walls are grey, the
    background is a pale grey-blue)."""
    r, g, b = (img[..., k].astype(int) for k in range(3))
    return (b - r > 60) & (b > 90)


def _load(path: Path) -> np.ndarray:
    assert path.read_bytes()[:8] == PNG_MAGIC
    img = iio.imread(path)
    assert img.shape[:2] == (SIZE[1], SIZE[0])
    return img[..., :3]


def _legend_present(img: np.ndarray) -> bool:
    """The vertical colour bar at the right: in one pixel column, both ends of the map (dark
    navy and light cyan) and many distinct shades between."""
    h, w = img.shape[:2]
    region = img[int(0.1 * h) : int(0.9 * h), int(0.86 * w) : int(0.95 * w)].astype(int)
    for col in range(region.shape[1]):
        c = region[:, col]
        navy = ((c[:, 2] - c[:, 0] > 60) & (c.sum(axis=1) < 250)).any()
        light = ((c[:, 0] > 150) & (c[:, 2] > 220) & (c[:, 2] - c[:, 0] > 15)).any()
        shades = len({tuple(p) for p in c[_water(c[None])[0]]})
        if navy and light and shades > 20:
            return True
    return False


@pytest.mark.parametrize("fixture", ["result3d", "result2d"])
def test_frames_show_water_and_legend(
    fixture: str, request: pytest.FixtureRequest, tmp_path: Path
) -> None:
    h5 = request.getfixturevalue(fixture)
    paths = render_images(h5, tmp_path / "images", size=SIZE, animation=True)
    names = [p.name for p in paths]
    assert names[:2] == ["frame_000.png", "frame_001.png"]
    assert "frames.gif" in names
    assert not list((tmp_path / "images").glob(".*"))  # no temporary files left behind
    centres = []
    for p in paths[:2]:
        img = _load(p)
        assert img.std() > 10  # not blank
        scene_part = _water(img)[:, : int(0.85 * SIZE[0])]  # left of the colour bar
        assert scene_part.sum() > 500, p.name  # water is drawn
        centres.append(np.nonzero(scene_part)[1].mean())
        assert _legend_present(img), p.name
        # the grey walls are drawn too
        r, g, b = (img[..., k].astype(int) for k in range(3))
        grey = (abs(r - g) < 8) & (abs(g - b) < 8) & (r > 60) & (r < 190)
        assert grey.sum() > 500
    # the synthetic water starts at the left end of the tank and moves right between frames
    assert centres[0] < 0.5 * SIZE[0]
    assert centres[1] > centres[0] + 10


def test_inundation_maps(result3d: Path, tmp_path: Path) -> None:
    paths = render_images(result3d, tmp_path, size=SIZE, frames=False)
    names = {p.name for p in paths}
    assert names == {
        "max_depth.png",
        "max_speed.png",
        "max_momentum_flux.png",
        "arrival_time_1cm.png",
        "arrival_time_10cm.png",
    }
    img = _load(tmp_path / "max_depth.png")
    h, w = img.shape[:2]
    water = _water(img)
    # the synthetic depth is wet for x < 1.6 of the 2 m grid: water on the left of the map,
    # white (dry, no terrain) on the right part of the map
    cols = np.nonzero(water[:, : int(0.8 * w)].any(axis=0))[0]
    assert water.sum() > 0.15 * h * w
    assert cols.min() < 0.15 * w
    dry = img[h // 2, int(0.8 * w) : int(0.85 * w)]
    assert (dry > 240).all()
    # colour bar: a narrow column at the right with the full gradient
    bar = water[:, int(0.85 * w) :]
    assert bar.sum() > 200
    for p in paths:
        assert _load(p).std() > 10


def test_maps_from_accumulated_grid_with_terrain_and_profile(tmp_path: Path) -> None:
    import h5py

    from engine.output.inundation import InundationGrid

    rng = np.random.default_rng(1)
    pts = rng.uniform([0, 0, 0], [6, 3, 0.4], size=(20_000, 3))
    terrain = lambda x, y: 0.1 * x + 0.02 * np.sin(3 * y)  # noqa: E731
    pts = pts[pts[:, 2] > terrain(pts[:, 0], pts[:, 1])]
    grid = InundationGrid(0, 6, 0, 3, 0.1, terrain)
    grid.update(0.5, pts, np.ones_like(pts), 0.05)
    profile = InundationGrid(0, 6, -0.05, 0.05, 0.1, 0.0)
    profile.update(0.5, pts[:, [0, 2]], np.ones((len(pts), 2)), 0.05)
    for name, g in (("plan", grid), ("profile", profile)):
        h5 = tmp_path / f"{name}.h5"
        with h5py.File(h5, "w") as f:
            f.attrs["scene"] = json.dumps({"name": name})
            g.write(f)
        paths = render_images(h5, tmp_path / name, size=SIZE)
        assert {"max_depth.png", "max_speed.png", "arrival_time_1cm.png"} <= {p.name for p in paths}
        img = _load(tmp_path / name / "max_depth.png")
        assert _water(img).sum() > 300


def test_frame_draws_terrain_surface(tmp_path: Path) -> None:
    import h5py

    from engine.output.inundation import InundationGrid
    from tests.output.conftest import write_result

    h5 = write_result(tmp_path / "result.h5", 3, n_frames=1)
    grid = InundationGrid(0, 2, 0, 0.5, 0.1, lambda x, y: 0.05 * x)
    with h5py.File(h5, "a") as f:
        grid.write(f)
    (frame,) = render_images(h5, tmp_path / "images", size=SIZE, maps=False)
    img = _load(frame).astype(int)
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    # the ground's warm grey: a little redder than blue, unlike the grey walls or the water
    ground = (r - b > 6) & (r - b < 40) & (abs(r - g) < 12) & (r > 60)
    assert ground.sum() > 2000
    assert _water(img).sum() > 500  # the water is still visible over the ground


def test_tank_side_walls_and_lid_are_left_out_of_3d_views() -> None:
    from engine.output.images import _side_walls

    scene = {"domain": {"min": [0, 0, 0], "max": [2, 1, 1]}}
    pos = np.array(
        [
            [1.0, 0.5, 0.5],  # water
            [1.0, 0.5, -0.1],  # floor wall: kept
            [1.0, 0.5, 0.2],  # terrain wall inside the domain: kept
            [-0.1, 0.5, 0.5],  # side wall beyond -x
            [1.0, 1.1, 0.5],  # side wall beyond +y
            [1.0, 0.5, 1.1],  # lid
            [-0.1, 0.5, 0.5],  # water that left through an open side: kept
        ]
    )
    kind = np.array([0, 1, 1, 1, 2, 1, 0], np.int8)
    assert _side_walls(pos, kind, scene).tolist() == [0, 0, 0, 1, 1, 1, 0]
    assert not _side_walls(pos, kind, {}).any()
