"""Fixtures shared by tests/worker and tests/service: real databases, tiny scenes.

PostgreSQL: the machine's server (RUNUP_TEST_PG_URL, default postgres@127.0.0.1:5432/test);
each test run gets a schema of its own, dropped at the end. Tests marked `postgres` skip if
the server does not answer (CI has it running).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import uuid
from collections.abc import Iterator
from pathlib import Path

import pytest

PG_URL = os.environ.get("RUNUP_TEST_PG_URL", "postgresql+psycopg://postgres@127.0.0.1:5432/test")

TINY_SCENE: dict = {
    "version": 1,
    "dimensions": 2,
    "domain": {"min": [0, 0], "max": [0.1, 0.1]},
    "fluid": {"boxes": [{"min": [0, 0], "max": [0.05, 0.05]}]},
    "dx": 0.005,
    "duration": 0.05,
    "alpha": 0.1,
    "outputs": {"frames": [0, 0.05], "images": False},
}


def tiny_scene(**changes: object) -> dict:
    scene = json.loads(json.dumps(TINY_SCENE))
    scene.update(changes)
    return scene


def still_water(**changes: object) -> dict:
    """A tank of water at rest, for tests that need a job to run a while: with some viscosity
    it stays stable (3 simulated s: ~960 steps, about 2 s of wall time here)."""
    scene = tiny_scene(fluid={"boxes": [{"min": [0, 0], "max": [0.1, 0.05]}]},
                       effects={"viscosity": {"nu": 1e-3}},
                       outputs={"frames": [], "images": False})
    scene.update(changes)
    return scene


def _pg_dsn(url: str) -> str:
    return url.replace("postgresql+psycopg://", "postgresql://", 1)


def pg_available() -> bool:
    try:
        import psycopg

        with psycopg.connect(_pg_dsn(PG_URL), connect_timeout=3):
            return True
    except Exception:  # noqa: BLE001
        return False


def make_pg_schema() -> tuple[str, str]:
    """Create a uniquely named schema; returns (schema, SQLAlchemy URL that uses it)."""
    import psycopg

    schema = f"runup_test_{uuid.uuid4().hex[:12]}"
    with psycopg.connect(_pg_dsn(PG_URL), autocommit=True) as conn:
        conn.execute(f'CREATE SCHEMA "{schema}"')
    sep = "&" if "?" in PG_URL else "?"
    return schema, f"{PG_URL}{sep}options=-csearch_path%3D{schema}"


def drop_pg_schema(schema: str) -> None:
    import psycopg

    with psycopg.connect(_pg_dsn(PG_URL), autocommit=True) as conn:
        conn.execute(f'DROP SCHEMA IF EXISTS "{schema}" CASCADE')


@pytest.fixture
def pg_url() -> Iterator[str]:
    if not pg_available():
        pytest.skip("PostgreSQL not reachable at " + PG_URL)
    schema, url = make_pg_schema()
    try:
        yield url
    finally:
        drop_pg_schema(schema)


@pytest.fixture(params=["sqlite", pytest.param("postgres", marks=pytest.mark.postgres)])
def db_url(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[str]:
    if request.param == "sqlite":
        yield f"sqlite:///{tmp_path / 'runup.db'}"
        return
    if not pg_available():
        pytest.skip("PostgreSQL not reachable at " + PG_URL)
    schema, url = make_pg_schema()
    try:
        yield url
    finally:
        drop_pg_schema(schema)


def _run_cli_scene(scene: dict, out: Path, timeout: float = 300) -> subprocess.CompletedProcess:
    """`python -m service run SCENE --out DIR` in a fresh process (as a user would)."""
    repo = Path(__file__).resolve().parents[2]
    path = out.parent / f"{out.name}.json"
    path.write_text(json.dumps(scene))
    env = {k: v for k, v in os.environ.items() if not k.startswith("RUNUP_")}
    env["PYTHONPATH"] = str(repo)
    return subprocess.run([sys.executable, "-m", "service", "run", str(path), "--out", str(out)],
                          cwd=repo, env=env, capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="session")
def engine_ready(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Run the tiny scene once through `runup run`: proves the engine works and fills the
    Numba cache, so that the worker tests' solver processes do not all compile at once."""
    out = tmp_path_factory.mktemp("warm") / "tiny"
    proc = _run_cli_scene(TINY_SCENE, out)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-4000:]
    assert (out / "result.h5").is_file()
    assert not list(out.glob("checkpoint*")), "a finished run leaves no checkpoint files"
    return out
