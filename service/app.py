"""The FastAPI application factory.

    uvicorn --factory service.app:create_app      (settings from RUNUP_* variables)

app.state holds `settings` (service.settings.Settings), `store` (worker.store.JobStore) and
`demo_scene` (the preloaded demo's scene with terrain ids, or None), for routers such as
service.pages.
"""

from __future__ import annotations

import logging
import time
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from fastapi import FastAPI
from fastapi.responses import RedirectResponse

import engine
from service import problems
from service.auth import ApiKeyMiddleware
from service.demo import load_demo_scene
from service.routes import jobs, results, system, terrains
from service.settings import Settings
from worker.store import JobStore

log = logging.getLogger("runup.api")


def create_app(settings: Settings | None = None) -> FastAPI:
    settings = settings or Settings()

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        settings.data_dir.mkdir(parents=True, exist_ok=True)
        settings.jobs_dir.mkdir(parents=True, exist_ok=True)
        settings.terrains_dir.mkdir(parents=True, exist_ok=True)
        app.state.store = JobStore.from_url(settings.resolved_database_url)
        app.state.demo_scene = load_demo_scene(settings)  # written by `runup serve`
        try:
            yield
        finally:
            app.state.store.dispose()

    app = FastAPI(
        title="Runup",
        version=engine.__version__,
        description="Tsunami run-up simulations: upload a terrain, submit a scene, follow the "
        "job, download images and HDF5 results. Errors are RFC 9457 problem+json.",
        lifespan=lifespan,
    )
    app.state.settings = settings
    app.state.started = time.time()
    problems.install(app)
    app.add_middleware(ApiKeyMiddleware, keys=settings.api_keys)
    for module in (jobs, results, terrains, system):
        app.include_router(module.router)
    _include_pages(app)
    return app


def _include_pages(app: FastAPI) -> None:
    """The HTML pages live in service.pages (written separately); the API works without."""
    try:
        from service.pages import router as pages_router
    except ImportError as exc:
        log.info("HTML pages not available (%s); serving the API only", exc)

        @app.get("/", include_in_schema=False)
        def _root() -> RedirectResponse:
            return RedirectResponse("/docs")

        return
    app.include_router(pages_router)
