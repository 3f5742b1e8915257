from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.service.harness import Api, runup_env
from tests.worker.fixtures import db_url, engine_ready, pg_url  # noqa: F401 - pytest fixtures


@pytest.fixture
def data_dir(tmp_path: Path) -> Path:
    d = tmp_path / "data"
    d.mkdir()
    return d


@pytest.fixture
def api(data_dir: Path, tmp_path: Path) -> Iterator[Api]:
    """An API server on SQLite, no workers, small limits for the bad-input tests."""
    env = runup_env(data_dir, upload_max_bytes=200_000, max_particles=100_000)
    server = Api(env, tmp_path / "api.log")
    try:
        yield server
    finally:
        server.stop()
