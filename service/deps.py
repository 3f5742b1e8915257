"""Per-request access to the app's store and settings (set up by service.app.create_app)."""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Request

from service.settings import Settings
from worker.store import JobStore


def get_store(request: Request) -> JobStore:
    return request.app.state.store


def get_app_settings(request: Request) -> Settings:
    return request.app.state.settings


Store = Annotated[JobStore, Depends(get_store)]
AppSettings = Annotated[Settings, Depends(get_app_settings)]
