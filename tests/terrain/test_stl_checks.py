"""Bad STL input gets a clear TerrainError naming the problem (one test per problem)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from engine.errors import TerrainError
from engine.scene import Domain
from engine.terrain.stl import check_terrain_covers, inspect_stl, read_stl
from tests.terrain.conftest import plane_triangles, write_ascii_stl, write_binary_stl


def test_binary_and_ascii_read_the_same(tmp_path: Path) -> None:
    tri = plane_triangles(0, 0, 10, 5, z=1.5)
    b = read_stl(write_binary_stl(tmp_path / "b.stl", tri))
    a = read_stl(write_ascii_stl(tmp_path / "a.stl", tri))
    assert len(a.faces) == len(b.faces) == 2
    np.testing.assert_allclose(a.bounds, b.bounds)
    info = inspect_stl(tmp_path / "a.stl")
    assert info["triangles"] == 2
    assert info["bounds"]["max"] == [10.0, 5.0, 1.5]
    assert info["checks"]["format"] == "ascii"
    assert info["checks"]["kind"] == "height field"


def test_empty_file(tmp_path: Path) -> None:
    p = tmp_path / "empty.stl"
    p.write_bytes(b"")
    with pytest.raises(TerrainError, match="empty file"):
        read_stl(p)


def test_truncated_binary(tmp_path: Path) -> None:
    p = write_binary_stl(tmp_path / "t.stl", np.tile(plane_triangles(0, 0, 1, 1), (5, 1, 1)))
    p.write_bytes(p.read_bytes()[:-30])
    with pytest.raises(TerrainError, match="truncated binary STL: header declares 10 triangles"):
        read_stl(p)


def test_count_mismatch(tmp_path: Path) -> None:
    tri = np.tile(plane_triangles(0, 0, 1, 1), (5, 1, 1))
    p = write_binary_stl(tmp_path / "c.stl", tri, declared=4)
    with pytest.raises(TerrainError, match="triangle count mismatch: header declares 4"):
        read_stl(p)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_coordinates(tmp_path: Path, bad: float) -> None:
    tri = plane_triangles(0, 0, 1, 1)
    tri[1, 2, 2] = bad
    with pytest.raises(TerrainError, match="non-finite coordinates"):
        read_stl(write_binary_stl(tmp_path / "n.stl", tri))
    with pytest.raises(TerrainError, match="non-finite coordinates"):
        read_stl(write_ascii_stl(tmp_path / "n_ascii.stl", tri))


def test_all_degenerate_faces(tmp_path: Path) -> None:
    tri = np.array([[[0, 0, 0], [1, 1, 1], [2, 2, 2]], [[0, 0, 0], [0, 0, 0], [1, 0, 0]]])
    with pytest.raises(TerrainError, match="all 2 triangles are degenerate"):
        read_stl(write_binary_stl(tmp_path / "d.stl", tri))


def test_some_degenerate_faces_are_dropped(tmp_path: Path) -> None:
    tri = np.concatenate([plane_triangles(0, 0, 1, 1), [[[0, 0, 0], [1, 0, 0], [1, 0, 0]]]])
    info = inspect_stl(write_binary_stl(tmp_path / "d.stl", tri))
    assert info["triangles"] == 2
    assert info["checks"]["degenerate_dropped"] == 1


@pytest.mark.parametrize(
    "content",
    [b"hello, this is not a mesh", b"# an OBJ file\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n" * 4],
)
def test_not_an_stl(tmp_path: Path, content: bytes) -> None:
    p = tmp_path / "x.stl"
    p.write_bytes(content)
    with pytest.raises(TerrainError, match="not an STL"):
        read_stl(p)


def test_solid_header_without_facets(tmp_path: Path) -> None:
    p = tmp_path / "s.stl"
    p.write_text("solid nothing here\nendsolid\n")
    with pytest.raises(TerrainError, match="not an STL: starts with 'solid' but has no facets"):
        read_stl(p)


def test_triangle_count_over_limit(tmp_path: Path) -> None:
    tri = np.tile(plane_triangles(0, 0, 1, 1), (3, 1, 1))
    with pytest.raises(TerrainError, match="triangle count 6 exceeds the limit of 5"):
        read_stl(write_binary_stl(tmp_path / "l.stl", tri), max_triangles=5)
    with pytest.raises(TerrainError, match="triangle count 6 exceeds the limit of 5"):
        inspect_stl(write_ascii_stl(tmp_path / "l_ascii.stl", tri), max_triangles=5)


def test_absurd_extent_names_units(tmp_path: Path) -> None:
    tri = plane_triangles(0, 0, 5.0e6, 3.0e6)  # a 5 km site exported in millimetres
    with pytest.raises(TerrainError, match="millimetres"):
        read_stl(write_binary_stl(tmp_path / "mm.stl", tri))


def test_terrain_not_covering_domain(plane_stl: Path) -> None:
    mesh = read_stl(plane_stl)
    check_terrain_covers(mesh, Domain(min=[0, 0, -1], max=[10, 10, 1]))
    with pytest.raises(TerrainError, match="does not cover the domain's x-y footprint"):
        check_terrain_covers(mesh, Domain(min=[0, 0, -1], max=[12, 10, 1]))


def test_terrain_with_a_hole_does_not_cover(tmp_path: Path) -> None:
    # Two strips with a gap between them: the bounds cover the domain, the surface does not.
    tri = np.concatenate([plane_triangles(0, 0, 10, 4), plane_triangles(0, 6, 10, 10)])
    mesh = read_stl(write_binary_stl(tmp_path / "hole.stl", tri))
    with pytest.raises(TerrainError, match="hole"):
        check_terrain_covers(mesh, Domain(min=[0, 0, -1], max=[10, 10, 1]))


def test_structure_must_be_closed(plane_stl: Path) -> None:
    with pytest.raises(TerrainError, match="closed solid"):
        read_stl(plane_stl, solid=True)


def test_inspect_is_json_and_warns_on_float32_map_coordinates(tmp_path: Path) -> None:
    import json

    # UTM-like northings: float32 keeps only ~0.5 m there.
    tri = plane_triangles(500000.0, 4400000.0, 501000.0, 4401000.0, z=3.0)
    info = inspect_stl(write_binary_stl(tmp_path / "utm.stl", tri))
    json.dumps(info)
    assert any("float32" in w for w in info["checks"]["warnings"])
