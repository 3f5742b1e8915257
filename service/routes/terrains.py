"""Terrains: upload an STL (streamed, size-limited, validated before it is kept), read it."""

from __future__ import annotations

import os
from pathlib import Path

from fastapi import APIRouter, Request, Response
from fastapi.concurrency import run_in_threadpool

from engine.errors import TerrainError
from service.auth import Owner
from service.deps import AppSettings, Store
from service.problems import PROBLEM_RESPONSES, Problem
from service.schemas import Terrain, terrain_view
from service.terrain_check import NotAnStl, inspect_terrain
from service.uploads import receive_file
from worker.store import new_id

router = APIRouter(prefix="/v1/terrains", tags=["terrains"], responses=PROBLEM_RESPONSES)

_UPLOAD_BODY = {
    "requestBody": {
        "required": True,
        "content": {
            "multipart/form-data": {
                "schema": {
                    "type": "object",
                    "required": ["file"],
                    "properties": {"file": {"type": "string", "format": "binary"}},
                }
            },
            "application/octet-stream": {"schema": {"type": "string", "format": "binary"}},
        },
    }
}


@router.post("", status_code=201, response_model=Terrain, openapi_extra=_UPLOAD_BODY,
             responses={413: {"description": "Too large"}, 415: {"description": "Not an STL"},
                        422: {"description": "A broken STL"}})
async def upload_terrain(request: Request, response: Response, store: Store,
                         settings: AppSettings, owner: Owner) -> Terrain:
    """Upload an STL terrain (multipart field `file`, or a raw body). Use the returned id as
    the scene's `terrain.stl`."""
    tmp_dir = settings.terrains_dir / ".incoming"
    upload = await receive_file(request, tmp_dir, settings.upload_max_bytes)
    terrain_id = new_id()
    final: Path = settings.terrains_dir / f"{terrain_id}.stl"
    try:
        try:
            info = await run_in_threadpool(inspect_terrain, upload.path, settings.max_triangles)
        except NotAnStl as exc:
            raise Problem(415, str(exc), slug="not-an-stl") from None
        except TerrainError as exc:
            raise Problem(422, str(exc), slug="invalid-terrain", field="file") from None
        os.replace(upload.path, final)
        row = await run_in_threadpool(
            lambda: store.add_terrain(terrain_id, owner=owner, filename=upload.filename,
                                      path=str(final.resolve()), size_bytes=upload.size,
                                      info=info))
    except BaseException:
        upload.path.unlink(missing_ok=True)
        final.unlink(missing_ok=True)
        raise
    response.headers["Location"] = f"/v1/terrains/{terrain_id}"
    return terrain_view(row)


@router.get("/{terrain_id}", response_model=Terrain)
def get_terrain(terrain_id: str, store: Store, owner: Owner) -> Terrain:
    row = store.get_terrain(terrain_id, owner)
    if row is None:
        raise Problem(404, f"no terrain with the id {terrain_id!r}", slug="not-found")
    return terrain_view(row)
