"""API settings (RUNUP_* environment variables); the worker's settings plus the API's own."""

from __future__ import annotations

import json
from functools import lru_cache
from typing import Annotated

from pydantic import Field, field_validator
from pydantic_settings import NoDecode

from worker.settings import WorkerSettings


class Settings(WorkerSettings):
    upload_max_bytes: int = Field(default=200 * 1024 * 1024, gt=0, description="Terrain upload")
    max_triangles: int = Field(default=5_000_000, gt=0, description="Terrain STL triangles")
    max_scene_bytes: int = Field(default=1024 * 1024, gt=0, description="Scene JSON body")
    api_keys: Annotated[list[str], NoDecode] = Field(
        default_factory=list,
        description="Comma-separated (or JSON list). Empty: no authentication.",
    )
    embedded_workers: int = Field(default=1, ge=0, description="Worker processes `serve` starts")
    host: str = "127.0.0.1"
    port: int = 8000

    @field_validator("api_keys", mode="before")
    @classmethod
    def _split_keys(cls, v: object) -> object:
        if isinstance(v, str):
            v = v.strip()
            if v.startswith("["):
                return json.loads(v)
            return [k.strip() for k in v.split(",") if k.strip()]
        return v


@lru_cache
def get_settings() -> Settings:
    return Settings()
