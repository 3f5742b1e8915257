"""The handle on one solver process (worker/child.py): start, hand it a job, stop, kill.

One per worker slot. It is reused from job to job while it behaves, and killed (SIGTERM,
then SIGKILL a moment later) when a job must stop at once: compiled code cannot be
interrupted any other way. A fresh one replaces it on the next job.
"""

from __future__ import annotations

import multiprocessing as mp
import os
from typing import Any

from worker.child import serve_jobs

# spawn, not fork: a forked child would inherit the worker's threads, DB connections and locks
_ctx = mp.get_context("spawn")

TERM_GRACE = 1.0  # seconds between SIGTERM and SIGKILL
MAX_JOBS = 50  # then a fresh process, so whatever one run leaves behind cannot pile up


class Solver:
    def __init__(self, name: str = "runup-solver") -> None:
        self.name = name
        self.proc: mp.process.BaseProcess | None = None
        self.conn: Any = None
        self.jobs = 0

    @property
    def pid(self) -> int | None:
        return self.proc.pid if self.proc is not None else None

    def alive(self) -> bool:
        return self.proc is not None and self.proc.is_alive()

    def _start(self) -> None:
        parent, child = _ctx.Pipe(duplex=True)
        self.proc = _ctx.Process(target=serve_jobs, args=(child, os.getpid()),
                                 name=self.name, daemon=True)
        self.proc.start()
        child.close()  # ours is the other end; EOF on it means the process is gone
        self.conn = parent
        self.jobs = 0

    def warm(self) -> None:
        """Start the process now, so the first job does not wait for the engine's import."""
        if not self.alive():
            self._start()

    def submit(self, spec: dict[str, Any]) -> None:
        if not self.alive() or self.jobs >= MAX_JOBS:
            self.retire()
            self._start()
        self.conn.send(spec)
        self.jobs += 1

    def poll(self, timeout: float) -> tuple | None:
        """The next message, or None; raises EOFError when the process is gone."""
        if self.conn.poll(timeout):
            return self.conn.recv()
        return None

    def kill(self) -> None:
        """Terminate, then kill; returns when the process is gone."""
        proc, self.proc = self.proc, None
        if proc is not None:
            if proc.is_alive():
                proc.terminate()
                proc.join(TERM_GRACE)
            if proc.is_alive():
                proc.kill()
            proc.join()
        self._close()

    def retire(self) -> None:
        """Let an idle process exit on its own (it is between jobs), or kill it."""
        if self.proc is not None and self.proc.is_alive():
            try:
                self.conn.send(None)
            except OSError:
                pass
            self.proc.join(2.0)
        self.kill()

    def _close(self) -> None:
        if self.conn is not None:
            self.conn.close()
            self.conn = None
