"""Scores of a run against what was surveyed.

Area: the model's wet cells against an observed inundation area on the same grid, by the
contingency counts of forecast verification:
    hit rate (probability of detection)   H  = hits / (hits + misses)
    false-alarm ratio                     F  = false alarms / (hits + false alarms)
    critical success index (threat score) CSI = hits / (hits + misses + false alarms),
                                          which is the intersection over union of wet cells.
Points: Aida's (1978) K and kappa for run-up heights, with K_i = observed_i / modelled_i:
    log K     = mean(log K_i)                       (K = geometric mean; 1 is unbiased)
    log kappa = sqrt(mean((log K_i)^2) - (log K)^2) (kappa = geometric standard deviation)
A ratio with no denominator (e.g. no observed wet cell) is reported as NaN, never as 0 or 1,
so that a page cannot show a perfect score for an empty comparison.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from engine.output.inundation import InundationGrid


def _ratio(num: int, den: int) -> float:
    return num / den if den > 0 else math.nan


def area_scores(
    model_wet: np.ndarray, observed_wet: np.ndarray, valid: np.ndarray | None = None
) -> dict[str, float | int]:
    """Contingency counts and H, F, CSI of two boolean masks of the same shape. `valid`
    restricts the comparison (e.g. to the surveyed region)."""
    m = np.asarray(model_wet, dtype=bool)
    o = np.asarray(observed_wet, dtype=bool)
    if m.shape != o.shape:
        raise ValueError(f"masks differ in shape: model {m.shape}, observed {o.shape}")
    if valid is not None:
        v = np.asarray(valid, dtype=bool)
        m, o = m[v], o[v]
    hits = int(np.count_nonzero(m & o))
    misses = int(np.count_nonzero(~m & o))
    false_alarms = int(np.count_nonzero(m & ~o))
    correct_negatives = int(np.count_nonzero(~m & ~o))
    return {
        "hits": hits,
        "misses": misses,
        "false_alarms": false_alarms,
        "correct_negatives": correct_negatives,
        "hit_rate": _ratio(hits, hits + misses),
        "false_alarm_ratio": _ratio(false_alarms, hits + false_alarms),
        "critical_success_index": _ratio(hits, hits + misses + false_alarms),
    }


def _geometries(observed: Any) -> list[dict]:
    """GeoJSON text / path / FeatureCollection / Feature / geometry -> list of geometries."""
    if isinstance(observed, Path) or (
        isinstance(observed, str) and not observed.lstrip().startswith("{")
    ):
        observed = Path(observed).read_text()
    if isinstance(observed, str | bytes):
        observed = json.loads(observed)
    kind = observed.get("type")
    if kind == "FeatureCollection":
        return [f["geometry"] for f in observed["features"] if f.get("geometry")]
    if kind == "Feature":
        return [observed["geometry"]]
    return [observed]


def rasterize_observed(observed: Any, grid: InundationGrid) -> np.ndarray:
    """An observed inundation area (GeoJSON polygons in the grid's coordinates) as a boolean
    mask on the grid, rows south to north like the grid. A cell is wet when its centre lies
    inside a polygon (rasterio's default rule)."""
    from rasterio.features import rasterize

    shapes = [(g, 1) for g in _geometries(observed)]
    if not shapes:
        return np.zeros((grid.ny, grid.nx), dtype=bool)
    raster = rasterize(
        shapes, out_shape=(grid.ny, grid.nx), transform=grid.transform, fill=0, dtype="uint8"
    )
    return np.flipud(raster).astype(bool)


def mask_from_raster(path: str | Path, grid: InundationGrid) -> np.ndarray:
    """An observed wet/dry raster (non-zero = wet) resampled onto the grid by nearest
    neighbour; a raster without a CRS is taken to be in the grid's coordinates."""
    import rasterio
    from rasterio.warp import Resampling, reproject

    with rasterio.open(path) as src:
        data = src.read(1)
        wet = (data != 0) & ~np.isnan(data.astype(float))
        if src.nodata is not None and not np.isnan(src.nodata):
            wet &= data != src.nodata
        out = np.zeros((grid.ny, grid.nx), dtype=np.uint8)
        crs = src.crs or grid.crs or "EPSG:3857"  # same-CRS warp: only the grids differ
        reproject(
            wet.astype(np.uint8),
            out,
            src_transform=src.transform,
            src_crs=crs,
            dst_transform=grid.transform,
            dst_crs=grid.crs or crs,
            resampling=Resampling.nearest,
        )
    return np.flipud(out).astype(bool)


def aida(observed: Iterable[float], modelled: Iterable[float]) -> dict[str, float | int]:
    """Aida's K and kappa over the pairs where both heights are positive and finite."""
    o = np.asarray(list(observed), dtype=float)
    m = np.asarray(list(modelled), dtype=float)
    if o.shape != m.shape:
        raise ValueError("observed and modelled must pair up one to one")
    ok = np.isfinite(o) & np.isfinite(m) & (o > 0) & (m > 0)
    n = int(ok.sum())
    if n == 0:
        return {"n": 0, "K": math.nan, "kappa": math.nan}
    logk = np.log(o[ok] / m[ok])
    mean = float(logk.mean())
    var = max(0.0, float(np.mean(logk**2)) - mean**2)  # clip rounding below zero
    return {"n": n, "K": math.exp(mean), "kappa": math.exp(math.sqrt(var))}


def modelled_runup(
    grid: InundationGrid, points_xy: np.ndarray, search_radius: float | None = None
) -> np.ndarray:
    """The model's run-up height at survey points: the highest maximum water surface
    (terrain + max depth) among wet cells within `search_radius` (default 2 cells) of each
    point; NaN where no wet cell is that close."""
    pts = np.atleast_2d(np.asarray(points_xy, dtype=float))[:, :2]
    radius = 2.0 * grid.spacing if search_radius is None else float(search_radius)
    xx, yy = np.meshgrid(grid.x, grid.y)
    wet = grid.wet_mask()
    surface = np.where(wet, grid.terrain + grid.max_depth, -np.inf)
    out = np.full(len(pts), np.nan)
    for k, (px, py) in enumerate(pts):
        near = (xx - px) ** 2 + (yy - py) ** 2 <= radius**2
        best = surface[near].max(initial=-np.inf)
        if np.isfinite(best):
            out[k] = best
    return out


def score_run(
    grid: InundationGrid,
    *,
    observed_area: Any = None,
    observed_mask: np.ndarray | str | Path | None = None,
    runup_points: Iterable[Mapping[str, float] | Iterable[float]] | None = None,
    threshold: float | None = None,
) -> dict[str, Any]:
    """All the scores a scene asks for, as a JSON-ready dict for report.json:
    {"area": {...area_scores, "threshold_m"}, "runup": {"n", "K", "kappa", "points": [...]}}.
    `observed_area`: GeoJSON; `observed_mask`: a boolean (ny, nx) array or a raster path;
    `runup_points`: dicts {"x", "y", "height"} or (x, y, height) triples."""
    out: dict[str, Any] = {}
    thr = float(grid.thresholds[0] if threshold is None else threshold)
    obs = None
    if observed_area is not None:
        obs = rasterize_observed(observed_area, grid)
    elif isinstance(observed_mask, str | Path):
        obs = mask_from_raster(observed_mask, grid)
    elif observed_mask is not None:
        obs = np.asarray(observed_mask, dtype=bool)
    if obs is not None:
        out["area"] = {**area_scores(grid.wet_mask(thr), obs), "threshold_m": thr}
    if runup_points is not None:
        rows = [
            (p["x"], p["y"], p["height"]) if isinstance(p, Mapping) else tuple(p)[:3]
            for p in runup_points
        ]
        if rows:
            arr = np.asarray(rows, dtype=float)
            model = modelled_runup(grid, arr[:, :2])
            out["runup"] = {
                **aida(arr[:, 2], model),
                "points": [
                    {"x": x, "y": y, "observed": h, "modelled": None if np.isnan(m) else m}
                    for (x, y, h), m in zip(arr.tolist(), model.tolist(), strict=True)
                ],
            }
    return _json_ready(out)


def _json_ready(obj: Any) -> Any:
    # NaN is not JSON; report "no value" as null.
    if isinstance(obj, dict):
        return {k: _json_ready(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_json_ready(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def write_scores(h5file: h5py.File | h5py.Group | str | Path, scores: Mapping[str, Any]) -> None:
    """Store scores in `/scores/`: the whole dict as JSON text in attribute `json`, and each
    number of the area and run-up scores as an attribute of `/scores/area` and `/scores/runup`
    (NaN where the report has null)."""
    if isinstance(h5file, str | Path):
        with h5py.File(h5file, "a") as f:
            write_scores(f, scores)
        return
    if "scores" in h5file:
        del h5file["scores"]
    g = h5file.create_group("scores")
    g.attrs["json"] = json.dumps(scores)
    for part in ("area", "runup"):
        if part in scores:
            sub = g.create_group(part)
            for k, v in scores[part].items():
                if isinstance(v, int | float) or v is None:
                    sub.attrs[k] = math.nan if v is None else v
