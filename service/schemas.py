"""Response bodies of the API (they document the OpenAPI schema) and row -> resource."""

from __future__ import annotations

import json
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, Field

from worker import jobdirs
from worker.schema import SUCCEEDED

JobState = Literal["queued", "running", "succeeded", "failed", "cancelled"]


class JobLinks(BaseModel):
    self: str
    events: str
    cancel: str
    result: str | None = None
    report: str | None = None
    images: list[str] = Field(default_factory=list)


class Job(BaseModel):
    id: str
    name: str
    state: JobState
    progress: float = Field(description="Simulated time reached / duration, 0..1")
    sim_time: float
    duration: float
    step: int
    eta_s: float | None = Field(description="Predicted wall seconds to finish")
    attempt: int
    max_attempts: int
    cancel_requested: bool
    error: str | None
    created_at: str
    updated_at: str
    started_at: str | None
    finished_at: str | None
    links: JobLinks
    scene: dict[str, Any] | None = Field(default=None, description="Only on GET /v1/jobs/{id}")


class JobPage(BaseModel):
    items: list[Job]
    total: int
    limit: int
    offset: int
    next: str | None


class Terrain(BaseModel):
    id: str
    filename: str
    size_bytes: int
    created_at: str
    bounds: Any = None
    triangles: int | None = None
    checks: Any = None
    info: dict[str, Any] = Field(default_factory=dict, description="The terrain code's report")


class ErrorBand(BaseModel):
    """The accuracy ladder's error at the scene's resolution (docs/accuracy.md)."""

    case: str = Field(description="the measured case it comes from, e.g. dam_break_2d")
    reference: str | None = None
    metric: str = Field(description="e.g. front_rms (Martin & Moyce surge front, RMS of x/a)")
    resolution_label: str = Field(description="what `resolution` counts, e.g. 'a / dx'")
    resolution: float
    value: float | None = Field(description="log-log interpolated between the ladder's rungs")
    low: float | None
    high: float | None
    extrapolated: bool = Field(description="the resolution lies outside the measured rungs")


class EstimateOut(BaseModel):
    particles: int
    memory_bytes: int
    steps: int
    wall_seconds: float
    within_limits: bool
    limits: dict[str, float]
    active_particles: int = Field(0, description="fluid + walls in a step, mean over the run")
    flowing: bool = False
    flow_speed: float = Field(0.0, description="u_max used for the step count (m/s)")
    error_band: ErrorBand | None = None
    unmeasured_effects: list[str] = Field(
        default_factory=list, description="enabled effects the cost model has no term for")
    cost_model: str = ""


def iso(t: float | None) -> str | None:
    if t is None:
        return None
    return datetime.fromtimestamp(t, UTC).isoformat(timespec="milliseconds").replace(
        "+00:00", "Z")


def job_view(row: dict[str, Any], jobs_dir: Path, *, with_scene: bool = False) -> Job:
    jid = row["id"]
    base = f"/v1/jobs/{jid}"
    links = JobLinks(self=base, events=f"{base}/events", cancel=f"{base}/cancel")
    if row["state"] == SUCCEEDED:
        res = jobdirs.result_dir(jobs_dir, jid)
        links.result = f"{base}/result.h5"
        links.report = f"{base}/report"
        if with_scene and (res / "images").is_dir():
            links.images = sorted(f"{base}/images/{p.name}" for p in (res / "images").glob("*.png"))
    duration = row["duration"] or 0.0
    progress = min(1.0, row["sim_time"] / duration) if duration > 0 else 0.0
    return Job(
        id=jid,
        name=row["name"],
        state=row["state"],
        progress=1.0 if row["state"] == SUCCEEDED else progress,
        sim_time=row["sim_time"],
        duration=duration,
        step=row["step"],
        eta_s=row["eta_s"],
        attempt=row["attempt"],
        max_attempts=row["max_attempts"],
        cancel_requested=bool(row["cancel_requested"]),
        error=row["error"],
        created_at=iso(row["created_at"]),
        updated_at=iso(row["updated_at"]),
        started_at=iso(row["started_at"]),
        finished_at=iso(row["finished_at"]),
        links=links,
        scene=_public_scene(json.loads(row["scene"]), jobs_dir.parent / "terrains")
        if with_scene else None,
    )


def _public_scene(scene: dict[str, Any], terrains_dir: Path) -> dict[str, Any]:
    """The scene as submitted: stored terrain paths back to the terrain ids they came from."""
    root = terrains_dir.resolve()
    refs = [scene["terrain"]] if scene.get("terrain") else []
    refs += scene.get("structures") or []
    for ref in refs:
        path = Path(ref.get("stl", ""))
        if path.parent == root and path.suffix == ".stl":
            ref["stl"] = path.stem
    return scene


def terrain_view(row: dict[str, Any]) -> Terrain:
    info = json.loads(row["info"]) if isinstance(row["info"], str) else row["info"]
    return Terrain(
        id=row["id"],
        filename=row["filename"],
        size_bytes=row["size_bytes"],
        created_at=iso(row["created_at"]),
        bounds=info.get("bounds"),
        triangles=info.get("triangles", info.get("n_triangles")),
        checks=info.get("checks"),
        info=info,
    )
