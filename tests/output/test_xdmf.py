from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import h5py
import numpy as np
import pytest
import pyvista as pv

from engine.output.xdmf import write_xdmf


def _read_blocks(xdmf: Path) -> list[tuple[float, pv.DataSet]]:
    """Every time step through VTK's XDMF reader, as (time, mesh)."""
    reader = pv.XdmfReader(str(xdmf))
    out = []
    for t in reader.time_values:
        reader.set_active_time_value(t)
        mesh = reader.read()
        if isinstance(mesh, pv.MultiBlock):
            mesh = mesh.combine()
        out.append((t, mesh))
    return out


@pytest.mark.parametrize("fixture", ["result3d", "result2d"])
def test_xdmf_opens_in_vtk(fixture: str, request: pytest.FixtureRequest) -> None:
    h5 = request.getfixturevalue(fixture)
    xdmf = write_xdmf(h5, h5.with_suffix(".xdmf"))
    root = ET.parse(xdmf).getroot()
    assert root.attrib["Version"] == "3.0"
    blocks = _read_blocks(xdmf)
    with h5py.File(h5, "r") as f:
        keys = sorted(f["frames"], key=int)
        assert [t for t, _ in blocks] == pytest.approx([f["frames"][k].attrs["time"] for k in keys])
        for (_, mesh), k in zip(blocks, keys, strict=True):
            g = f["frames"][k]
            assert mesh.n_points == g["position"].shape[0]
            np.testing.assert_allclose(mesh.point_data["pressure"], g["pressure"][()])
            np.testing.assert_array_equal(mesh.point_data["kind"], g["kind"][()])
            vel = np.asarray(mesh.point_data["velocity"])
            np.testing.assert_allclose(vel[:, : g["velocity"].shape[1]], g["velocity"][()])
            pts = np.asarray(mesh.points)
            dim = g["position"].shape[1]
            np.testing.assert_allclose(pts[:, :dim], g["position"][()], rtol=1e-6)
            if dim == 2:
                assert np.all(pts[:, 2] == 0)


def test_xdmf_relative_path_moves_with_pair(result3d: Path, tmp_path: Path) -> None:
    xdmf = write_xdmf(result3d, tmp_path / "result.xdmf")
    assert "result.h5:/frames/0/position" in xdmf.read_text()
    assert str(tmp_path) not in xdmf.read_text()
