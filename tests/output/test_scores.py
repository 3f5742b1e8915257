from __future__ import annotations

import json
import math
from pathlib import Path

import h5py
import numpy as np
import pytest
import rasterio

from engine.output.inundation import InundationGrid
from engine.output.scores import (
    aida,
    area_scores,
    mask_from_raster,
    modelled_runup,
    rasterize_observed,
    score_run,
    write_scores,
)


def test_area_scores_hand_computed() -> None:
    # model wet: columns 0-5 of a 4x10 grid (24 cells); observed wet: columns 2-7 (24 cells)
    model = np.zeros((4, 10), bool)
    model[:, :6] = True
    obs = np.zeros((4, 10), bool)
    obs[:, 2:8] = True
    s = area_scores(model, obs)
    # hits: cols 2-5 -> 16; misses: cols 6-7 -> 8; false alarms: cols 0-1 -> 8; rest 8
    assert (s["hits"], s["misses"], s["false_alarms"], s["correct_negatives"]) == (16, 8, 8, 8)
    assert s["hit_rate"] == pytest.approx(16 / 24)
    assert s["false_alarm_ratio"] == pytest.approx(8 / 24)
    assert s["critical_success_index"] == pytest.approx(16 / 32)
    iou = (model & obs).sum() / (model | obs).sum()
    assert s["critical_success_index"] == pytest.approx(iou)


def test_area_scores_edge_cases() -> None:
    empty = np.zeros((3, 3), bool)
    s = area_scores(empty, empty)
    assert math.isnan(s["hit_rate"]) and math.isnan(s["critical_success_index"])
    full = np.ones((3, 3), bool)
    s = area_scores(full, full)
    assert s["hit_rate"] == 1 and s["false_alarm_ratio"] == 0 and s["critical_success_index"] == 1
    valid = np.zeros((3, 3), bool)
    valid[0] = True
    assert area_scores(full, empty, valid)["false_alarms"] == 3
    with pytest.raises(ValueError):
        area_scores(full, np.ones((2, 2), bool))


def test_aida_hand_computed() -> None:
    obs = [2.0, 3.0, 4.0]
    mod = [1.0, 3.0, 8.0]  # ratios 2, 1, 0.5: logs ln2, 0, -ln2
    r = aida(obs, mod)
    assert r["n"] == 3
    assert r["K"] == pytest.approx(1.0)
    assert r["kappa"] == pytest.approx(math.exp(math.log(2) * math.sqrt(2 / 3)))
    r = aida([2.0, 2.0, 1.0, 5.0], [1.0, 1.0, math.nan, 0.0])  # unpaired points are skipped
    assert r["n"] == 2 and r["K"] == pytest.approx(2.0) and r["kappa"] == pytest.approx(1.0)
    assert math.isnan(aida([], [])["K"])


def _grid() -> InundationGrid:
    # 10 x 5 cells of 1 m, x in [0, 10], y in [0, 5]; ground rises 0.1 per metre in x
    g = InundationGrid(0.0, 10.0, 0.0, 5.0, 1.0, lambda x, y: 0.1 * x)
    g.max_depth[:, :6] = 0.5  # wet for x < 6
    return g


def test_rasterize_polygon_and_score() -> None:
    g = _grid()
    # observed polygon covers x in [2, 8], y in [0, 5]: centres 2.5..7.5 -> columns 2-7
    poly = {
        "type": "Feature",
        "properties": {},
        "geometry": {
            "type": "Polygon",
            "coordinates": [[[2, 0], [8, 0], [8, 5], [2, 5], [2, 0]]],
        },
    }
    mask = rasterize_observed(poly, g)
    assert mask.shape == (5, 10)
    assert mask[:, 2:8].all() and not mask[:, :2].any() and not mask[:, 8:].any()
    # a polygon in the south half only lands in the low rows (row 0 = south)
    south = {"type": "Polygon", "coordinates": [[[0, 0], [10, 0], [10, 2], [0, 2], [0, 0]]]}
    m2 = rasterize_observed(json.dumps(south), g)
    assert m2[:2].all() and not m2[2:].any()
    s = score_run(g, observed_area={"type": "FeatureCollection", "features": [poly]})
    a = s["area"]
    # model cols 0-5, observed cols 2-7, 5 rows: hits 20, misses 10, false alarms 10
    assert (a["hits"], a["misses"], a["false_alarms"]) == (20, 10, 10)
    assert a["critical_success_index"] == pytest.approx(0.5)


def test_raster_mask_input(tmp_path: Path) -> None:
    g = _grid()
    data = np.zeros((5, 10), np.uint8)
    data[:, 2:8] = 1  # north-up rows; uniform in y so flipping does not matter for columns
    data[0, :] = 1  # the northernmost row all wet
    path = tmp_path / "obs.tif"
    with rasterio.open(
        path,
        "w",
        driver="GTiff",
        height=5,
        width=10,
        count=1,
        dtype="uint8",
        transform=g.transform,
    ) as dst:
        dst.write(data, 1)
    mask = mask_from_raster(path, g)
    np.testing.assert_array_equal(mask, np.flipud(data).astype(bool))
    assert mask[-1].all()  # grid row ny-1 is the north row


def test_runup_points_and_h5(tmp_path: Path) -> None:
    g = _grid()
    # the last wet column is 5 (centre x = 5.5): surface = 0.55 + 0.5 = 1.05
    model = modelled_runup(g, np.array([[5.5, 2.5], [9.5, 2.5]]), search_radius=0.6)
    assert model[0] == pytest.approx(1.05) and math.isnan(model[1])
    s = score_run(
        g,
        runup_points=[{"x": 5.5, "y": 2.5, "height": 2.1}, (4.5, 0.5, 1.05)],
    )
    r = s["runup"]
    # ratios 2.1/1.05 = 2 and 1.05/1.05 = 1 (both points see column 5 within 2 cells)
    assert r["n"] == 2
    assert r["K"] == pytest.approx(math.sqrt(2))
    assert r["kappa"] == pytest.approx(math.exp(math.log(2) / 2))
    json.dumps(s, allow_nan=False)
    write_scores(tmp_path / "r.h5", s)
    with h5py.File(tmp_path / "r.h5", "r") as f:
        assert f["scores/runup"].attrs["K"] == pytest.approx(math.sqrt(2))
        assert json.loads(f["scores"].attrs["json"]) == s
