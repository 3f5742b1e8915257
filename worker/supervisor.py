"""Run one attempt of a job: the engine in a child process, watched by this thread.

The supervisor renews the lease, stores progress and polls the job's cancel flag at each
heartbeat; it stops the child on cancel, lease loss, wall-time limit or worker shutdown
(SIGTERM, then SIGKILL a moment later: compiled code cannot be interrupted any other way).
"""

from __future__ import annotations

import json
import logging
import multiprocessing as mp
import os
import shutil
import threading
import time
from dataclasses import dataclass
from enum import Enum

from sqlalchemy import Engine

from worker import jobdirs
from worker.child import run_child
from worker.leases import Claim, finish, heartbeat, release
from worker.schema import CANCELLED, FAILED, SUCCEEDED
from worker.settings import WorkerSettings

log = logging.getLogger("runup.worker")

# spawn, not fork: a forked child would inherit the worker's threads, DB connections and locks
_ctx = mp.get_context("spawn")

TICK = 0.1  # seconds between checks of the child's pipe and liveness
TERM_GRACE = 1.0  # seconds a child gets between SIGTERM and SIGKILL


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


class _Rate:
    """ETA from this attempt's own pace, for when the engine cannot predict one yet."""

    def __init__(self) -> None:
        self.first: tuple[float, float] | None = None  # (simulated time, monotonic clock)

    def eta(self, sim_time: float | None, duration: float) -> float | None:
        if sim_time is None:
            return None
        now = time.monotonic()
        if self.first is None:
            self.first = (sim_time, now)
            return None
        t0, w0 = self.first
        if sim_time <= t0 or now <= w0:
            return None
        return max(0.0, (now - w0) * (duration - sim_time) / (sim_time - t0))


def heartbeat_period(lease_seconds: float) -> float:
    # Several beats per lease, so one slow write does not lose it; at most 1 s for progress.
    return max(0.05, min(1.0, lease_seconds / 4.0))


def stop_child(proc: mp.process.BaseProcess, stop: threading.Event | None = None,
               grace: float = 0.0) -> None:
    """Ask (optional grace), then terminate, then kill; returns when the child is gone."""
    if stop is not None and grace > 0:
        stop.set()
        proc.join(grace)
    if proc.is_alive():
        proc.terminate()
        proc.join(TERM_GRACE)
    if proc.is_alive():
        proc.kill()
    proc.join()


def run_attempt(
    db: Engine, settings: WorkerSettings, claim: Claim, shutdown: threading.Event
) -> Outcome:
    jobs_dir = settings.jobs_dir
    out = jobdirs.attempt_dir(jobs_dir, claim.job_id, claim.attempt, claim.lease_owner)
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    checkpoint = jobdirs.checkpoint_path(jobs_dir, claim.job_id)

    parent_conn, child_conn = _ctx.Pipe(duplex=False)
    stop = _ctx.Event()
    proc = _ctx.Process(
        target=run_child,
        args=(claim.scene_json, str(out), str(checkpoint), settings.checkpoint_every,
              settings.max_particles, child_conn, stop, os.getpid()),
        name=f"runup-solver-{claim.job_id[:8]}",
        daemon=True,
    )
    proc.start()
    child_conn.close()  # ours is the read end; EOF on it means the child is gone
    started = time.monotonic()
    period = heartbeat_period(settings.lease_seconds)
    next_beat = started
    last_held = started  # when a heartbeat last confirmed the lease
    progress = _Progress()
    rate = _Rate()
    duration = float(json.loads(claim.scene_json).get("duration", 0.0))
    final: tuple | None = None
    log.info("job %s attempt %d started (pid %s)", claim.job_id, claim.attempt, proc.pid)

    try:
        while True:
            # Drain the pipe: progress messages, then the final one.
            try:
                while final is None and parent_conn.poll(TICK):
                    msg = parent_conn.recv()
                    if msg[0] == "progress":
                        progress = _Progress(msg[1], msg[2], msg[3])
                        if progress.eta_s is None:
                            progress.eta_s = rate.eta(progress.sim_time, duration)
                    else:
                        final = msg
            except (EOFError, OSError):
                pass
            if final is not None or not proc.is_alive():
                proc.join(5.0)
                if final is None:  # the pipe may still hold the last message
                    try:
                        while parent_conn.poll(0):
                            msg = parent_conn.recv()
                            if msg[0] != "progress":
                                final = msg
                    except (EOFError, OSError):
                        pass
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
                        stop_child(proc)
                        return Outcome.LOST
                    continue
                last_held = now
                if not beat.held:
                    log.warning("job %s: lease lost, stopping the solver", claim.job_id)
                    stop_child(proc)
                    return Outcome.LOST
                if beat.cancel_requested:
                    stop_child(proc)
                    finish(db, claim, CANCELLED, "cancelled on request")
                    jobdirs.clean_after_final(jobs_dir, claim.job_id)
                    log.info("job %s cancelled", claim.job_id)
                    return Outcome.CANCELLED
            if now - started > settings.wall_time_limit:
                stop_child(proc)
                finish(db, claim, FAILED,
                       f"wall-time limit exceeded ({settings.wall_time_limit:g} s per attempt)")
                jobdirs.clean_after_final(jobs_dir, claim.job_id)
                return Outcome.FAILED
            if shutdown.is_set():
                # The checkpoint stays, so whoever claims the job next resumes from it.
                stop_child(proc, stop, grace=2.0)
                release(db, claim, "worker shut down", count_attempt=False)
                shutil.rmtree(out, ignore_errors=True)
                return Outcome.RELEASED
    finally:
        if proc.is_alive():
            stop_child(proc)
        parent_conn.close()

    return _conclude(db, settings, claim, final, proc.exitcode, out)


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
    if kind == "cancelled":  # the child saw the stop flag (set only on shutdown)
        release(db, claim, "worker shut down", count_attempt=False)
        return Outcome.RELEASED
    # No final message: the child died (signal, out of memory). Worth another attempt.
    reason = f"solver process died (exit code {exitcode})"
    log.warning("job %s: %s", claim.job_id, reason)
    release(db, claim, reason, count_attempt=True)
    return Outcome.RELEASED
