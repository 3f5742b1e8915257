"""Real worker processes on a real database: many jobs, each run exactly once; a worker
SIGKILLed mid-job loses it to another worker, which resumes from the checkpoint."""

from __future__ import annotations

import json
import re
import signal
from collections import Counter
from pathlib import Path

import h5py
import numpy as np
import pytest

from tests.service.harness import Worker, pid_alive, runup_env, solver_pids, wait_for
from tests.worker.fixtures import still_water, tiny_scene
from worker import jobdirs
from worker.schema import SUCCEEDED
from worker.store import JobStore

STARTED = re.compile(r"job (\w+) attempt (\d+) started")


def _enqueue(store: JobStore, scene: dict, n: int = 1) -> list[str]:
    text = json.dumps(scene)
    return [store.create_job(text, name=scene.get("name", "scene"),
                             duration=scene["duration"]).job["id"] for _ in range(n)]


@pytest.mark.usefixtures("engine_ready")
def test_three_workers_twenty_jobs_each_run_once(db_url: str, tmp_path: Path) -> None:
    data = tmp_path / "data"
    env = runup_env(data, db_url, lease_seconds=10, poll_seconds=0.2)
    store = JobStore.from_url(db_url)
    ids = _enqueue(store, tiny_scene(name="many", duration=0.01,
                                     outputs={"frames": [0.01], "images": False}), 20)
    workers = [Worker(env, tmp_path / f"w{i}.log") for i in range(3)]
    try:
        def all_done() -> bool:
            rows, _ = store.list_jobs(limit=100)
            return all(r["state"] in ("succeeded", "failed", "cancelled") for r in rows)

        wait_for(all_done, timeout=150, period=0.5, what="20 jobs to finish")
    finally:
        for w in workers:
            w.stop()
    rows = {r["id"]: r for r in store.list_jobs(limit=100)[0]}
    assert {r["state"] for r in rows.values()} == {SUCCEEDED}, [r["error"] for r in rows.values()]
    assert all(r["attempt"] == 1 for r in rows.values())
    # Each job was started exactly once across all workers' logs, and by some worker.
    starts = Counter()
    per_worker = Counter()
    for i, w in enumerate(workers):
        for jid, _attempt in STARTED.findall(w.log_path.read_text()):
            starts[jid] += 1
            per_worker[i] += 1
    assert starts == Counter({jid: 1 for jid in ids})
    assert len(per_worker) >= 2, per_worker  # the work was shared
    for jid in ids:
        assert (jobdirs.result_dir(data / "jobs", jid) / "result.h5").is_file()
    store.dispose()


def _frames(path: Path) -> dict[str, np.ndarray]:
    """Every dataset under the result's frames (particle fields at the frame times)."""
    out: dict[str, np.ndarray] = {}
    with h5py.File(path, "r") as h5:
        def visit(name: str, obj: object) -> None:
            if isinstance(obj, h5py.Dataset) and name.startswith("frames"):
                out[name] = obj[()]
        h5.visititems(visit)
    return out


