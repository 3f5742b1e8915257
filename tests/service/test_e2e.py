"""Submit -> run -> succeed over real HTTP, on SQLite and on PostgreSQL, with an API restart
while jobs are queued; results download (Range, ETag) and open with h5py."""

from __future__ import annotations

import io
import json
from pathlib import Path

import h5py
import httpx
import pytest

from tests.service.harness import Api, Worker, runup_env, wait_final
from tests.worker.fixtures import tiny_scene


def read_events(client: httpx.Client, job_id: str, timeout: float = 90) -> list[tuple[str, dict]]:
    """Follow the job's server-sent events until `end`."""
    events: list[tuple[str, dict]] = []
    with client.stream("GET", f"/v1/jobs/{job_id}/events", timeout=timeout) as r:
        assert r.status_code == 200
        assert r.headers["content-type"].startswith("text/event-stream")
        kind = None
        for line in r.iter_lines():
            if line.startswith("event:"):
                kind = line.split(":", 1)[1].strip()
            elif line.startswith("data:") and kind:
                events.append((kind, json.loads(line.split(":", 1)[1])))
                if kind == "end":
                    break
                kind = None
    return events


@pytest.mark.usefixtures("engine_ready")
def test_submit_run_succeed(db_url: str, tmp_path: Path) -> None:
    data = tmp_path / "data"
    env = runup_env(data, db_url, lease_seconds=5)
    api = Api(env, tmp_path / "api.log")
    workers: list[Worker] = []
    try:
        with api.client() as c:
            ids = []
            for i in range(3):
                # The last one also renders its PNG images.
                outputs = {"frames": [0, 0.05], "images": i == 2}
                r = c.post("/v1/jobs", json=tiny_scene(name=f"e2e-{i}", outputs=outputs),
                           headers={"Idempotency-Key": f"e2e-{i}"})
                assert r.status_code == 202, r.text
                ids.append(r.json()["id"])
        # Restart the API with the jobs still queued: nothing is lost.
        api.stop()
        api = Api(env, tmp_path / "api2.log")
        with api.client() as c:
            page = c.get("/v1/jobs").json()
            assert sorted(j["id"] for j in page["items"]) == sorted(ids)
            assert {j["state"] for j in page["items"]} == {"queued"}
            again = c.post("/v1/jobs", json=tiny_scene(name="e2e-0"),
                           headers={"Idempotency-Key": "e2e-0"})
            assert again.json()["id"] == ids[0]  # the key survived the restart

            # Two worker processes, as in the compose topology.
            workers = [Worker(env, tmp_path / f"worker{i}.log") for i in range(2)]
            events = read_events(c, ids[0])
            assert events[-1] == ("end", {"state": "succeeded", "error": None})
            states = [e[1]["state"] for e in events if e[0] == "progress"]
            assert states[-1] == "succeeded"
            for jid in ids:
                job = wait_final(c, jid, timeout=90)
                assert job["state"] == "succeeded", job
                assert job["attempt"] == 1 and job["progress"] == 1.0 and job["error"] is None
                assert job["started_at"] <= job["finished_at"]

            job = c.get(f"/v1/jobs/{ids[0]}").json()
            r = c.get(job["links"]["result"])
            assert r.status_code == 200 and r.headers["content-type"] == "application/x-hdf5"
            with h5py.File(io.BytesIO(r.content), "r") as h5:
                assert len(h5.keys()) > 0
            etag = r.headers["etag"]
            assert c.get(job["links"]["result"], headers={"If-None-Match": etag}).status_code \
                == 304
            part = c.get(job["links"]["result"], headers={"Range": "bytes=0-99"})
            assert part.status_code == 206 and part.content == r.content[:100]
            report = c.get(job["links"]["report"])
            assert report.status_code == 200 and isinstance(report.json(), dict)
            assert c.post(f"/v1/jobs/{ids[0]}/cancel").status_code == 409
            images = c.get(f"/v1/jobs/{ids[2]}").json()["links"]["images"]
            assert images, "the job rendered images"
            png = c.get(images[0])
            assert png.status_code == 200 and png.headers["content-type"] == "image/png"
            assert png.content.startswith(b"\x89PNG")
            assert c.get(f"/v1/jobs/{ids[2]}/images/nope.png").status_code == 404
            assert c.get("/v1/jobs/nope/result.h5").status_code == 404
            # Nothing but the published result stays in the job's directory.
            left = sorted(p.name for p in (data / "jobs" / ids[0]).iterdir())
            assert left == ["result"], left
    finally:
        for w in workers:
            w.stop()
        api.stop()
