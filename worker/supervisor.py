"""Run one attempt of a job: the engine in the slot's solver process, watched by this thread.

The supervisor renews the lease, stores progress and polls the job's cancel flag at each
heartbeat; it kills the solver on cancel, lease loss, wall-time limit or worker shutdown
(worker/solver.py: SIGTERM, then SIGKILL a moment later).
"""

from __future__ import annotations

import json
import logging
import os
import shutil
import threading
import time
from dataclasses import dataclass
from enum import Enum

from sqlalchemy import Engine

from worker import jobdirs
from worker.eta import PaceEta
from worker.leases import Claim, finish, heartbeat, release
from worker.schema import CANCELLED, FAILED, SUCCEEDED
from worker.settings import WorkerSettings
from worker.solver import Solver

log = logging.getLogger("runup.worker")

TICK = 0.1  # seconds between checks of the solver's pipe


class Outcome(Enum):
    SUCCEEDED = "succeeded"
    FAILED = "failed"
    CANCELLED = "cancelled"
    RELEASED = "released"  # back in the queue (shutdown or crash)
    LOST = "lost"  # the lease went to someone else; nothing written


@dataclass
class _Progress:
    sim_time: float | None = None
    step: int | None = None
    eta_s: float | None = None


def heartbeat_period(lease_seconds: float) -> float:
    # Several beats per lease, so one slow write does not lose it; at most 1 s for progress.
    return max(0.05, min(1.0, lease_seconds / 4.0))


def run_attempt(
    db: Engine, settings: WorkerSettings, claim: Claim, shutdown: threading.Event,
    solver: Solver,
) -> Outcome:
    jobs_dir = settings.jobs_dir
    out = jobdirs.attempt_dir(jobs_dir, claim.job_id, claim.attempt, claim.lease_owner)
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    solver.submit({
        "scene_json": claim.scene_json,
        "out_dir": str(out),
        "checkpoint_path": str(jobdirs.checkpoint_path(jobs_dir, claim.job_id)),
        "checkpoint_every": settings.checkpoint_every,
        "max_particles": settings.max_particles,
    })
    started = time.monotonic()
    period = heartbeat_period(settings.lease_seconds)
    next_beat = started
    last_held = started  # when a heartbeat last confirmed the lease
    progress = _Progress()
    rate = PaceEta()
    duration = float(json.loads(claim.scene_json).get("duration", 0.0))
    final: tuple | None = None
    log.info("job %s attempt %d started (solver pid %s)", claim.job_id, claim.attempt,
             solver.pid)

    try:
        while final is None:
            try:
                msg = solver.poll(TICK)
                while msg is not None:
                    if msg[0] == "progress":
                        progress = _Progress(msg[1], msg[2], msg[3])
                        if progress.eta_s is None:
                            progress.eta_s = rate.eta(progress.sim_time, duration)
                    else:
                        final = msg
                        break
                    msg = solver.poll(0)
            except (EOFError, OSError):
                break  # the solver died
            if final is not None:
                break
            now = time.monotonic()
            if now >= next_beat:
                next_beat = now + period
                try:
                    beat = heartbeat(db, claim, settings.lease_seconds,
                                     sim_time=progress.sim_time, step=progress.step,
                                     eta_s=progress.eta_s)
                except Exception:  # noqa: BLE001 - database briefly away: keep solving
                    log.warning("job %s: heartbeat failed", claim.job_id, exc_info=True)
                    if now - last_held > settings.lease_seconds:
                        # The lease has run out meanwhile; someone else may run the job.
                        solver.kill()
                        return Outcome.LOST
                    continue
                last_held = now
                if not beat.held:
                    log.warning("job %s: lease lost, stopping the solver", claim.job_id)
                    solver.kill()
                    return Outcome.LOST
                if beat.cancel_requested:
                    solver.kill()
                    finish(db, claim, CANCELLED, "cancelled on request")
                    jobdirs.clean_after_final(jobs_dir, claim.job_id)
                    log.info("job %s cancelled", claim.job_id)
                    return Outcome.CANCELLED
            if now - started > settings.wall_time_limit:
                solver.kill()
                finish(db, claim, FAILED,
                       f"wall-time limit exceeded ({settings.wall_time_limit:g} s per attempt)")
                jobdirs.clean_after_final(jobs_dir, claim.job_id)
                return Outcome.FAILED
            if shutdown.is_set():
                # The checkpoint stays, so whoever claims the job next resumes from it.
                solver.kill()
                release(db, claim, "worker shut down", count_attempt=False)
                shutil.rmtree(out, ignore_errors=True)
                return Outcome.RELEASED
    except BaseException:
        solver.kill()  # never leave a solver running a job nobody watches
        raise

    proc = solver.proc
    if final is None:
        solver.kill()  # reap it; the next job gets a fresh one
    exitcode = proc.exitcode if proc is not None else None
    return _conclude(db, settings, claim, final, exitcode, out)


def _conclude(db: Engine, settings: WorkerSettings, claim: Claim, final: tuple | None,
              exitcode: int | None, out: os.PathLike) -> Outcome:
    jobs_dir = settings.jobs_dir
    kind = final[0] if final else None
    if kind == "done":
        jobdirs.publish(out, jobdirs.result_dir(jobs_dir, claim.job_id))
        if not finish(db, claim, SUCCEEDED):
            return Outcome.LOST
        jobdirs.clean_after_final(jobs_dir, claim.job_id)
        log.info("job %s succeeded", claim.job_id)
        return Outcome.SUCCEEDED
    shutil.rmtree(out, ignore_errors=True)
    if kind == "failed":
        finish(db, claim, FAILED, final[1])
        jobdirs.clean_after_final(jobs_dir, claim.job_id)
        log.info("job %s failed: %s", claim.job_id, final[1])
        return Outcome.FAILED
    if kind == "cancelled":  # the solver lost its parent (should_stop)
        release(db, claim, "worker shut down", count_attempt=False)
        return Outcome.RELEASED
    # No final message: the child died (signal, out of memory). Worth another attempt.
    reason = f"solver process died (exit code {exitcode})"
    log.warning("job %s: %s", claim.job_id, reason)
    release(db, claim, reason, count_attempt=True)
    return Outcome.RELEASED
