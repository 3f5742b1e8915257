"""The end-of-run step: everything issue 6 derives from result.h5, in one call for engine.run.

    grid = InundationGrid.from_scene(scene, terrain_height)     # before the time loop
    grid.update(t, fluid_pos, fluid_vel, scene.dx)              # each step (or every few)
    ... the writer closes result.h5 ...
    summary = finish_outputs(out_dir / "result.h5", out_dir, scene=scene, inundation=grid)
    report["outputs"] = summary["report"]                       # scores, images, files

Order matters: the inundation grids and scores go into result.h5 first, so that the XDMF index
and the maps are made from the finished file.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import h5py

from engine.output.images import render_images
from engine.output.inundation import InundationGrid
from engine.output.scores import score_run, write_scores
from engine.output.xdmf import write_xdmf

log = logging.getLogger("runup.engine.output")


def _observed(scene: Any) -> dict[str, Any]:
    """Observed inundation / run-up points from the scene, when its schema has them
    (`observed.area` GeoJSON, `observed.mask` raster path, `observed.runup_points`)."""
    obs = getattr(scene, "observed", None)
    if obs is None:
        return {}
    get = obs.get if isinstance(obs, dict) else lambda k, d=None: getattr(obs, k, d)
    out = {
        "observed_area": get("area"),
        "observed_mask": get("mask"),
        "runup_points": get("runup_points"),
    }
    if hasattr(out["observed_area"], "model_dump"):
        out["observed_area"] = out["observed_area"].model_dump()
    pts = out["runup_points"]
    if pts is not None:
        out["runup_points"] = [p.model_dump() if hasattr(p, "model_dump") else p for p in pts]
    return {k: v for k, v in out.items() if v is not None}


def finish_outputs(
    h5_path: str | Path,
    out_dir: str | Path,
    *,
    scene: Any = None,
    inundation: InundationGrid | None = None,
    images: bool | None = None,
    size: tuple[int, int] | None = None,
    animation: bool | None = None,
) -> dict[str, Any]:
    """Write `/inundation/` and `/scores/` into `h5_path`, then `result.xdmf`, the GeoJSON
    (and a GeoTIFF when the grid has a CRS) of the inundated area, and the PNG images under
    `out_dir/images/`. Returns {"files": {name: Path}, "report": {...}} where "report" is
    JSON-ready: scores, image names, file names. `images` defaults to scene.outputs.images,
    `animation` (frames.gif) to scene.outputs.animation when the schema has it, else off."""
    h5_path = Path(h5_path)
    out_dir = Path(out_dir)
    files: dict[str, Path] = {}
    report: dict[str, Any] = {}
    if inundation is not None:
        inundation.write(h5_path)
        files["inundation.geojson"] = inundation.write_geojson(out_dir / "inundation.geojson")
        if inundation.crs is not None:
            files["inundation.tif"] = inundation.export_geotiff(out_dir / "inundation.tif")
        report["inundation"] = {
            "spacing_m": inundation.spacing,
            "shape": [inundation.ny, inundation.nx],
            "thresholds_m": [float(t) for t in inundation.thresholds],
            "wet_cells": int(inundation.wet_mask().sum()),
            "wet_area_m2": float(inundation.wet_mask().sum() * inundation.spacing**2),
            "max_depth_m": float(inundation.max_depth.max(initial=0.0)),
            "max_speed_m_s": float(inundation.max_speed.max(initial=0.0)),
        }
        observed = _observed(scene)
        if observed:
            scores = score_run(inundation, **observed)
            write_scores(h5_path, scores)
            report["scores"] = scores
    files["result.xdmf"] = write_xdmf(h5_path, out_dir / "result.xdmf")
    outputs = getattr(scene, "outputs", None)
    if images is None:
        images = bool(getattr(outputs, "images", True))
    if animation is None:
        animation = bool(getattr(outputs, "animation", False))
    if images:
        if size is None:
            size = tuple(getattr(outputs, "image_size", None) or (1280, 720))
        try:
            pngs = render_images(h5_path, out_dir / "images", size=size, animation=animation)
        except Exception as exc:  # noqa: BLE001 - pictures must not fail a finished run
            log.warning("rendering images failed: %s", exc)
            report["images_error"] = f"{type(exc).__name__}: {exc}"
            pngs = []
        for p in pngs:
            files[f"images/{p.name}"] = p
        report["images"] = [p.name for p in pngs]
    report["files"] = sorted(files)
    with h5py.File(h5_path, "r") as f:
        report["frames"] = len(f.get("frames", {}))
    return {"files": files, "report": report}
