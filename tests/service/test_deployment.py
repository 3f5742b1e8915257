"""The compose deployment is valid and scalable; the image's build inputs exist."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest
import yaml

from engine.scene import load_scene
from service.settings import Settings

DOCKER = Path(__file__).resolve().parents[2] / "docker"


@pytest.fixture(scope="module")
def compose() -> dict:
    exe = shutil.which("docker-compose")
    if exe is None:
        pytest.skip("docker-compose is not installed")
    out = subprocess.run([exe, "-f", str(DOCKER / "compose.yml"), "config"], check=True,
                         capture_output=True, text=True, timeout=60)
    return yaml.safe_load(out.stdout)


def test_compose_topology(compose: dict) -> None:
    services = compose["services"]
    assert set(services) == {"api", "worker", "postgres"}
    worker, api = services["worker"], services["api"]
    # `--scale worker=N` needs no fixed name and no host port on the worker.
    assert "container_name" not in worker and "ports" not in worker
    assert "stop_grace_period" in worker and worker["stop_signal"] == "SIGTERM"
    for s in services.values():
        assert "healthcheck" in s
    mounts = [{v.split(":")[0] if isinstance(v, str) else v["source"] for v in s["volumes"]}
              for s in (api, worker)]
    assert mounts[0] & mounts[1], "api and workers must share the results volume"
    assert api["depends_on"]["postgres"]["condition"] == "service_healthy"
    assert api["environment"]["RUNUP_DATABASE_URL"].startswith("postgresql+psycopg://")
    assert worker["command"][:2] == ["runup", "worker"]


def test_compose_settings_exist(compose: dict) -> None:
    known = {f"RUNUP_{name.upper()}" for name in Settings.model_fields}
    for name in ("api", "worker"):
        for var in compose["services"][name]["environment"]:
            if var.startswith("RUNUP_"):
                assert var in known, f"{name}: {var} is not a setting"


def test_dockerfile_inputs() -> None:
    text = (DOCKER / "Dockerfile").read_text()
    for src in re.findall(r"^COPY (\S+)", text, flags=re.M):
        if "*" not in src:
            assert (DOCKER.parent / src).exists(), src
    for pkg in ("libosmesa6", "libegl1", "libgl1", "libxrender1"):
        assert pkg in text
    scene = load_scene(json.loads((DOCKER / "warmup-scene.json").read_text()))
    assert scene.dimensions == 2
