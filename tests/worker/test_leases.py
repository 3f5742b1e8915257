"""The job store and leases on real SQLite and PostgreSQL: claim, heartbeat, expiry."""

from __future__ import annotations

import json
import threading
import time

from worker.leases import claim_next, finish, heartbeat, release, requeue_expired
from worker.schema import CANCELLED, FAILED, QUEUED, RUNNING, SUCCEEDED
from worker.store import IdempotencyConflict, JobStore

SCENE = json.dumps({"name": "t"})


def _store(url: str) -> JobStore:
    return JobStore.from_url(url)


def _add(store: JobStore, n: int = 1, max_attempts: int = 3) -> list[str]:
    return [
        store.create_job(SCENE, name="t", duration=1.0, max_attempts=max_attempts).job["id"]
        for _ in range(n)
    ]


def test_claim_is_oldest_first_and_exclusive(db_url: str) -> None:
    store = _store(db_url)
    ids = _add(store, 3)
    claims = [claim_next(store.engine, f"w{i}", 30) for i in range(4)]
    assert [c.job_id for c in claims[:3]] == ids
    assert claims[3] is None
    job = store.get_job(ids[0])
    assert job["state"] == RUNNING and job["attempt"] == 1 and job["lease_owner"] == "w0"
    store.dispose()


def test_concurrent_claims_never_share_a_job(db_url: str) -> None:
    store = _store(db_url)
    ids = set(_add(store, 30))
    taken: list[str] = []
    lock = threading.Lock()

    def grab(name: str) -> None:
        while True:
            c = claim_next(store.engine, name, 30)
            if c is None:
                return
            with lock:
                taken.append(c.job_id)

    threads = [threading.Thread(target=grab, args=(f"w{i}",)) for i in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sorted(taken) == sorted(ids)  # each exactly once
    store.dispose()


def test_heartbeat_renews_and_reports_cancel(db_url: str) -> None:
    store = _store(db_url)
    (jid,) = _add(store)
    claim = claim_next(store.engine, "w", 0.5)
    beat = heartbeat(store.engine, claim, 30, sim_time=0.5, step=7, eta_s=3.0)
    assert beat.held and not beat.cancel_requested
    job = store.get_job(jid)
    assert job["sim_time"] == 0.5 and job["step"] == 7 and job["eta_s"] == 3.0
    assert store.request_cancel(jid) == RUNNING  # the worker does the stopping
    assert heartbeat(store.engine, claim, 30).cancel_requested
    assert finish(store.engine, claim, CANCELLED)
    assert store.request_cancel(jid) == CANCELLED
    store.dispose()


def test_cancel_of_queued_job_is_immediate(db_url: str) -> None:
    store = _store(db_url)
    (jid,) = _add(store)
    assert store.request_cancel(jid) == CANCELLED
    assert claim_next(store.engine, "w", 30) is None
    assert store.request_cancel("nope") is None
    store.dispose()


def test_expired_lease_requeues_then_fails_after_max_attempts(db_url: str) -> None:
    store = _store(db_url)
    (jid,) = _add(store, max_attempts=2)
    first = claim_next(store.engine, "w1", 0.05)
    time.sleep(0.1)
    assert requeue_expired(store.engine) == 1
    job = store.get_job(jid)
    assert job["state"] == QUEUED and job["attempt"] == 1 and "lease expired" in job["error"]
    # The old owner lost it: its writes are refused.
    assert not heartbeat(store.engine, first, 30).held
    assert not finish(store.engine, first, SUCCEEDED)
    second = claim_next(store.engine, "w2", 0.05)
    assert second.attempt == 2
    time.sleep(0.1)
    requeue_expired(store.engine)
    job = store.get_job(jid)
    assert job["state"] == FAILED and "lease expired" in job["error"]
    assert job["finished_at"] is not None
    store.dispose()


def test_release_on_shutdown_does_not_count_an_attempt(db_url: str) -> None:
    store = _store(db_url)
    (jid,) = _add(store, max_attempts=1)
    claim = claim_next(store.engine, "w", 30)
    assert release(store.engine, claim, "worker shut down", count_attempt=False)
    job = store.get_job(jid)
    assert job["state"] == QUEUED and job["attempt"] == 0
    claim = claim_next(store.engine, "w", 30)
    assert release(store.engine, claim, "solver died", count_attempt=True)
    job = store.get_job(jid)
    assert job["state"] == FAILED and "solver died" in job["error"]
    store.dispose()


def test_idempotency_key(db_url: str) -> None:
    store = _store(db_url)
    a = store.create_job(SCENE, name="t", duration=1, idempotency_key="k", request_hash="h1")
    b = store.create_job(SCENE, name="t", duration=1, idempotency_key="k", request_hash="h1")
    assert a.created and not b.created and a.job["id"] == b.job["id"]
    other = store.create_job(SCENE, name="t", duration=1, owner="o2", idempotency_key="k",
                             request_hash="h1")
    assert other.created and other.job["id"] != a.job["id"]  # keys are per owner
    try:
        store.create_job(SCENE, name="t", duration=1, idempotency_key="k", request_hash="h2")
    except IdempotencyConflict:
        pass
    else:
        raise AssertionError("a reused key with another body must be refused")
    store.dispose()


def test_list_pagination_and_owner(db_url: str) -> None:
    store = _store(db_url)
    for i in range(5):
        store.create_job(SCENE, name=f"j{i}", duration=1, owner="a" if i % 2 else "b")
    page, total = store.list_jobs(owner="b", limit=2)
    assert total == 3 and len(page) == 2
    page2, _ = store.list_jobs(owner="b", limit=2, offset=2)
    assert len(page2) == 1 and {j["id"] for j in page}.isdisjoint({page2[0]["id"]})
    assert store.count_by_state() == {QUEUED: 5}
    store.dispose()
