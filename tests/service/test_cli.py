"""`runup serve` (API + embedded worker + SQLite + the demo terrain) driven by `runup submit`
and `runup status`, as the README tells a newcomer."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from tests.service.harness import (
    REPO,
    Api,
    Process,
    child_pids,
    free_port,
    pid_alive,
    runup_env,
    wait_for,
)
from tests.worker.fixtures import tiny_scene


class Serve(Api):
    def __init__(self, env: dict, log: Path, data_dir: Path) -> None:
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        Process.__init__(self, [sys.executable, "-m", "service", "serve", "--workers", "1",
                                "--port", str(self.port), "--data-dir", str(data_dir)], env, log)
        self.wait_healthy(timeout=60)


def _cli(env: dict, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "service", *args], cwd=REPO, env=env,
                          capture_output=True, text=True, timeout=120)


@pytest.mark.usefixtures("engine_ready")
def test_serve_submit_status(tmp_path: Path) -> None:
    data = tmp_path / "data"
    env = runup_env(data)
    serve = Serve(env, tmp_path / "serve.log", data)
    try:
        scene_file = tmp_path / "scene.json"
        scene_file.write_text(json.dumps(tiny_scene(name="from-cli")))
        done = _cli(env, "submit", str(scene_file), "--url", serve.url, "--wait")
        assert done.returncode == 0, done.stderr + serve.log()
        job = json.loads(done.stdout.split("\n", 1)[1])
        assert job["state"] == "succeeded"
        status = _cli(env, "status", "--url", serve.url)
        assert job["id"] in status.stdout and "succeeded" in status.stdout
        demo = data / "demo-scene.json"
        if demo.exists():  # the demo terrain is preloaded when the engine provides it
            scene = json.loads(demo.read_text())
            with serve.client() as c:
                assert c.get(f"/v1/terrains/{scene['terrain']['stl']}").status_code == 200
                assert c.post("/v1/estimates", json=scene).status_code == 200
        bad = _cli(env, "submit", str(tmp_path / "missing.json"), "--url", serve.url)
        assert bad.returncode != 0 and "Traceback" not in bad.stderr
        workers = child_pids(serve.pid, "-m worker")  # the embedded worker processes
        assert len(workers) == 1
    finally:
        serve.proc.send_signal(signal.SIGINT)
        serve.proc.wait(30)
    wait_for(lambda: not any(pid_alive(p) for p in workers), timeout=10,
             what="the embedded workers to exit")
