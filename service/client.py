"""A thin HTTP client for `runup submit` and `runup status`."""

from __future__ import annotations

import json
import time
from typing import Any

import httpx


class ApiError(RuntimeError):
    def __init__(self, response: httpx.Response) -> None:
        try:
            body = response.json()
            detail = body.get("detail") or body.get("title")
        except ValueError:
            detail = response.text[:200]
        super().__init__(f"HTTP {response.status_code}: {detail}")
        self.status = response.status_code


class Client:
    def __init__(self, url: str, api_key: str | None = None, timeout: float = 30.0) -> None:
        headers = {"X-API-Key": api_key} if api_key else {}
        self.http = httpx.Client(base_url=url.rstrip("/"), headers=headers, timeout=timeout)

    def _check(self, r: httpx.Response) -> Any:
        if r.status_code >= 400:
            raise ApiError(r)
        return r.json()

    def submit(self, scene: dict[str, Any], idempotency_key: str | None = None) -> dict:
        headers = {"Idempotency-Key": idempotency_key} if idempotency_key else {}
        return self._check(self.http.post("/v1/jobs", json=scene, headers=headers))

    def job(self, job_id: str) -> dict:
        return self._check(self.http.get(f"/v1/jobs/{job_id}"))

    def jobs(self, limit: int = 20) -> dict:
        return self._check(self.http.get("/v1/jobs", params={"limit": limit}))

    def cancel(self, job_id: str) -> dict:
        return self._check(self.http.post(f"/v1/jobs/{job_id}/cancel"))

    def wait(self, job_id: str, poll: float = 1.0, on_update: Any = None) -> dict:
        while True:
            job = self.job(job_id)
            if on_update:
                on_update(job)
            if job["state"] in ("succeeded", "failed", "cancelled"):
                return job
            time.sleep(poll)

    def download(self, path: str, dest: str) -> None:
        with self.http.stream("GET", path) as r:
            if r.status_code >= 400:
                r.read()
                raise ApiError(r)
            with open(dest, "wb") as f:
                for chunk in r.iter_bytes():
                    f.write(chunk)


def load_json(path: str) -> dict[str, Any]:
    with open(path) as f:
        return json.load(f)
