"""Estimates, health and metrics."""

from __future__ import annotations

import time

from fastapi import APIRouter, Request
from fastapi.responses import JSONResponse, PlainTextResponse

from engine.errors import SceneError, TerrainError
from engine.scene import Scene
from service.auth import Owner
from service.deps import AppSettings, Store
from service.estimates import estimate
from service.problems import PROBLEM_RESPONSES
from service.scenes import resolve_terrains, scene_problem
from service.schemas import EstimateOut
from worker.schema import STATES

router = APIRouter(tags=["system"], responses=PROBLEM_RESPONSES)


@router.post("/v1/estimates", response_model=EstimateOut)
def post_estimate(scene: Scene, store: Store, settings: AppSettings, owner: Owner) -> EstimateOut:
    """Particles, memory, steps, the cost model's wall time and the expected error band
    (docs/accuracy.md) for a scene, without queueing it."""
    resolved = resolve_terrains(scene, store, owner)
    try:
        est = estimate(resolved)
    except SceneError as exc:
        raise scene_problem(exc.field, exc.message) from None
    except TerrainError as exc:
        raise scene_problem("terrain.stl", str(exc)) from None
    within = est.particles <= settings.max_particles and scene.duration <= settings.max_duration
    return EstimateOut(
        particles=est.particles, memory_bytes=est.memory_bytes, steps=est.steps,
        wall_seconds=est.wall_seconds, within_limits=within,
        limits={"max_particles": settings.max_particles, "max_duration": settings.max_duration,
                "wall_time_limit": settings.wall_time_limit},
        active_particles=est.active_particles, flowing=est.flowing, flow_speed=est.flow_speed,
        error_band=est.error_band, unmeasured_effects=est.unmeasured_effects,
        cost_model=est.cost_model,
    )


@router.get("/healthz", responses={503: {"description": "The database does not answer"}})
def healthz(store: Store) -> JSONResponse:
    """Liveness and database reachability; never needs an API key."""
    try:
        store.ping()
    except Exception:  # noqa: BLE001 - any database failure means unhealthy
        return JSONResponse({"status": "unhealthy", "database": "unreachable"}, status_code=503)
    return JSONResponse({"status": "ok", "database": "ok"})


@router.get("/metrics", response_class=PlainTextResponse)
def metrics(request: Request, store: Store, _owner: Owner) -> PlainTextResponse:
    """Prometheus text format: jobs by state, busy worker slots, uptime."""
    counts = store.count_by_state()
    lines = ["# HELP runup_jobs Jobs by state.", "# TYPE runup_jobs gauge"]
    lines += [f'runup_jobs{{state="{s}"}} {counts.get(s, 0)}' for s in STATES]
    lines += ["# HELP runup_busy_worker_slots Worker slots holding a live lease.",
              "# TYPE runup_busy_worker_slots gauge",
              f"runup_busy_worker_slots {store.active_workers()}",
              "# HELP runup_api_uptime_seconds Seconds since this API process started.",
              "# TYPE runup_api_uptime_seconds gauge",
              f"runup_api_uptime_seconds {time.time() - request.app.state.started:.1f}"]
    return PlainTextResponse("\n".join(lines) + "\n",
                             media_type="text/plain; version=0.0.4")
