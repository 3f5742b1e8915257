"""Cancel over HTTP: a running job's solver is stopped within 5 s; a finished job gives 409."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from tests.service.harness import Api, Worker, pid_alive, runup_env, solver_pids, wait_for
from tests.worker.fixtures import still_water, tiny_scene


@pytest.mark.usefixtures("engine_ready")
def test_cancel_running_job_stops_solver(tmp_path: Path) -> None:
    data = tmp_path / "data"
    env = runup_env(data, lease_seconds=10, poll_seconds=0.2)
    api = Api(env, tmp_path / "api.log")
    worker = Worker(env, tmp_path / "worker.log")
    try:
        with api.client() as c:
            long_scene = still_water(name="long", duration=100.0)
            job = c.post("/v1/jobs", json=long_scene).json()
            url = f"/v1/jobs/{job['id']}"
            wait_for(lambda: c.get(url).json()["step"] > 0, timeout=60, period=0.1,
                     what="the solver to make progress")
            running = wait_for(lambda: (j := c.get(url).json())["eta_s"] is not None and j,
                               timeout=10, period=0.1, what="an ETA")
            assert running["state"] == "running" and 0 < running["progress"] < 1
            assert running["attempt"] == 1 and running["eta_s"] > 0
            solvers = solver_pids(worker.pid)
            assert solvers
            t0 = time.monotonic()
            r = c.post(url + "/cancel")
            assert r.status_code == 202 and r.json()["cancel_requested"]
            wait_for(lambda: c.get(url).json()["state"] == "cancelled", timeout=5, period=0.05,
                     what="the job to be cancelled")
            wait_for(lambda: not any(pid_alive(p) for p in solvers),
                     timeout=max(0.1, 5 - (time.monotonic() - t0)), period=0.05,
                     what="the solver process to end")
            assert time.monotonic() - t0 < 5.0
            body = c.post(url + "/cancel").json()
            assert body["status"] == 409 and body["state"] == "cancelled"
            assert c.get(url + "/result.h5").status_code == 409
            # The worker carries on with the next job.
            nxt = c.post("/v1/jobs", json=tiny_scene(name="after")).json()
            wait_for(lambda: c.get(f"/v1/jobs/{nxt['id']}").json()["state"] == "succeeded",
                     timeout=60, period=0.2, what="the next job")
            assert worker.alive()
    finally:
        worker.stop()
        api.stop()
