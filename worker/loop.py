"""A worker host: N slots, each claiming a job and supervising its solver process (kept warm
from job to job, replaced when it had to be killed).

`runup worker --concurrency N` runs this. SIGTERM or SIGINT stops claiming, stops the running
solvers and puts their jobs back in the queue (they resume from their checkpoints elsewhere).
"""

from __future__ import annotations

import logging
import os
import signal
import socket
import threading
import time

from sqlalchemy import Engine

from worker.db import make_engine
from worker.leases import claim_next, requeue_expired
from worker.settings import WorkerSettings
from worker.solver import Solver
from worker.supervisor import run_attempt

log = logging.getLogger("runup.worker")

REAP_PERIOD = 1.0  # seconds between scans for expired leases, per slot


class Worker:
    def __init__(self, settings: WorkerSettings, concurrency: int = 1,
                 name: str | None = None) -> None:
        self.settings = settings
        self.concurrency = max(1, concurrency)
        self.name = name or f"{socket.gethostname()}:{os.getpid()}"
        self.shutdown = threading.Event()
        self.db: Engine = make_engine(settings.resolved_database_url)
        settings.jobs_dir.mkdir(parents=True, exist_ok=True)

    def slot_loop(self, slot: int) -> None:
        lease_owner = f"{self.name}:{slot}"
        solver = Solver(f"runup-solver-{slot}")
        try:
            solver.warm()
            self._slot_jobs(lease_owner, solver)
        finally:
            solver.retire()

    def _slot_jobs(self, lease_owner: str, solver: Solver) -> None:
        next_reap = 0.0
        while not self.shutdown.is_set():
            try:
                now = time.monotonic()
                if now >= next_reap:
                    next_reap = now + REAP_PERIOD
                    if n := requeue_expired(self.db):
                        log.info("requeued or closed %d job(s) with expired leases", n)
                claim = claim_next(self.db, lease_owner, self.settings.lease_seconds)
                if claim is None:
                    self.shutdown.wait(self.settings.poll_seconds)
                    continue
                outcome = run_attempt(self.db, self.settings, claim, self.shutdown, solver)
                log.info("job %s attempt %d: %s", claim.job_id, claim.attempt, outcome.value)
            except Exception:  # noqa: BLE001 - e.g. database briefly unreachable: retry
                log.exception("worker slot %s: error; retrying shortly", lease_owner)
                self.shutdown.wait(min(5.0, self.settings.poll_seconds * 4))

    def run(self) -> None:
        threads = [
            threading.Thread(target=self.slot_loop, args=(i,), name=f"slot-{i}", daemon=True)
            for i in range(self.concurrency)
        ]
        for t in threads:
            t.start()
        log.info("worker %s: %d slot(s) on %s", self.name, self.concurrency,
                 self.db.url.render_as_string(hide_password=True))
        try:
            while any(t.is_alive() for t in threads):
                self._touch_heartbeat_file()
                for t in threads:
                    t.join(0.5)
        finally:
            self.shutdown.set()
            for t in threads:
                t.join()
            self.db.dispose()


    def _touch_heartbeat_file(self) -> None:
        path = self.settings.worker_heartbeat_file
        if path is not None:
            try:
                path.touch()
            except OSError:
                log.warning("cannot touch the heartbeat file %s", path)


def run_worker(settings: WorkerSettings, concurrency: int = 1) -> None:
    worker = Worker(settings, concurrency)

    def _stop(signum: int, _frame: object) -> None:
        log.info("signal %d: stopping; running jobs go back to the queue", signum)
        worker.shutdown.set()

    signal.signal(signal.SIGTERM, _stop)
    signal.signal(signal.SIGINT, _stop)
    worker.run()
