"""A finished job's files: result.h5 (Range and ETag), PNG images, the JSON report."""

from __future__ import annotations

import json
import os
import re
from pathlib import Path
from typing import Any

from fastapi import APIRouter, Request, Response
from fastapi.responses import FileResponse

from service.auth import Owner
from service.deps import AppSettings, Store
from service.problems import PROBLEM_RESPONSES, Problem
from worker import jobdirs
from worker.schema import SUCCEEDED

router = APIRouter(prefix="/v1/jobs/{job_id}", tags=["results"], responses=PROBLEM_RESPONSES)

IMAGE_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,200}$")


def _result_dir(job_id: str, store: Store, settings: AppSettings, owner: str) -> Path:
    row = store.get_job(job_id, owner)
    if row is None:
        raise Problem(404, f"no job with the id {job_id!r}", slug="not-found")
    if row["state"] != SUCCEEDED:
        raise Problem(409, f"the job has no results: it is {row['state']}", slug="no-result",
                      state=row["state"])
    return jobdirs.result_dir(settings.jobs_dir, job_id)


def _file(request: Request, path: Path, media_type: str, filename: str | None = None,
          ) -> Response:
    if not path.is_file():
        raise Problem(404, f"the job has no {path.name}", slug="not-found")
    # With stat_result given, FileResponse sets ETag and Last-Modified now, not when sent.
    resp = FileResponse(path, media_type=media_type, filename=filename,
                        stat_result=os.stat(path))
    # FileResponse sets the ETag and serves Range requests; a matching If-None-Match is ours.
    inm = request.headers.get("if-none-match")
    if inm and resp.headers.get("etag") in [t.strip() for t in inm.split(",")]:
        return Response(status_code=304, headers={"etag": resp.headers["etag"]})
    return resp


@router.get("/result.h5", response_class=FileResponse,
            responses={200: {"content": {"application/x-hdf5": {}}}, 206: {}, 304: {}})
def result_h5(job_id: str, request: Request, store: Store, settings: AppSettings,
              owner: Owner) -> Response:
    """The full result (HDF5). Supports Range (resume a download) and If-None-Match."""
    d = _result_dir(job_id, store, settings, owner)
    return _file(request, d / "result.h5", "application/x-hdf5", f"{job_id}.h5")


@router.get("/images/{name}.png", response_class=FileResponse,
            responses={200: {"content": {"image/png": {}}}})
def image(job_id: str, name: str, request: Request, store: Store, settings: AppSettings,
          owner: Owner) -> Response:
    if not IMAGE_NAME.match(name):
        raise Problem(404, "no such image", slug="not-found")
    d = _result_dir(job_id, store, settings, owner)
    return _file(request, d / "images" / f"{name}.png", "image/png")


@router.get("/report")
def report(job_id: str, store: Store, settings: AppSettings, owner: Owner) -> dict[str, Any]:
    """The run's JSON report: effects, particles, steps, wall time by phase, diagnostics."""
    d = _result_dir(job_id, store, settings, owner)
    path = d / "report.json"
    if not path.is_file():
        raise Problem(404, "the job has no report", slug="not-found")
    return json.loads(path.read_text())
