"""The job store: create, read, list and cancel jobs; record uploaded terrains.

Used by the API. The worker side of a job's life (claim, heartbeat, finish) is in
worker/leases.py.
"""

from __future__ import annotations

import json
import time
import uuid
from dataclasses import dataclass
from typing import Any

from sqlalchemy import Engine, func, insert, select, update
from sqlalchemy.exc import IntegrityError

from worker.db import make_engine, read_tx, write_tx
from worker.schema import CANCELLED, FINAL_STATES, QUEUED, RUNNING, jobs, terrains


def new_id() -> str:
    return uuid.uuid4().hex


class IdempotencyConflict(Exception):
    """The Idempotency-Key was used before with a different request body."""


@dataclass(frozen=True)
class Created:
    job: dict[str, Any]
    created: bool  # False when an Idempotency-Key returned an earlier job


class JobStore:
    def __init__(self, engine: Engine) -> None:
        self.engine = engine

    @classmethod
    def from_url(cls, url: str) -> JobStore:
        return cls(make_engine(url))

    def dispose(self) -> None:
        self.engine.dispose()

    # --- jobs -------------------------------------------------------------------------------
    def create_job(
        self,
        scene_json: str,
        *,
        name: str,
        duration: float,
        owner: str = "",
        max_attempts: int = 3,
        idempotency_key: str | None = None,
        request_hash: str | None = None,
    ) -> Created:
        if idempotency_key is not None:
            earlier = self._by_idempotency_key(owner, idempotency_key)
            if earlier is not None:
                return self._replay(earlier, request_hash)
        now = time.time()
        row = {
            "id": new_id(),
            "owner": owner,
            "idempotency_key": idempotency_key,
            "request_hash": request_hash,
            "name": name,
            "scene": scene_json,
            "state": QUEUED,
            "cancel_requested": False,
            "attempt": 0,
            "max_attempts": max_attempts,
            "sim_time": 0.0,
            "duration": duration,
            "step": 0,
            "created_at": now,
            "updated_at": now,
        }
        try:
            with write_tx(self.engine) as conn:
                conn.execute(insert(jobs).values(**row))
        except IntegrityError:
            # Two requests with the same key raced; the other one inserted first.
            earlier = self._by_idempotency_key(owner, idempotency_key or "")
            if earlier is None:
                raise
            return self._replay(earlier, request_hash)
        job = self.get_job(row["id"])
        assert job is not None
        return Created(job, True)

    def _replay(self, earlier: dict[str, Any], request_hash: str | None) -> Created:
        if earlier["request_hash"] != request_hash:
            raise IdempotencyConflict(earlier["id"])
        return Created(earlier, False)

    def _by_idempotency_key(self, owner: str, key: str) -> dict[str, Any] | None:
        with read_tx(self.engine) as conn:
            row = conn.execute(
                select(jobs).where(jobs.c.owner == owner, jobs.c.idempotency_key == key)
            ).mappings().first()
        return dict(row) if row else None

    def get_job(self, job_id: str, owner: str | None = None) -> dict[str, Any] | None:
        """The job, or None if it does not exist or (owner given) belongs to someone else."""
        q = select(jobs).where(jobs.c.id == job_id)
        if owner is not None:
            q = q.where(jobs.c.owner == owner)
        with read_tx(self.engine) as conn:
            row = conn.execute(q).mappings().first()
        return dict(row) if row else None

    def list_jobs(
        self, *, owner: str | None = None, state: str | None = None, limit: int = 50,
        offset: int = 0,
    ) -> tuple[list[dict[str, Any]], int]:
        """Newest first; returns (page, total)."""
        q = select(jobs)
        count = select(func.count()).select_from(jobs)
        if owner is not None:
            q, count = q.where(jobs.c.owner == owner), count.where(jobs.c.owner == owner)
        if state is not None:
            q, count = q.where(jobs.c.state == state), count.where(jobs.c.state == state)
        q = q.order_by(jobs.c.created_at.desc(), jobs.c.id).limit(limit).offset(offset)
        with read_tx(self.engine) as conn:
            rows = [dict(r) for r in conn.execute(q).mappings()]
            total = conn.execute(count).scalar_one()
        return rows, int(total)

    def request_cancel(self, job_id: str) -> str | None:
        """Cancel a job: a queued one at once, a running one by flagging it for its worker.

        Returns the state after the request, or None if the job does not exist. A job already
        in a final state is left as it is (the caller answers 409).
        """
        now = time.time()
        with write_tx(self.engine) as conn:
            conn.execute(
                update(jobs)
                .where(jobs.c.id == job_id, jobs.c.state == QUEUED)
                .values(state=CANCELLED, cancel_requested=True, finished_at=now, updated_at=now)
            )
            conn.execute(
                update(jobs)
                .where(jobs.c.id == job_id, jobs.c.state == RUNNING)
                .values(cancel_requested=True, updated_at=now)
            )
            state = conn.execute(select(jobs.c.state).where(jobs.c.id == job_id)).scalar()
        return state

    def count_by_state(self) -> dict[str, int]:
        with read_tx(self.engine) as conn:
            rows = conn.execute(select(jobs.c.state, func.count()).group_by(jobs.c.state)).all()
        return {state: int(n) for state, n in rows}

    def active_workers(self) -> int:
        """Worker slots holding a lease now (a rough liveness figure for /metrics)."""
        with read_tx(self.engine) as conn:
            n = conn.execute(
                select(func.count(func.distinct(jobs.c.lease_owner))).where(
                    jobs.c.state == RUNNING, jobs.c.lease_expires_at > time.time()
                )
            ).scalar_one()
        return int(n)

    def ping(self) -> None:
        with read_tx(self.engine) as conn:
            conn.execute(select(1))

    # --- terrains ---------------------------------------------------------------------------
    def add_terrain(
        self, terrain_id: str, *, owner: str, filename: str, path: str, size_bytes: int,
        info: dict[str, Any],
    ) -> dict[str, Any]:
        row = {
            "id": terrain_id,
            "owner": owner,
            "filename": filename,
            "path": path,
            "size_bytes": size_bytes,
            "info": json.dumps(info),
            "created_at": time.time(),
        }
        with write_tx(self.engine) as conn:
            conn.execute(insert(terrains).values(**row))
        return row

    def get_terrain(self, terrain_id: str, owner: str | None = None) -> dict[str, Any] | None:
        q = select(terrains).where(terrains.c.id == terrain_id)
        if owner is not None:
            # Terrains preloaded by the server (owner "") are visible to every key.
            q = q.where(terrains.c.owner.in_([owner, ""]))
        with read_tx(self.engine) as conn:
            row = conn.execute(q).mappings().first()
        return dict(row) if row else None

    def find_terrain_by_filename(self, filename: str, owner: str = "") -> dict[str, Any] | None:
        with read_tx(self.engine) as conn:
            row = conn.execute(
                select(terrains).where(terrains.c.filename == filename, terrains.c.owner == owner)
            ).mappings().first()
        return dict(row) if row else None


def is_final(state: str) -> bool:
    return state in FINAL_STATES
