"""The HTML pages, rendered through the app without a browser or a solver: a job is moved
through the store by hand and given a synthetic published result."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from service.app import create_app
from service.settings import Settings
from tests.browser.fixtures import SCENE, make_finished_job
from worker import leases


@pytest.fixture
def client(tmp_path: Path):  # noqa: ANN201 - a TestClient
    settings = Settings(data_dir=tmp_path / "data", embedded_workers=0)
    with TestClient(create_app(settings)) as c:
        c.settings = settings  # type: ignore[attr-defined]
        yield c


def _finished_job(client: TestClient) -> str:
    return make_finished_job(client.app.state.store, client.settings.jobs_dir)


def test_job_list_and_form(client: TestClient) -> None:
    store = client.app.state.store
    done = _finished_job(client)  # first: a claim takes the oldest queued job
    queued = store.create_job(json.dumps(SCENE), name="queued one", duration=1.0).job
    r = client.get("/")
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/html")
    html = r.text
    assert "page test &lt;scene&gt;" in html  # escaped
    assert f'href="/jobs/{done}"' in html and f'href="/jobs/{queued["id"]}"' in html
    bars = re.findall(
        r'role="progressbar"[^>]*aria-valuenow="([\d.]+)"[^>]*data-job="(\w+)"', html, re.S
    )
    assert ("100", done) in bars and ("0", queued["id"]) in bars
    assert 'id="submit-form"' in html and "dam break 2-D" in html
    # no external resources: every src/href is local
    for url in re.findall(r'(?:src|href)="([^"]+)"', html):
        assert url.startswith("/"), url
    assert client.get("/static/runup.js").status_code == 200
    assert client.get("/static/runup.css").headers["content-type"].startswith("text/css")
    assert client.get("/static/../pages.py").status_code == 404


def test_job_page_shows_results(client: TestClient) -> None:
    job_id = _finished_job(client)
    r = client.get(f"/jobs/{job_id}")
    assert r.status_code == 200
    html = r.text
    imgs = re.findall(r'<img src="([^"]+)"', html)
    assert f"/v1/jobs/{job_id}/images/max_depth.png" in imgs
    assert f"/v1/jobs/{job_id}/images/frame_000.png" in imgs
    for src in set(imgs):
        got = client.get(src)
        assert got.status_code == 200 and got.content[:4] == b"\x89PNG"
    assert f'href="/v1/jobs/{job_id}/result.h5"' in html
    assert "Critical success index" in html and "Hit rate" in html
    assert "ppe_solve" in html and "particles fluid" in html and "1,234" in html
    assert "Wall time by phase" in html
    for name in ("result.xdmf", "inundation.geojson", "report.json"):
        assert f"/jobs/{job_id}/files/{name}" in html
        assert client.get(f"/jobs/{job_id}/files/{name}").status_code == 200
    assert client.get(f"/jobs/{job_id}/files/checkpoint.h5").status_code == 404
    assert client.get("/jobs/doesnotexist").status_code == 404


def test_running_job_page_follows_progress(client: TestClient) -> None:
    store = client.app.state.store
    job = store.create_job(json.dumps(SCENE), name="running", duration=2.0).job
    claim = leases.claim_next(store.engine, "slot", 30.0)
    assert claim is not None
    leases.heartbeat(store.engine, claim, 30.0, sim_time=0.5, step=10, eta_s=90.0)
    html = client.get(f"/jobs/{job['id']}").text
    assert 'aria-valuenow="25"' in html and 'id="cancel"' in html
    assert "1 min 30 s" in html
    assert "Downloads" not in html
