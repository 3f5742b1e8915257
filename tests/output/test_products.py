from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

import h5py
import numpy as np
import pytest

from engine.output.inundation import InundationGrid
from engine.output.products import finish_outputs
from tests.output.conftest import write_result


def test_finish_outputs_end_to_end(tmp_path: Path) -> None:
    h5 = write_result(tmp_path / "result.h5", 3)
    grid = InundationGrid(0.0, 2.0, 0.0, 0.5, 0.1, 0.0, crs="EPSG:32654")
    with h5py.File(h5, "r") as f:
        for k in f["frames"]:
            g = f["frames"][k]
            fluid = g["kind"][()] == 0
            grid.update(g.attrs["time"], g["position"][fluid], g["velocity"][fluid], 0.05)
    observed = {
        "area": {"type": "Polygon", "coordinates": [[[0, 0], [1, 0], [1, 0.5], [0, 0.5], [0, 0]]]},
        "runup_points": [{"x": 0.85, "y": 0.25, "height": 0.5}],
    }
    scene = SimpleNamespace(outputs=SimpleNamespace(images=True), observed=observed)
    out = finish_outputs(h5, tmp_path, scene=scene, inundation=grid, size=(480, 270))
    rep = out["report"]
    json.dumps(rep, allow_nan=False)
    assert {"result.xdmf", "inundation.geojson", "inundation.tif"} <= set(rep["files"])
    assert "frame_000.png" in rep["images"] and "max_depth.png" in rep["images"]
    assert rep["frames"] == 2
    area = rep["scores"]["area"]
    # wet for x < 0.9 (frame 1 shifts the 0.6 m block by 0.3 m): 9 of the 10 observed columns
    assert area["hit_rate"] == pytest.approx(0.9)
    assert area["false_alarm_ratio"] == 0
    assert rep["scores"]["runup"]["n"] == 1
    with h5py.File(h5, "r") as f:
        assert "inundation/max_depth" in f and "scores" in f
        np.testing.assert_allclose(f["inundation/max_depth"][0, :9], 0.4)
    for p in out["files"].values():
        assert p.is_file()


def test_finish_outputs_without_grid_or_images(tmp_path: Path) -> None:
    h5 = write_result(tmp_path / "result.h5", 2)
    scene = SimpleNamespace(outputs=SimpleNamespace(images=False))
    out = finish_outputs(h5, tmp_path, scene=scene)
    assert out["report"]["files"] == ["result.xdmf"]
    assert not (tmp_path / "images").exists()
