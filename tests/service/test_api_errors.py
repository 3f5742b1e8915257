"""Bad input over real HTTP: the right problem+json, a healthy service, nothing half-written."""

from __future__ import annotations

from pathlib import Path

import httpx

from tests.service.harness import Api, runup_env
from tests.service.stl import nan_stl, plane_stl
from tests.worker.fixtures import tiny_scene

PROBLEM = "application/problem+json"


def _stored_files(data_dir: Path) -> list[Path]:
    return [p for p in (data_dir / "terrains").rglob("*") if p.is_file()]


def _assert_problem(r: httpx.Response, status: int) -> dict:
    assert r.status_code == status, r.text
    assert r.headers["content-type"].startswith(PROBLEM)
    body = r.json()
    assert body["status"] == status and "title" in body
    assert "Traceback" not in r.text
    return body


def test_uploads(api: Api, data_dir: Path) -> None:
    with api.client() as c:
        # Too large, announced by Content-Length: refused before the body is read.
        big = b"\0" * 300_000
        _assert_problem(c.post("/v1/terrains", files={"file": ("big.stl", big)}), 413)
        # Too large, streamed without a length: refused at the limit.
        chunks = (b"\0" * 50_000 for _ in range(8))
        r = c.post(
            "/v1/terrains", content=chunks, headers={"content-type": "application/octet-stream"}
        )
        _assert_problem(r, 413)
        # Not an STL at all; a broken STL; a wrong content type.
        _assert_problem(c.post("/v1/terrains", files={"file": ("x.stl", b"hello")}), 415)
        body = _assert_problem(c.post("/v1/terrains", files={"file": ("n.stl", nan_stl())}), 422)
        assert body["detail"]
        _assert_problem(
            c.post("/v1/terrains", content=b"{}", headers={"content-type": "application/json"}), 415
        )
        _assert_problem(c.post("/v1/terrains", files={"other": ("p.stl", plane_stl())}), 422)
        assert _stored_files(data_dir) == []  # nothing half-written kept

        r = c.post("/v1/terrains", files={"file": ("plane.stl", plane_stl())})
        assert r.status_code == 201, r.text
        t = r.json()
        assert t["triangles"] == 2 and t["bounds"]["max"][0] == 1.0
        assert r.headers["location"] == f"/v1/terrains/{t['id']}"
        assert c.get(f"/v1/terrains/{t['id']}").json()["id"] == t["id"]
        _assert_problem(c.get("/v1/terrains/nope"), 404)
        assert [p.name for p in _stored_files(data_dir)] == [f"{t['id']}.stl"]

        # A scene names the uploaded terrain by its id; the job runs on the stored file.
        scene = tiny_scene(dimensions=3, domain={"min": [0, 0, -0.1], "max": [1, 1, 0.5]},
                           fluid={"boxes": []}, terrain={"stl": t["id"]},
                           still_water_level=0.2, dx=0.1, duration=0.1,
                           outputs={"frames": [], "images": False})
        r = c.post("/v1/jobs", json=scene)
        assert r.status_code == 202, r.text
        job = c.get(r.headers["location"]).json()
        assert job["scene"]["terrain"]["stl"] == t["id"]
        body = _assert_problem(c.post("/v1/jobs", json={**scene, "terrain": {
            "stl": "/etc/passwd"}}), 422)
        assert body["field"] == "terrain.stl"
        assert c.get("/healthz").json()["status"] == "ok"


def test_scene_errors_name_the_field(api: Api) -> None:
    with api.client() as c:
        cases = {
            "dx": tiny_scene(dx=-1),
            "fluid.boxes[0]": tiny_scene(fluid={"boxes": [{"min": [0, 0], "max": [0.5, 0.05]}]}),
            "domain.max": tiny_scene(domain={"min": [0, 0], "max": [0.1, "x"]}),
            "duration": tiny_scene(duration=1e6, outputs={"frames": [], "images": False}),
            "terrain.stl": tiny_scene(
                dimensions=3,
                domain={"min": [0, 0, 0], "max": [1, 1, 1]},
                fluid={"boxes": []},
                terrain={"stl": "no-such-id"},
                still_water_level=0.5,
            ),
            "nonsense": {**tiny_scene(), "nonsense": 1},
            # Over the API an inflow record comes inline, never as a path on the server.
            "effects.inflow.file": tiny_scene(effects={"inflow": {
                "side": "-x", "file": "/etc/passwd"}}),
        }
        for field, scene in cases.items():
            body = _assert_problem(c.post("/v1/jobs", json=scene), 422)
            assert body["field"].startswith(field), (field, body)
            assert field in body["detail"] or body["field"] in body["detail"]
        # The particle limit (100 000 in this server) names dx.
        body = _assert_problem(c.post("/v1/jobs", json=tiny_scene(dx=0.0001)), 422)
        assert body["field"] == "dx" and "particles" in body["detail"]
        # Not JSON at all.
        _assert_problem(
            c.post("/v1/jobs", content=b"{not json", headers={"content-type": "application/json"}),
            422,
        )
        assert c.get("/v1/jobs").json()["total"] == 0  # nothing was queued
        assert c.get("/healthz").status_code == 200


