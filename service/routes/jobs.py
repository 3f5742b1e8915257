"""Jobs: submit, list, read, cancel, follow progress (server-sent events)."""

from __future__ import annotations

import asyncio
import hashlib
import json
from typing import Annotated

from fastapi import APIRouter, Header, Query, Request, Response
from fastapi.concurrency import run_in_threadpool
from sse_starlette import EventSourceResponse

from engine.scene import Scene
from service.auth import Owner
from service.deps import AppSettings, Store
from service.problems import PROBLEM_RESPONSES, Problem
from service.scenes import prepare
from service.schemas import Job, JobPage, JobState, job_view
from worker.store import IdempotencyConflict, is_final

router = APIRouter(prefix="/v1/jobs", tags=["jobs"], responses=PROBLEM_RESPONSES)

EVENTS_POLL = 0.5  # seconds between looks at the job while streaming its events


def not_found(job_id: str) -> Problem:
    return Problem(404, f"no job with the id {job_id!r}", slug="not-found")


@router.post("", status_code=202, response_model=Job,
             responses={202: {"headers": {"Location": {"schema": {"type": "string"}}}}})
def submit_job(
    scene: Scene,
    request: Request,
    response: Response,
    store: Store,
    settings: AppSettings,
    owner: Owner,
    idempotency_key: Annotated[str | None, Header(max_length=200)] = None,
) -> Job:
    """Queue a scene. Replaying the same Idempotency-Key and body returns the first job."""
    length = request.headers.get("content-length", "")
    if length.isdigit() and int(length) > settings.max_scene_bytes:
        raise Problem(413, f"the scene exceeds {settings.max_scene_bytes} bytes", slug="too-large")
    resolved = prepare(scene, store, owner, settings)
    body_hash = hashlib.sha256(scene.model_dump_json().encode()).hexdigest()
    try:
        created = store.create_job(
            resolved.model_dump_json(),
            name=scene.name,
            duration=scene.duration,
            owner=owner,
            max_attempts=settings.max_attempts,
            idempotency_key=idempotency_key,
            request_hash=body_hash,
        )
    except IdempotencyConflict as exc:
        raise Problem(422, "this Idempotency-Key was used with a different scene",
                      slug="idempotency-key-reused", job=str(exc)) from None
    response.headers["Location"] = f"/v1/jobs/{created.job['id']}"
    if not created.created:
        response.headers["Idempotent-Replayed"] = "true"
    return job_view(created.job, settings.jobs_dir)


@router.get("", response_model=JobPage)
def list_jobs(
    store: Store,
    settings: AppSettings,
    owner: Owner,
    limit: Annotated[int, Query(ge=1, le=200)] = 50,
    offset: Annotated[int, Query(ge=0, le=10**9)] = 0,
    state: JobState | None = None,
) -> JobPage:
    """Newest first."""
    rows, total = store.list_jobs(owner=owner, state=state, limit=limit, offset=offset)
    nxt = None
    if offset + len(rows) < total:
        nxt = f"/v1/jobs?limit={limit}&offset={offset + limit}"
        if state:
            nxt += f"&state={state}"
    return JobPage(items=[job_view(r, settings.jobs_dir) for r in rows], total=total,
                   limit=limit, offset=offset, next=nxt)


@router.get("/{job_id}", response_model=Job)
def get_job(job_id: str, store: Store, settings: AppSettings, owner: Owner) -> Job:
    row = store.get_job(job_id, owner)
    if row is None:
        raise not_found(job_id)
    return job_view(row, settings.jobs_dir, with_scene=True)


@router.post("/{job_id}/cancel", response_model=Job, status_code=202,
             responses={409: {"description": "The job already finished"}})
def cancel_job(job_id: str, store: Store, settings: AppSettings, owner: Owner) -> Job:
    """A queued job is cancelled at once; a running one within seconds (its worker stops
    the solver). 409 if the job already finished."""
    row = store.get_job(job_id, owner)
    if row is None:
        raise not_found(job_id)
    if is_final(row["state"]):
        raise Problem(409, f"the job already finished ({row['state']})", slug="job-finished",
                      state=row["state"])
    state = store.request_cancel(job_id)
    row = store.get_job(job_id, owner)
    if state is None or row is None:
        raise not_found(job_id)
    return job_view(row, settings.jobs_dir)


@router.get("/{job_id}/events", response_class=EventSourceResponse,
            responses={200: {"content": {"text/event-stream": {}}}})
async def job_events(job_id: str, request: Request, store: Store, settings: AppSettings,
                     owner: Owner) -> EventSourceResponse:
    """Server-sent events: `progress` (the job, whenever it changes), then one `end`."""
    row = await run_in_threadpool(store.get_job, job_id, owner)
    if row is None:
        raise not_found(job_id)

    async def stream():  # noqa: ANN202 - an async generator of SSE dicts
        last = None
        n = 0
        current = row
        while True:
            view = job_view(current, settings.jobs_dir)
            snapshot = (view.state, view.sim_time, view.step, view.eta_s, view.attempt)
            if snapshot != last:
                last = snapshot
                n += 1
                yield {"event": "progress", "id": str(n), "data": view.model_dump_json()}
            if is_final(view.state):
                yield {"event": "end", "data": json.dumps({"state": view.state,
                                                           "error": view.error})}
                return
            await asyncio.sleep(EVENTS_POLL)
            if await request.is_disconnected():
                return
            current = await run_in_threadpool(store.get_job, job_id, owner)
            if current is None:
                return

    return EventSourceResponse(stream(), ping=15)