@pytest.mark.usefixtures("engine_ready")
def test_sigkilled_worker_job_resumes_from_checkpoint(db_url: str, tmp_path: Path) -> None:
    data = tmp_path / "data"
    env = runup_env(data, db_url, lease_seconds=2, checkpoint_every=20, poll_seconds=0.2)
    store = JobStore.from_url(db_url)
    # Long enough that the kill lands mid-run: 2 s (640 steps) ran in 0.65 s once the engine
    # got faster, and the job could finish between the wait below and the kill.
    scene = still_water(name="resume", duration=10.0,
                        outputs={"frames": [0.0, 1.0, 5.0, 10.0], "images": False})
    (jid,) = _enqueue(store, scene)
    checkpoint = jobdirs.checkpoint_path(data / "jobs", jid)
    first = Worker(env, tmp_path / "first.log")
    second = reference = None
    try:
        # Let it get well past a checkpoint, then kill the worker outright.
        wait_for(lambda: checkpoint.exists() and store.get_job(jid)["step"] >= 50, timeout=90,
                 period=0.05, what="a checkpoint")
        solvers = solver_pids(first.pid)
        assert solvers, "the solver runs in a child process"
        step_at_kill = store.get_job(jid)["step"]
        first.proc.send_signal(signal.SIGKILL)
        first.proc.wait()
        # The solver dies with its worker: no orphan keeps writing the checkpoint.
        wait_for(lambda: not any(pid_alive(p) for p in solvers), timeout=3,
                 what="the orphaned solver to die")
        assert store.get_job(jid)["state"] == "running"  # until the lease expires

        second = Worker(env, tmp_path / "second.log")
        seen_steps: list[int] = []

        def retaken() -> bool:
            job = store.get_job(jid)
            if job["attempt"] == 2 and job["state"] == "running" and job["step"] > 0:
                seen_steps.append(job["step"])
            return job["state"] == SUCCEEDED

        wait_for(retaken, timeout=120, period=0.02, what="the job to succeed on retry")
        job = store.get_job(jid)
        assert job["attempt"] == 2 and job["error"] is None
        log = second.log_path.read_text()
        assert f"job {jid} attempt 2 started" in log
        # Resumed, not restarted: the first progress of attempt 2 is past the kill's checkpoint.
        if seen_steps:
            assert min(seen_steps) >= 20, seen_steps
        assert step_at_kill >= 50

        # Same result as an uninterrupted run of the same scene.
        (ref,) = _enqueue(store, scene)
        wait_for(lambda: store.get_job(ref)["state"] == SUCCEEDED, timeout=120, period=0.2,
                 what="the reference run")
        reference = ref
    finally:
        for w in (first, second):
            if w is not None and w.alive():
                w.stop()
    resumed = _frames(jobdirs.result_dir(data / "jobs", jid) / "result.h5")
    uninterrupted = _frames(jobdirs.result_dir(data / "jobs", reference) / "result.h5")
    assert resumed and resumed.keys() == uninterrupted.keys()
    for name, values in uninterrupted.items():
        np.testing.assert_array_equal(resumed[name], values, err_msg=name)
    store.dispose()



@pytest.mark.usefixtures("engine_ready")
def test_wall_time_limit_fails_the_job(tmp_path: Path) -> None:
    data = tmp_path / "data"
    db = f"sqlite:///{data / 'runup.db'}"
    env = runup_env(data, db, wall_time_limit=3, poll_seconds=0.2)
    store = JobStore.from_url(db)
    (jid,) = _enqueue(store, still_water(name="endless", duration=100.0))
    worker = Worker(env, tmp_path / "w.log")
    try:
        wait_for(lambda: store.get_job(jid)["state"] == "failed", timeout=60, period=0.2,
                 what="the wall-time limit")
        job = store.get_job(jid)
        assert "wall-time limit" in job["error"] and job["attempt"] == 1
        assert not [p for p in solver_pids(worker.pid) if pid_alive(p)]
    finally:
        worker.stop()
    store.dispose()


@pytest.mark.usefixtures("engine_ready")
def test_sigterm_puts_the_job_back_without_using_an_attempt(tmp_path: Path) -> None:
    """What `docker compose stop` or scaling down does to a worker in the middle of a job."""
    data = tmp_path / "data"
    db = f"sqlite:///{data / 'runup.db'}"
    env = runup_env(data, db, checkpoint_every=20, poll_seconds=0.2, max_attempts=1)
    store = JobStore.from_url(db)
    (jid,) = _enqueue(store, still_water(name="moved", duration=10.0))  # running at the signal
    first = Worker(env, tmp_path / "first.log")
    second = None
    try:
        checkpoint = jobdirs.checkpoint_path(data / "jobs", jid)
        wait_for(lambda: checkpoint.exists() and store.get_job(jid)["step"] >= 30, timeout=60,
                 period=0.05, what="a checkpoint")
        solvers = solver_pids(first.pid)
        first.proc.send_signal(signal.SIGTERM)
        first.proc.wait(10)
        assert not [p for p in solvers if pid_alive(p)]
        job = store.get_job(jid)
        assert job["state"] == "queued" and job["attempt"] == 0, job
        assert job["error"] == "worker shut down"
        second = Worker(env, tmp_path / "second.log")
        # A ceiling, as for the retried jobs above: 3,200 steps and a checkpoint every 20 after
        # a cold worker start took over 60 s while the shared machine ran 3-4x slow.
        wait_for(lambda: store.get_job(jid)["state"] == SUCCEEDED, timeout=120, period=0.2,
                 what="the job to finish on the other worker")
        assert store.get_job(jid)["attempt"] == 1  # max_attempts=1 was enough
    finally:
        for w in (first, second):
            if w is not None and w.alive():
                w.stop()
    store.dispose()
