"""Load benchmark: N concurrent clients submit jobs and poll them for a bounded time.

    python benchmarks/load.py                       # its own API on SQLite, 50 clients, 60 s
    python benchmarks/load.py --url http://127.0.0.1:8000 --clients 50 --seconds 60

Each client loops: POST /v1/jobs (a tiny scene, with an Idempotency-Key), then GET the job
--polls times. With --workers 0 (the default) nothing runs the jobs, so this measures the API
and the job store, not the solver. Loopback only: it refuses other hosts. Prints p50/p99
latency per request kind and the error count, and writes them as JSON (--out).
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
import uuid
from pathlib import Path
from urllib.parse import urlparse

import httpx

REPO = Path(__file__).resolve().parents[1]
LOOPBACK = {"127.0.0.1", "localhost", "::1"}
SCENE = {
    "version": 1,
    "name": "load",
    "dimensions": 2,
    "domain": {"min": [0, 0], "max": [0.1, 0.1]},
    "fluid": {"boxes": [{"min": [0, 0], "max": [0.05, 0.05]}]},
    "dx": 0.005,
    "duration": 0.05,
    "alpha": 0.1,
    "outputs": {"frames": [0, 0.05], "images": False},
}


def percentile(values: list[float], q: float) -> float:
    if not values:
        return float("nan")
    values = sorted(values)
    k = (len(values) - 1) * q
    lo, hi = int(k), min(int(k) + 1, len(values) - 1)
    return values[lo] + (values[hi] - values[lo]) * (k - lo)


async def client_loop(http: httpx.AsyncClient, deadline: float, polls: int,
                      samples: dict[str, list[float]], errors: list[str]) -> None:
    while time.monotonic() < deadline:
        t0 = time.perf_counter()
        try:
            r = await http.post("/v1/jobs", json=SCENE,
                                headers={"Idempotency-Key": uuid.uuid4().hex})
        except httpx.HTTPError as exc:
            errors.append(f"submit: {type(exc).__name__}")
            continue
        samples["submit"].append(time.perf_counter() - t0)
        if r.status_code != 202:
            errors.append(f"submit: HTTP {r.status_code}")
            continue
        location = r.headers["location"]
        for _ in range(polls):
            if time.monotonic() >= deadline:
                break
            t0 = time.perf_counter()
            try:
                g = await http.get(location)
            except httpx.HTTPError as exc:
                errors.append(f"poll: {type(exc).__name__}")
                continue
            samples["poll"].append(time.perf_counter() - t0)
            if g.status_code != 200:
                errors.append(f"poll: HTTP {g.status_code}")


async def run_load(url: str, clients: int, seconds: float, polls: int,
                   api_key: str | None) -> dict:
    samples: dict[str, list[float]] = {"submit": [], "poll": []}
    errors: list[str] = []
    headers = {"X-API-Key": api_key} if api_key else {}
    limits = httpx.Limits(max_connections=clients, max_keepalive_connections=clients)
    async with httpx.AsyncClient(base_url=url, headers=headers, timeout=30,
                                 limits=limits) as http:
        started = time.monotonic()
        deadline = started + seconds
        await asyncio.gather(*(client_loop(http, deadline, polls, samples, errors)
                               for _ in range(clients)))
        elapsed = time.monotonic() - started
    every = samples["submit"] + samples["poll"]
    summary: dict = {
        "url": url, "clients": clients, "seconds": round(elapsed, 1), "polls_per_job": polls,
        "requests": len(every), "requests_per_s": round(len(every) / elapsed, 1),
        "errors": len(errors), "error_kinds": sorted(set(errors)),
    }
    for kind, values in (("all", every), *samples.items()):
        summary[kind] = {
            "count": len(values),
            "p50_ms": round(1000 * percentile(values, 0.50), 2),
            "p99_ms": round(1000 * percentile(values, 0.99), 2),
            "max_ms": round(1000 * max(values), 2) if values else None,
            "mean_ms": round(1000 * statistics.fmean(values), 2) if values else None,
        }
    return summary


def start_server(data_dir: Path, port: int, database_url: str | None) -> subprocess.Popen:
    env = {k: v for k, v in os.environ.items() if not k.startswith("RUNUP_")}
    env.update(RUNUP_DATA_DIR=str(data_dir), PYTHONPATH=str(REPO))
    if database_url:
        env["RUNUP_DATABASE_URL"] = database_url
    proc = subprocess.Popen(
        [sys.executable, "-m", "uvicorn", "--factory", "service.app:create_app",
         "--host", "127.0.0.1", "--port", str(port), "--log-level", "warning"],
        env=env, cwd=REPO)
    for _ in range(300):
        try:
            if httpx.get(f"http://127.0.0.1:{port}/healthz", timeout=1).status_code == 200:
                return proc
        except httpx.HTTPError:
            pass
        time.sleep(0.1)
    proc.kill()
    raise SystemExit("the API did not start")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--url", help="an API on loopback; default: start one here")
    parser.add_argument("--database-url", help="for the API started here (default SQLite)")
    parser.add_argument("--port", type=int, default=8765)
    parser.add_argument("--clients", type=int, default=50)
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--polls", type=int, default=5, help="GETs per submitted job")
    parser.add_argument("--api-key")
    parser.add_argument("--out", default="load-results.json")
    args = parser.parse_args()

    server = None
    tmp = None
    url = args.url
    if url is None:
        tmp = tempfile.TemporaryDirectory(prefix="runup-load-")
        server = start_server(Path(tmp.name), args.port, args.database_url)
        url = f"http://127.0.0.1:{args.port}"
    if urlparse(url).hostname not in LOOPBACK:
        raise SystemExit("load.py only targets loopback addresses")
    try:
        summary = asyncio.run(run_load(url, args.clients, args.seconds, args.polls,
                                       args.api_key))
    finally:
        if server is not None:
            server.terminate()
            server.wait(10)
        if tmp is not None:
            tmp.cleanup()
    summary["database"] = "postgresql" if (args.database_url or "").startswith("postgres") \
        else ("sqlite" if args.url is None else "server's")
    Path(args.out).write_text(json.dumps(summary, indent=2) + "\n")
    print(f"{summary['clients']} clients, {summary['seconds']} s, {summary['requests']} requests "
          f"({summary['requests_per_s']}/s), {summary['errors']} errors")
    for kind in ("all", "submit", "poll"):
        s = summary[kind]
        print(f"  {kind:>6}: n={s['count']:>6}  p50 {s['p50_ms']:8.2f} ms  "
              f"p99 {s['p99_ms']:8.2f} ms  max {s['max_ms']} ms")
    print(f"written to {args.out}")


if __name__ == "__main__":
    main()
