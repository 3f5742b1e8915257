"""Inside the solver process: run jobs' engine calls, one at a time, as the worker sends them.

Compiled Numba loops do not see signals or Python exceptions, so the solver runs in a process
of its own that the supervisor can kill. The process stays warm between jobs (importing the
engine and loading its compiled kernels costs seconds, more than a small job's run), and is
replaced whenever it had to be killed.

Over its pipe it receives a job spec dict (or None: exit) and answers with
("progress", time, step, eta_s) messages, then one final message: ("done",), ("cancelled",)
or ("failed", reason). A process that dies without a final message crashed (e.g. out of
memory).
"""

from __future__ import annotations

import ctypes
import os
import signal
import time
import traceback
from multiprocessing.connection import Connection
from typing import Any

PROGRESS_PERIOD = 0.2  # seconds between progress messages; the engine calls back every step


def _die_with_parent() -> None:
    # If the worker is SIGKILLed it cannot stop us; without this, an orphaned solver would
    # keep writing the checkpoint while the job's next attempt resumes from it.
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass  # not Linux: should_stop's parent check covers it, step by step


def serve_jobs(conn: Connection, parent_pid: int) -> None:
    """The solver process's main function."""
    _die_with_parent()
    # Ctrl-C in a terminal reaches the whole process group; the worker decides what stops.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if os.getppid() != parent_pid:  # the parent died before prctl took effect
        return
    import engine  # noqa: F401 - warm: the import and compiled-kernel loading happen once

    try:
        while True:
            spec = conn.recv()
            if spec is None:
                return
            conn.send(run_one(spec, conn, parent_pid))
    except (EOFError, OSError):
        return  # the worker went away


def run_one(spec: dict[str, Any], conn: Connection, parent_pid: int) -> tuple:
    import engine
    from engine.progress import Progress

    last_sent = 0.0

    def progress(p: Progress) -> None:
        nonlocal last_sent
        now = time.monotonic()
        if now - last_sent >= PROGRESS_PERIOD:
            last_sent = now
            conn.send(("progress", float(p.time), int(p.step), p.eta_s))

    def should_stop() -> bool:
        # Stopping a job is the worker's kill; this only catches a parent gone without
        # PR_SET_PDEATHSIG (not Linux).
        return os.getppid() != parent_pid

    try:
        engine.run(
            engine.load_scene(spec["scene_json"]),
            spec["out_dir"],
            progress=progress,
            should_stop=should_stop,
            checkpoint_path=spec["checkpoint_path"],
            checkpoint_every=spec["checkpoint_every"],
            max_particles=spec["max_particles"],
        )
    except engine.Cancelled:
        return ("cancelled",)
    except engine.SceneError as exc:
        return ("failed", f"scene error: {exc.field}: {exc.message}")
    except engine.SimulationError as exc:
        return ("failed", f"simulation failed: {exc}")
    except Exception as exc:  # noqa: BLE001 - a bug; re-running would fail the same way
        tb = traceback.extract_tb(exc.__traceback__)
        where = f" at {os.path.basename(tb[-1].filename)}:{tb[-1].lineno}" if tb else ""
        return ("failed", f"internal error: {type(exc).__name__}: {exc}{where}")
    return ("done",)
