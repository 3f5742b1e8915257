"""Claiming jobs and holding them: atomic claim, heartbeat renewal, expiry and requeue.

A running job belongs to the worker slot named in `lease_owner` until `lease_expires_at`.
Every write a worker makes about its job is conditional on still holding the lease, so a
worker that lost its lease (paused, partitioned) cannot overwrite the job's new owner.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

from sqlalchemy import Engine, and_, select, update

from worker.db import write_tx
from worker.schema import CANCELLED, FAILED, QUEUED, RUNNING, SUCCEEDED, jobs


@dataclass(frozen=True)
class Claim:
    job_id: str
    attempt: int
    scene_json: str
    lease_owner: str


def claim_next(engine: Engine, lease_owner: str, lease_seconds: float) -> Claim | None:
    """Take the oldest queued job, or return None if there is none.

    PostgreSQL: the row lock with SKIP LOCKED lets concurrent workers take different jobs
    without waiting on each other. SQLite ignores FOR UPDATE; there the write transaction
    (BEGIN IMMEDIATE) serialises claims and the `state = 'queued'` condition with a rowcount
    check makes the update a compare-and-set either way.
    """
    now = time.time()
    with write_tx(engine) as conn:
        row = conn.execute(
            select(jobs.c.id, jobs.c.attempt, jobs.c.scene)
            .where(jobs.c.state == QUEUED)
            .order_by(jobs.c.created_at, jobs.c.id)
            .limit(1)
            .with_for_update(skip_locked=True)
        ).first()
        if row is None:
            return None
        result = conn.execute(
            update(jobs)
            .where(jobs.c.id == row.id, jobs.c.state == QUEUED)
            .values(
                state=RUNNING,
                attempt=jobs.c.attempt + 1,
                lease_owner=lease_owner,
                lease_expires_at=now + lease_seconds,
                started_at=now,
                updated_at=now,
                eta_s=None,
            )
        )
        if result.rowcount != 1:
            return None
    return Claim(row.id, row.attempt + 1, row.scene, lease_owner)


def _mine(claim: Claim):  # noqa: ANN202 - a SQLAlchemy boolean clause
    return and_(
        jobs.c.id == claim.job_id, jobs.c.state == RUNNING, jobs.c.lease_owner == claim.lease_owner
    )


@dataclass(frozen=True)
class Beat:
    held: bool  # False: the lease was lost (expired and taken, or the job was finished)
    cancel_requested: bool


def heartbeat(
    engine: Engine,
    claim: Claim,
    lease_seconds: float,
    *,
    sim_time: float | None = None,
    step: int | None = None,
    eta_s: float | None = None,
) -> Beat:
    """Renew the lease and record progress; tells the worker whether to cancel."""
    now = time.time()
    values: dict[str, Any] = {"lease_expires_at": now + lease_seconds, "updated_at": now}
    if sim_time is not None:
        values.update(sim_time=sim_time, step=step or 0, eta_s=eta_s)
    with write_tx(engine) as conn:
        result = conn.execute(update(jobs).where(_mine(claim)).values(**values))
        cancel = conn.execute(
            select(jobs.c.cancel_requested).where(jobs.c.id == claim.job_id)
        ).scalar()
    return Beat(held=result.rowcount == 1, cancel_requested=bool(cancel))


def finish(engine: Engine, claim: Claim, state: str, error: str | None = None) -> bool:
    """Move the job to a final state; False if the lease was no longer held."""
    assert state in (SUCCEEDED, FAILED, CANCELLED)
    now = time.time()
    values: dict[str, Any] = {
        "state": state,
        "error": error,
        "finished_at": now,
        "updated_at": now,
        "lease_owner": None,
        "lease_expires_at": None,
        "eta_s": None,
    }
    if state == SUCCEEDED:
        values["sim_time"] = jobs.c.duration
    with write_tx(engine) as conn:
        result = conn.execute(update(jobs).where(_mine(claim)).values(**values))
    return result.rowcount == 1


def release(engine: Engine, claim: Claim, reason: str, *, count_attempt: bool) -> bool:
    """Put the job back in the queue (worker shutting down, child crashed).

    A clean shutdown does not count as an attempt, so a rolling restart of workers cannot
    fail a long job; a crash does. When the attempts are used up the job fails instead.
    """
    now = time.time()
    with write_tx(engine) as conn:
        row = conn.execute(
            select(jobs.c.attempt, jobs.c.max_attempts, jobs.c.cancel_requested).where(
                _mine(claim)
            )
        ).first()
        if row is None:
            return False
        attempt = row.attempt if count_attempt else row.attempt - 1
        if row.cancel_requested:
            values: dict[str, Any] = {"state": CANCELLED, "finished_at": now}
        elif attempt >= row.max_attempts:
            values = {
                "state": FAILED,
                "finished_at": now,
                "error": f"gave up after {attempt} attempts; last: {reason}",
            }
        else:
            values = {"state": QUEUED, "error": reason}
        values.update(
            attempt=attempt, lease_owner=None, lease_expires_at=None, updated_at=now, eta_s=None
        )
        conn.execute(update(jobs).where(_mine(claim)).values(**values))
    return True


def requeue_expired(engine: Engine) -> int:
    """Return jobs whose lease ran out (worker killed, host lost) to the queue.

    The attempt that expired counts; a job that has used all its attempts fails with the
    reason, and one whose cancel was requested is cancelled. Returns how many were touched.
    Safe to run from every worker at once: each update re-checks the expiry condition.
    """
    now = time.time()
    expired = and_(jobs.c.state == RUNNING, jobs.c.lease_expires_at < now)
    reason = "worker lost: lease expired"
    with write_tx(engine) as conn:
        n = conn.execute(
            update(jobs)
            .where(expired, jobs.c.cancel_requested.is_(True))
            .values(state=CANCELLED, finished_at=now, updated_at=now, lease_owner=None,
                    lease_expires_at=None, eta_s=None)
        ).rowcount
        n += conn.execute(
            update(jobs)
            .where(expired, jobs.c.attempt >= jobs.c.max_attempts)
            .values(state=FAILED, finished_at=now, updated_at=now, lease_owner=None,
                    lease_expires_at=None, eta_s=None,
                    error=f"gave up after the last attempt; {reason}")
        ).rowcount
        n += conn.execute(
            update(jobs)
            .where(expired)
            .values(state=QUEUED, updated_at=now, lease_owner=None, lease_expires_at=None,
                    eta_s=None, error=reason)
        ).rowcount
    return n
