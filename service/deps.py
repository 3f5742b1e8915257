"""Per-request access to the app's store and settings (set up by service.app.create_app).

Async on purpose: FastAPI runs a sync dependency in the thread pool, one hop per dependency
per request, which dominated request cost under load.
"""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Request

from service.settings import Settings
from worker.store import JobStore


async def get_store(request: Request) -> JobStore:
    return request.app.state.store


async def get_app_settings(request: Request) -> Settings:
    return request.app.state.settings


Store = Annotated[JobStore, Depends(get_store)]
AppSettings = Annotated[Settings, Depends(get_app_settings)]
