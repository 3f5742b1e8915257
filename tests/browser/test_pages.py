"""The pages in headless Chromium against the real server (`runup serve` with its embedded
worker) on a free loopback port.

- test_results_page_in_browser: a finished job with a synthetic result (no solver needed):
  the job page's images load, result.h5 downloads.
- test_submit_follow_and_download: the whole path with the real engine: start a small job from
  the form, watch its bar reach 100 %, open its page, see the images, download result.h5.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
ROOT = Path(__file__).resolve().parents[2]
JOB_TIMEOUT_S = float(os.environ.get("RUNUP_BROWSER_JOB_TIMEOUT", "600"))

pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(
        not Path(CHROMIUM).exists(), reason=f"Debian's chromium ({CHROMIUM}) is not installed"
    ),
]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    def __init__(self, data_dir: Path, workers: int) -> None:
        self.data_dir = data_dir
        self.port = _free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.log = (data_dir.parent / f"server-{self.port}.log").open("w")
        env = dict(os.environ, PYTHONPATH=str(ROOT), RUNUP_API_KEYS="")
        env.pop("RUNUP_DATABASE_URL", None)
        # Its own session, so teardown can stop the server and its worker children together.
        self.proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "service",
                "serve",
                "--host",
                "127.0.0.1",
                "--port",
                str(self.port),
                "--workers",
                str(workers),
                "--data-dir",
                str(data_dir),
            ],
            cwd=ROOT,
            env=env,
            stdout=self.log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"the server exited ({self.proc.returncode}):\n{self.logs()}")
            try:
                if httpx.get(self.url + "/healthz", timeout=1).status_code == 200:
                    return
            except httpx.HTTPError:
                pass
            time.sleep(0.2)
        self.stop()
        raise RuntimeError(f"the server did not come up:\n{self.logs()}")

    def logs(self) -> str:
        self.log.flush()
        return (self.data_dir.parent / f"server-{self.port}.log").read_text()[-4000:]

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)  # uvicorn shuts down and stops its workers
            try:
                self.proc.wait(30)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait(10)
        self.log.close()


@pytest.fixture
def browser() -> Iterator:  # noqa: ANN201
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        try:
            yield b
        finally:
            b.close()


def _page(browser, downloads: Path):  # noqa: ANN001, ANN202 - playwright objects
    ctx = browser.new_context(accept_downloads=True, viewport={"width": 1280, "height": 900})
    page = ctx.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    # Every request must stay on the server: the pages may not need any CDN.
    page.on(
        "request",
        lambda r: (
            None
            if r.url.startswith("http://127.0.0.1")
            else errors.append(f"external request {r.url}")
        ),
    )
    return page, errors


def _images_loaded(page) -> list[dict]:  # noqa: ANN001
    page.wait_for_function(
        "() => Array.from(document.images).every(i => i.complete)", timeout=30_000
    )
    return page.eval_on_selector_all(
        "img", "els => els.map(i => ({src: i.src, w: i.naturalWidth, h: i.naturalHeight}))"
    )


def _download_h5(page, dest: Path) -> Path:  # noqa: ANN001
    with page.expect_download() as info:
        page.click("#download-h5")
    path = dest / "downloaded.h5"
    info.value.save_as(path)
    assert path.read_bytes()[:8] == b"\x89HDF\r\n\x1a\n"
    return path


def test_results_page_in_browser(browser, tmp_path: Path) -> None:  # noqa: ANN001
    from tests.browser.fixtures import make_finished_job
    from worker.store import JobStore

    data = tmp_path / "data"
    server = Server(data, workers=0)
    try:
        store = JobStore.from_url(f"sqlite:///{(data / 'runup.db').resolve()}")
        try:
            job_id = make_finished_job(store, data / "jobs")
        finally:
            store.dispose()
        page, errors = _page(browser, tmp_path)
        page.goto(server.url + "/")
        bar = page.locator(f'.bar[data-job="{job_id}"]')
        assert bar.get_attribute("aria-valuenow") == "100"
        page.click(f'a[href="/jobs/{job_id}"]')
        page.wait_for_url(f"**/jobs/{job_id}")
        imgs = _images_loaded(page)
        assert len(imgs) >= 3 and all(i["w"] > 0 for i in imgs), imgs
        assert page.locator("#scores").is_visible()
        page.screenshot(path=str(tmp_path / "job_page.png"), full_page=True)
        _download_h5(page, tmp_path)
        assert not errors, errors
    finally:
        server.stop()


def test_live_progress_of_many_jobs(browser, tmp_path: Path) -> None:  # noqa: ANN001
    """Six running jobs on one list: more than a browser's connection budget for event
    streams, so some stream and the rest are polled; every bar must follow its job."""
    from tests.browser.fixtures import SCENE
    from worker import leases
    from worker.schema import SUCCEEDED
    from worker.store import JobStore

    data = tmp_path / "data"
    server = Server(data, workers=0)
    store = JobStore.from_url(f"sqlite:///{(data / 'runup.db').resolve()}")
    try:
        claims = []
        for k in range(6):
            store.create_job(json.dumps(SCENE), name=f"live {k}", duration=2.0)
            claim = leases.claim_next(store.engine, f"slot-{k}", 60.0)
            leases.heartbeat(store.engine, claim, 60.0, sim_time=0.2, step=1, eta_s=10.0)
            claims.append(claim)
        page, errors = _page(browser, tmp_path)
        page.goto(server.url + "/")
        bars = page.locator("#jobs .bar")
        assert bars.count() == 6
        for claim in claims:
            leases.heartbeat(store.engine, claim, 60.0, sim_time=1.0, step=5, eta_s=5.0)
        for claim in claims:
            page.wait_for_selector(
                f'.bar[data-job="{claim.job_id}"][aria-valuenow="50"]', timeout=15_000
            )
        for claim in claims:
            assert leases.finish(store.engine, claim, SUCCEEDED)
        for claim in claims:
            page.wait_for_selector(
                f'tr[data-job="{claim.job_id}"] .state-succeeded', timeout=15_000
            )
            assert page.get_attribute(f'.bar[data-job="{claim.job_id}"]', "aria-valuenow") == "100"
        assert not errors, errors
    finally:
        store.dispose()
        server.stop()


def test_submit_follow_and_download(browser, tmp_path: Path) -> None:  # noqa: ANN001
    server = Server(tmp_path / "data", workers=1)
    try:
        page, errors = _page(browser, tmp_path)
        page.goto(server.url + "/")
        scene = json.loads(page.input_value("#scene"))
        scene["name"] = "browser test job"
        page.fill("#scene", json.dumps(scene, indent=2))
        page.click("#submit")
        page.wait_for_selector("#jobs tbody tr a.job-link:text('browser test job')")
        row = page.locator("#jobs tbody tr", has_text="browser test job")
        job_id = row.get_attribute("data-job")
        bar = row.locator(".bar")
        seen: list[float] = []
        deadline = time.monotonic() + JOB_TIMEOUT_S
        while time.monotonic() < deadline:
            seen.append(float(bar.get_attribute("aria-valuenow")))
            state = row.locator('[data-role="state"]').inner_text()
            if state in ("failed", "cancelled"):
                job = httpx.get(f"{server.url}/v1/jobs/{job_id}").json()
                pytest.fail(f"the job {state}: {job.get('error')}\n{server.logs()}")
            if state == "succeeded" and seen[-1] == 100:
                break
            time.sleep(0.25)
        else:
            pytest.fail(f"the job did not finish within {JOB_TIMEOUT_S} s\n{server.logs()}")
        assert seen == sorted(seen), "the progress bar went backwards"
        page.click(f'#jobs a[href="/jobs/{job_id}"]')
        page.wait_for_url(f"**/jobs/{job_id}")
        imgs = _images_loaded(page)
        assert imgs, "the job page shows no images"
        assert all(i["w"] > 0 for i in imgs), imgs
        page.screenshot(path=str(tmp_path / "job_page.png"), full_page=True)
        _download_h5(page, tmp_path)
        assert not errors, errors
    finally:
        server.stop()
