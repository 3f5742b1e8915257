"""A finished job with a synthetic published result, for the page tests (no solver needed)."""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

from engine.output.inundation import InundationGrid
from engine.output.products import finish_outputs
from tests.output.conftest import write_result
from worker import jobdirs, leases
from worker.schema import SUCCEEDED
from worker.store import JobStore

SCENE = {
    "name": "page test <scene>",
    "dimensions": 2,
    "domain": {"min": [0, 0], "max": [2, 0.6]},
    "fluid": {"boxes": [{"min": [0, 0], "max": [0.6, 0.4]}]},
    "dx": 0.05,
    "duration": 1.0,
}


def make_finished_job(store: JobStore, jobs_dir: Path) -> str:
    """A succeeded job with a synthetic result published the way a worker does."""
    job = store.create_job(json.dumps(SCENE), name=SCENE["name"], duration=1.0).job
    claim = leases.claim_next(store.engine, "test-slot", 30.0)
    assert claim is not None and claim.job_id == job["id"]
    leases.heartbeat(store.engine, claim, 30.0, sim_time=0.5, step=10, eta_s=3.0)
    result = jobdirs.result_dir(jobs_dir, job["id"])
    result.mkdir(parents=True)
    h5 = write_result(result / "result.h5", 3)
    grid = InundationGrid(0.0, 2.0, 0.0, 0.5, 0.1, 0.0)
    grid.update(0.0, [[0.1, 0.1, 0.2], [0.3, 0.2, 0.1]], [[1, 0, 0], [1, 0, 0]], 0.05)
    observed = {
        "area": {"type": "Polygon", "coordinates": [[[0, 0], [1, 0], [1, 0.5], [0, 0.5], [0, 0]]]}
    }
    scene = SimpleNamespace(outputs=SimpleNamespace(images=True), observed=observed)
    out = finish_outputs(h5, result, scene=scene, inundation=grid, size=(320, 180))
    report = {
        # the shape engine.report writes
        "particles": {"fluid": 1234, "wall": 800, "total": 2034},
        "alpha": {"value": 0.0, "mode": "auto", "scores": {"0.0": 0.1}},
        "steps": 56,
        "wall_s": 7.5,
        "phases_s": {"ppe_solve": 4.0, "neighbours": 2.0, "output": 1.5},
        "outputs": out["report"],
    }
    (result / "report.json").write_text(json.dumps(report))
    assert leases.finish(store.engine, claim, SUCCEEDED)
    return job["id"]
