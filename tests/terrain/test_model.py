"""The particle model of terrain scenes: volumes, no fluid in the ground, full wall support."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from engine.errors import SceneError, TerrainError
from engine.scene import load_scene
from engine.terrain.model import build_terrain_model, estimate_terrain_particles
from tests.terrain.conftest import box_triangles, heightfield_triangles, write_binary_stl


def _scene(stl: Path, swl: float, dx: float, lo, hi, structures=()) -> object:  # noqa: ANN001
    return load_scene(
        {
            "dimensions": 3,
            "domain": {"min": lo, "max": hi},
            "terrain": {"stl": str(stl)},
            "still_water_level": swl,
            "structures": [{"name": n, "stl": str(p)} for n, p in structures],
            "dx": dx,
            "duration": 1.0,
        }
    )


def _midpoint_volume(f, swl: float, x1: float, y1: float, n: int = 2000) -> float:  # noqa: ANN001
    """Reference volume of water over z = f on [0, x1] x [0, y1] (fine midpoint rule: the
    integrand is piecewise linear, so this is the analytic value to ~1e-6)."""
    hx, hy = x1 / n, y1 / n
    X, Y = np.meshgrid((np.arange(n) + 0.5) * hx, (np.arange(n) + 0.5) * hy, indexing="ij")
    return float(np.clip(swl - f(X, Y), 0, None).sum() * hx * hy)


def _lattice_index(model, pts: np.ndarray) -> np.ndarray:  # noqa: ANN001
    lat = model.lattice
    return np.rint((pts - np.asarray(lat.origin)) / lat.dx - 0.5).astype(int)


def test_planar_volume(tmp_path: Path) -> None:
    # Lattice water columns are whole cells: the error is at most dx/2 at the ground and at the
    # surface, so the level sits on a cell face (1.32 = 33 dx) and the ground between two.
    z0, swl, dx = 0.31, 1.32, 0.04
    stl = write_binary_stl(
        tmp_path / "plane.stl", heightfield_triangles(lambda x, y: 0 * x + z0, -1, 5, -1, 4, 3)
    )
    model = build_terrain_model(_scene(stl, swl, dx, [0, 0, 0], [4, 3, 1.6]))
    volume = len(model.fluid) * dx**3
    assert volume == pytest.approx(4 * 3 * (swl - z0), rel=0.02)
    assert model.fluid[:, 2].min() > z0
    assert model.fluid[:, 2].max() < swl


def test_water_fills_to_the_still_water_level_whatever_the_floor(tmp_path: Path) -> None:
    # The floor 1.30 m under the level is 32.5 dx: on a lattice from that floor the top row
    # would stand at 1.30 m (0.02 m, half a spacing, low). The floor is lowered to 33 dx
    # under the level instead, and the water reaches it.
    z0, swl, dx = 0.31, 1.32, 0.04
    stl = write_binary_stl(
        tmp_path / "plane.stl", heightfield_triangles(lambda x, y: 0 * x + z0, -1, 5, -1, 4, 3)
    )
    scene = _scene(stl, swl, dx, [0, 0, 0.02], [4, 3, 1.6])
    assert scene.domain.min == [0, 0, pytest.approx(swl - 33 * dx, abs=1e-12)]
    model = build_terrain_model(scene)
    assert model.fluid[:, 2].max() == pytest.approx(swl - dx / 2, abs=1e-9)
    aligned = _scene(stl, swl, dx, [0, 0, 0], [4, 3, 1.6])
    assert aligned.domain.min == [0, 0, 0]  # already on a plane: left as written


def slope(x, y):  # noqa: ANN001, ANN201
    return 0.1 * x + 0.05 * y - 0.5


def test_sloped_volume_and_ground(tmp_path: Path) -> None:
    dx = 0.1
    stl = write_binary_stl(tmp_path / "slope.stl", heightfield_triangles(slope, -1, 11, -1, 9, 12))
    scene = _scene(stl, 0.3, dx, [0, 0, -1], [10, 8, 1.5])
    model = build_terrain_model(scene)
    reference = _midpoint_volume(slope, 0.3, 10, 8)
    assert len(model.fluid) * dx**3 == pytest.approx(reference, rel=0.02)
    # No fluid particle starts below (or on) the terrain.
    ground = slope(model.fluid[:, 0], model.fluid[:, 1])
    assert np.all(model.fluid[:, 2] > ground - 1e-6)
    # The estimate is exact for a scene without structures or dry pockets.
    assert estimate_terrain_particles(scene) == (len(model.fluid), len(model.wall))


def _check_full_support(model, r_cells: int) -> None:  # noqa: ANN001
    """Every lattice point within r cells of a fluid particle, inside the domain and below the
    ground, is a wall particle; and no fluid particle is within 0.5 dx of a wall particle."""
    lat = model.lattice
    shape = np.asarray(lat.shape)
    walls = [model.wall, *model.structure_walls.values()]
    solid_pts = np.concatenate(walls)
    occ = np.zeros(lat.shape, dtype=np.int8)
    fi = _lattice_index(model, model.fluid)
    si = _lattice_index(model, solid_pts)
    occ[tuple(si.T)] = 2
    assert not np.any(occ[tuple(fi.T)] == 2), "a fluid particle sits on a wall site"
    occ[tuple(fi.T)] = 1
    zt = model.height.z
    ka = np.searchsorted(lat.zs, zt, side="right")
    offsets = [
        (a, b, c)
        for a in range(-r_cells, r_cells + 1)
        for b in range(-r_cells, r_cells + 1)
        for c in range(-r_cells, r_cells + 1)
        if a * a + b * b + c * c <= r_cells * r_cells
    ]
    for off in offsets:
        q = fi + np.asarray(off)
        ok = np.all((q >= 0) & (q < shape), axis=1)
        q = q[ok]
        below = q[:, 2] < ka[q[:, 0], q[:, 1]]
        q = q[below]
        assert np.all(occ[tuple(q.T)] == 2), f"a solid site at offset {off} is not a wall"
    # Minimum fluid-wall distance (a lattice: at least dx).
    from scipy.spatial import cKDTree

    d, _ = cKDTree(solid_pts).query(model.fluid)
    assert d.min() >= 0.5 * lat.dx


def test_every_fluid_particle_near_ground_has_walls_under_it(tmp_path: Path) -> None:
    dx = 0.1

    def bumpy(x, y):  # noqa: ANN001, ANN202
        return 0.15 * x - 0.6 + 0.3 * np.sin(1.3 * y) * np.cos(0.9 * x) + 0.4 * (x > 5)

    stl = write_binary_stl(tmp_path / "bumpy.stl", heightfield_triangles(bumpy, -1, 9, -1, 5, 80))
    scene = _scene(stl, 0.4, dx, [0, 0, -1.5], [8, 4, 1.5])
    model = build_terrain_model(scene)
    _check_full_support(model, scene.wall_layers)
    # Directly under each fluid particle within 3h of the ground: a wall within 3h.
    zt = model.height.at(model.fluid[:, 0], model.fluid[:, 1])
    near = model.fluid[model.fluid[:, 2] - zt <= scene.support]
    walls = {tuple(p) for p in _lattice_index(model, model.wall)}
    for i, j, k in _lattice_index(model, near):
        assert any((i, j, k - m) in walls for m in range(1, scene.wall_layers + 1))


def test_thin_levee_stops_water_and_is_thickened(tmp_path: Path) -> None:
    dx = 0.1

    def ground_z(x, y):  # noqa: ANN001, ANN202
        # Sea side deepening seaward; behind the levee a pocket below sea level.
        return np.where(x < 4, -0.4 + 0.05 * x, -0.1) + 0 * y

    ground = write_binary_stl(tmp_path / "g.stl", heightfield_triangles(ground_z, -1, 9, -1, 4, 40))
    # A levee 0.04 thick (well under dx) across the whole domain at x = 4, crest at 0.2.
    levee = write_binary_stl(tmp_path / "levee.stl", box_triangles([3.98, -1, -1], [4.02, 4, 0.2]))
    scene = _scene(ground, 0.0, dx, [0, 0, -1], [8, 3, 0.5], [("levee", levee)])
    model = build_terrain_model(scene)
    lev = model.structure_walls["levee"]
    assert len(lev) > 0
    # At least wall_layers cells thick in x wherever it stands above the ground.
    idx = _lattice_index(model, lev)
    above = lev[:, 2] > model.height_at(lev[:, 0], lev[:, 1])
    for j, k in {(j, k) for _, j, k in idx[above]}:
        row = idx[(idx[:, 1] == j) & (idx[:, 2] == k), 0]
        assert row.max() - row.min() + 1 >= scene.wall_layers
    # Fluid on the sea side only (the ground behind the levee is below sea level, but it is
    # not connected to the sea, so it stays dry), and none inside the levee.
    assert model.fluid[:, 0].max() < 3.98
    assert model.info["fluid_dropped_not_connected_to_sea"] > 0
    _check_full_support(model, scene.wall_layers)
    # fill="all" floods the pocket behind the levee too, still not inside it.
    flooded = build_terrain_model(scene, fill="all")
    assert flooded.fluid[:, 0].max() > 4.02
    assert not np.any(np.abs(flooded.fluid[:, 0] - 4.0) < 0.02)


def test_no_fluid_below_terrain_everywhere(tmp_path: Path) -> None:
    stl = write_binary_stl(
        tmp_path / "high.stl", heightfield_triangles(lambda x, y: 2 + 0 * x, -1, 5, -1, 5, 2)
    )
    with pytest.raises(SceneError) as err:
        build_terrain_model(_scene(stl, 1.0, 0.2, [0, 0, 0], [4, 4, 3]))
    assert err.value.field == "still_water_level"
    assert "no fluid particles were created: still_water_level 1 is below the terrain" in str(
        err.value
    )


def test_terrain_not_covering_domain_is_refused(tmp_path: Path) -> None:
    stl = write_binary_stl(
        tmp_path / "small.stl", heightfield_triangles(lambda x, y: 0 * x, 0, 2, 0, 2, 2)
    )
    with pytest.raises(TerrainError, match="does not cover the domain"):
        build_terrain_model(_scene(stl, 1.0, 0.2, [0, 0, -1], [4, 4, 3]))


def test_closed_terrain_block_uses_its_top(tmp_path: Path) -> None:
    # Some tools export terrain as a closed block (top surface, sides, flat bottom).
    stl = write_binary_stl(tmp_path / "block.stl", box_triangles([-1, -1, -5], [5, 5, 0.2]))
    model = build_terrain_model(_scene(stl, 1.0, 0.1, [0, 0, -1], [4, 4, 1.5]))
    np.testing.assert_allclose(model.height.z, 0.2, atol=1e-6)
    assert len(model.fluid) == 40 * 40 * 8  # levels 0.25 .. 0.95


def test_no_fluid_inside_a_building(tmp_path: Path) -> None:
    dx = 0.1
    ground = write_binary_stl(
        tmp_path / "g.stl",
        heightfield_triangles(lambda x, y: -0.5 + 0.02 * x + 0 * y, -1, 5, -1, 5, 4),
    )
    house = write_binary_stl(
        tmp_path / "house.stl", box_triangles([1.23, 1.07, -0.6], [2.41, 2.66, 0.8])
    )
    model = build_terrain_model(
        _scene(ground, 0.2, dx, [0, 0, -1], [4, 4, 1.0], [("house", house)])
    )
    f = model.fluid
    inside = (f[:, 0] > 1.23) & (f[:, 0] < 2.41) & (f[:, 1] > 1.07) & (f[:, 1] < 2.66)
    assert not inside.any()
    h = model.structure_walls["house"]
    assert h[:, 2].max() > 0.7 and len(h) > 0
    _check_full_support(model, 3)


def test_water_above_the_domain_top_is_refused(tmp_path: Path) -> None:
    stl = write_binary_stl(
        tmp_path / "p.stl", heightfield_triangles(lambda x, y: 0 * x, -1, 5, -1, 5, 2)
    )
    with pytest.raises(SceneError, match="above the domain top"):
        build_terrain_model(_scene(stl, 2.0, 0.2, [0, 0, -1], [4, 4, 1.0]))
