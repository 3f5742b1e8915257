"""Real processes for the service tests: a uvicorn API server and `python -m worker` workers.

Each gets its settings through RUNUP_* environment variables, exactly as in a deployment.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import httpx

REPO = Path(__file__).resolve().parents[2]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def runup_env(data_dir: Path, database_url: str | None = None, **settings: object) -> dict:
    env = {k: v for k, v in os.environ.items() if not k.startswith("RUNUP_")}
    env["RUNUP_DATA_DIR"] = str(data_dir)
    if database_url:
        env["RUNUP_DATABASE_URL"] = database_url
    for key, value in settings.items():
        env[f"RUNUP_{key.upper()}"] = str(value)
    env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
    env.setdefault("PYTHONUNBUFFERED", "1")
    return env


class Process:
    def __init__(self, args: list[str], env: dict, log: Path) -> None:
        self.log_path = log
        self._log = log.open("ab")
        self.proc = subprocess.Popen(args, env=env, cwd=REPO, stdout=self._log,
                                     stderr=subprocess.STDOUT)

    @property
    def pid(self) -> int:
        return self.proc.pid

    def alive(self) -> bool:
        return self.proc.poll() is None

    def stop(self, timeout: float = 15.0) -> None:
        if self.alive():
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self._log.close()

    def kill(self) -> None:
        self.proc.kill()
        self.proc.wait()
        self._log.close()

    def log(self) -> str:
        return self.log_path.read_text(errors="replace")[-4000:]


class Api(Process):
    def __init__(self, env: dict, log: Path, port: int | None = None) -> None:
        self.port = port or free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        super().__init__([sys.executable, "-m", "uvicorn", "--factory", "service.app:create_app",
                          "--host", "127.0.0.1", "--port", str(self.port),
                          "--log-level", "warning"], env, log)
        self.wait_healthy()

    def wait_healthy(self, timeout: float = 30.0) -> None:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if not self.alive():
                raise RuntimeError("API exited:\n" + self.log())
            try:
                if httpx.get(self.url + "/healthz", timeout=2).status_code == 200:
                    return
            except httpx.HTTPError:
                pass
            time.sleep(0.1)
        raise RuntimeError("API not healthy in time:\n" + self.log())

    def client(self, **kw: object) -> httpx.Client:
        return httpx.Client(base_url=self.url, timeout=30, **kw)


class Worker(Process):
    def __init__(self, env: dict, log: Path, concurrency: int = 1) -> None:
        super().__init__([sys.executable, "-m", "worker", "--concurrency", str(concurrency)],
                         env, log)


def child_pids(pid: int, cmdline_has: str = "") -> list[int]:
    """Direct children of a process (Linux /proc) whose command line contains a string."""
    pids: list[int] = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            pids += [int(p) for p in (task / "children").read_text().split()]
        except OSError:
            pass
    out = []
    for p in pids:
        try:
            cmd = Path(f"/proc/{p}/cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:
            continue
        if cmdline_has in cmd:
            out.append(p)
    return out


def solver_pids(worker_pid: int) -> list[int]:
    """A worker's solver processes (multiprocessing spawn children; not its resource
    tracker, which multiprocessing also starts)."""
    return child_pids(worker_pid, "spawn_main")


def pid_alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"  # a zombie has exited


def wait_for(predicate, timeout: float, period: float = 0.2, what: str = "condition"):  # noqa: ANN001, ANN201
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(period)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def wait_final(client: httpx.Client, job_id: str, timeout: float = 60.0) -> dict:
    def done() -> dict | None:
        job = client.get(f"/v1/jobs/{job_id}").json()
        return job if job["state"] in ("succeeded", "failed", "cancelled") else None

    return wait_for(done, timeout, what=f"job {job_id} to finish")
