"""Property-based fuzz of the OpenAPI schema (schemathesis) against a live server: no 5xx.

Bounded: a few dozen examples per operation, so it stays within seconds.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
import schemathesis
from hypothesis import HealthCheck, given, settings

from tests.service.harness import Api, runup_env


@pytest.fixture(scope="module")
def fuzz_api(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Api]:
    root: Path = tmp_path_factory.mktemp("fuzz")
    (root / "data").mkdir()
    env = runup_env(root / "data", upload_max_bytes=100_000, max_particles=200_000)
    server = Api(env, root / "api.log")
    try:
        yield server
    finally:
        server.stop()
        log = server.log()
        assert "Traceback" not in log, log  # no unhandled error, even one answered politely


def _operations(url: str) -> list:
    schema = schemathesis.openapi.from_url(url + "/openapi.json")
    ops = [result.ok() for result in schema.get_all_operations()]
    # The event stream of a job that never finishes (no workers here) would never end.
    return [op for op in ops if not op.path.endswith("/events")]


def test_no_server_errors(fuzz_api: Api) -> None:
    """Every operation, a bounded number of generated requests each, none answered 5xx."""
    ops = _operations(fuzz_api.url)
    assert len(ops) >= 10
    calls: list[int] = []
    for op in ops:

        @given(case=op.as_strategy())
        @settings(max_examples=25, deadline=None, derandomize=True, database=None,
                  suppress_health_check=list(HealthCheck))
        def check(case) -> None:  # noqa: ANN001 - a schemathesis Case
            response = case.call(base_url=fuzz_api.url, timeout=20)
            calls.append(response.status_code)
            assert response.status_code < 500, (case.method, case.formatted_path,
                                                response.text[:500])
            if response.status_code >= 400 and response.status_code != 405:
                ctype = {k.lower(): v for k, v in response.headers.items()}["content-type"]
                ctype = ctype[0] if isinstance(ctype, list) else ctype
                assert ctype.startswith("application/problem+json"), ctype

        check()
    assert len(calls) > 5 * len(ops)  # the fuzz really ran
    print(f"{len(calls)} requests, statuses {sorted(set(calls))}")
