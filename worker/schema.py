"""The tables: jobs (the single source of truth for the queue) and uploaded terrains.

Times are float epoch seconds: they compare the same way on SQLite and PostgreSQL and need
no time-zone handling. Leases use the clock of the worker that writes them.
"""

from __future__ import annotations

from sqlalchemy import (
    Boolean,
    Column,
    Float,
    Index,
    Integer,
    MetaData,
    String,
    Table,
    Text,
    UniqueConstraint,
)

metadata = MetaData()

# States a job moves through; the last three are final.
QUEUED, RUNNING, SUCCEEDED, FAILED, CANCELLED = (
    "queued",
    "running",
    "succeeded",
    "failed",
    "cancelled",
)
STATES = (QUEUED, RUNNING, SUCCEEDED, FAILED, CANCELLED)
FINAL_STATES = (SUCCEEDED, FAILED, CANCELLED)

jobs = Table(
    "runup_jobs",
    metadata,
    Column("id", String(32), primary_key=True),
    Column("owner", String(64), nullable=False, default=""),  # API key hash, "" without keys
    Column("idempotency_key", String(200), nullable=True),
    Column("request_hash", String(64), nullable=True),  # to spot a reused key with a new body
    Column("name", String(200), nullable=False, default="scene"),
    Column("scene", Text, nullable=False),  # resolved scene JSON (terrain ids -> file paths)
    Column("state", String(16), nullable=False, default=QUEUED),
    Column("cancel_requested", Boolean, nullable=False, default=False),
    Column("attempt", Integer, nullable=False, default=0),  # attempts started so far
    Column("max_attempts", Integer, nullable=False, default=3),
    Column("lease_owner", String(100), nullable=True),  # worker slot holding the job
    Column("lease_expires_at", Float, nullable=True),
    Column("sim_time", Float, nullable=False, default=0.0),
    Column("duration", Float, nullable=False, default=0.0),
    Column("step", Integer, nullable=False, default=0),
    Column("eta_s", Float, nullable=True),
    Column("error", Text, nullable=True),
    Column("created_at", Float, nullable=False),
    Column("updated_at", Float, nullable=False),
    Column("started_at", Float, nullable=True),
    Column("finished_at", Float, nullable=True),
    UniqueConstraint("owner", "idempotency_key", name="uq_runup_jobs_idempotency"),
)
# The claim query scans queued jobs oldest first; the reaper scans running jobs by lease.
Index("ix_runup_jobs_state_created", jobs.c.state, jobs.c.created_at)
Index("ix_runup_jobs_owner_created", jobs.c.owner, jobs.c.created_at)

terrains = Table(
    "runup_terrains",
    metadata,
    Column("id", String(32), primary_key=True),
    Column("owner", String(64), nullable=False, default=""),
    Column("filename", String(255), nullable=False),
    Column("path", Text, nullable=False),
    Column("size_bytes", Integer, nullable=False),
    Column("info", Text, nullable=False),  # JSON: bounds, triangles, checks
    Column("created_at", Float, nullable=False),
)