def test_jobs_resource(api: Api) -> None:
    with api.client() as c:
        _assert_problem(c.get("/v1/jobs/0123"), 404)
        _assert_problem(c.post("/v1/jobs/0123/cancel"), 404)
        _assert_problem(c.get("/v1/jobs/0123/result.h5"), 404)

        r = c.post("/v1/jobs", json=tiny_scene(name="first"), headers={"Idempotency-Key": "k1"})
        assert r.status_code == 202 and r.headers["location"] == f"/v1/jobs/{r.json()['id']}"
        job = r.json()
        assert job["state"] == "queued" and job["attempt"] == 0
        again = c.post("/v1/jobs", json=tiny_scene(name="first"), headers={"Idempotency-Key": "k1"})
        assert again.status_code == 202 and again.json()["id"] == job["id"]
        assert again.headers["idempotent-replayed"] == "true"
        _assert_problem(
            c.post("/v1/jobs", json=tiny_scene(name="other"), headers={"Idempotency-Key": "k1"}),
            422,
        )

        for i in range(4):
            assert c.post("/v1/jobs", json=tiny_scene(name=f"j{i}")).status_code == 202
        page = c.get("/v1/jobs", params={"limit": 2}).json()
        assert page["total"] == 5 and len(page["items"]) == 2 and page["next"]
        names = [j["name"] for j in page["items"]] + [
            j["name"] for j in c.get(page["next"]).json()["items"]
        ]
        assert names == ["j3", "j2", "j1", "j0"]
        _assert_problem(c.get("/v1/jobs", params={"limit": 0}), 422)

        assert c.get(f"/v1/jobs/{job['id']}").json()["scene"]["name"] == "first"
        _assert_problem(c.get(f"/v1/jobs/{job['id']}/report"), 409)  # no result yet
        r = c.post(f"/v1/jobs/{job['id']}/cancel")
        assert r.status_code == 202 and r.json()["state"] == "cancelled"
        body = _assert_problem(c.post(f"/v1/jobs/{job['id']}/cancel"), 409)
        assert body["state"] == "cancelled"

        est = c.post("/v1/estimates", json=tiny_scene()).json()
        assert 100 < est["particles"] < 2000 and est["within_limits"]
        assert 0 < est["active_particles"] <= est["particles"] and est["flowing"]
        assert est["error_band"]["case"] == "dam_break_2d"  # half a tank of water falls
        metrics = c.get("/metrics").text
        assert 'runup_jobs{state="cancelled"} 1' in metrics
        assert 'runup_jobs{state="queued"} 4' in metrics


def test_api_keys(data_dir: Path, tmp_path: Path) -> None:
    env = runup_env(data_dir, api_keys="alpha-key,beta-key")
    server = Api(env, tmp_path / "api-keys.log")
    try:
        with server.client() as anon:
            assert anon.get("/healthz").status_code == 200  # open
            _assert_problem(anon.get("/v1/jobs"), 401)
            _assert_problem(anon.get("/metrics"), 401)
            _assert_problem(anon.get("/v1/jobs", headers={"X-API-Key": "wrong"}), 403)
        with (
            server.client(headers={"X-API-Key": "alpha-key"}) as a,
            server.client(headers={"X-API-Key": "beta-key"}) as b,
        ):
            job = a.post("/v1/jobs", json=tiny_scene()).json()
            assert a.get(f"/v1/jobs/{job['id']}").status_code == 200
            _assert_problem(b.get(f"/v1/jobs/{job['id']}"), 404)  # another key's job
            _assert_problem(b.post(f"/v1/jobs/{job['id']}/cancel"), 404)
            assert a.get("/v1/jobs").json()["total"] == 1
            assert b.get("/v1/jobs").json()["total"] == 0
            # The same Idempotency-Key under two keys makes two jobs.
            ja = a.post("/v1/jobs", json=tiny_scene(), headers={"Idempotency-Key": "x"}).json()
            jb = b.post("/v1/jobs", json=tiny_scene(), headers={"Idempotency-Key": "x"}).json()
            assert ja["id"] != jb["id"]
            assert b.get("/openapi.json").status_code == 200
    finally:
        server.stop()
