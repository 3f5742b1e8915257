"""Gauges, loads and levee failure through engine.run: their datasets in result.h5, their part
of report.json, and a run resumed from a checkpoint taken while the dam's timer ran equals the
uninterrupted one."""

import json

import h5py
import numpy as np
import pytest

import engine
from tests.resume import stopped_and_resumed

from .probe_scenes import levee

NAMES = {"gauges": ["time", "eta", "depth", "velocity", "at"],
         "loads": ["time", "force", "moment", "centre"],
         "levee_failure": ["breach_time", "breach_centre", "breach_structure",
                           "breach_particles", "breach_pressure"]}


def scene() -> dict:
    sc = levee(600.0, 0.05, gauges={"points": [{"name": "lake", "at": [0.04]},
                                               {"name": "behind", "at": [0.12]}],
                                    "interval": 0.01},
               loads={"targets": ["dam", "+x"], "interval": 0.01}).model_dump(mode="json")
    sc.update(duration=0.1, outputs={"frames": [0.0, 0.1], "images": False})
    return sc


def test_run_writes_and_resumes_the_effects(tmp_path) -> None:
    whole = engine.run(scene(), tmp_path / "whole", checkpoint_path=tmp_path / "a.ckpt",
                       checkpoint_every=10)
    with h5py.File(whole.files["result.h5"]) as f:
        for name, datasets in NAMES.items():
            assert sorted(f[f"effects/{name}"]) == sorted(datasets)
        n = f["effects/gauges/time"].shape[0]
        assert n == pytest.approx(11, abs=1)
        assert f["effects/gauges/eta"].shape == (n, 2)
        assert f["effects/gauges/velocity"].shape == (n, 2, 1)
        assert f["effects/loads/force"].shape[1:] == (2, 2)
        assert f["effects/levee_failure/breach_time"][:] == pytest.approx([0.052])
        assert f["diagnostics/levee_breaches"][-1] == 1.0
        # The lake drains through the breach; the floor behind the dam wets.
        eta = f["effects/gauges/eta"][:]
        assert eta[0, 0] == pytest.approx(0.08, rel=1e-12) and eta[-1, 0] < 0.078  # 0.0751
        assert eta[0, 1] == 0.0 and eta[-1, 1] > 0.0
    report = json.loads((tmp_path / "whole" / "report.json").read_text())
    assert {"gauges", "loads", "levee_failure"} <= set(report["phases_s"])
    fx = report["effects"]
    assert [g["name"] for g in fx["gauges"]["gauges"]] == ["lake", "behind"]
    assert [t["name"] for t in fx["loads"]["targets"]] == ["dam", "+x"]
    assert fx["levee_failure"]["breaches"][0]["patch"] == "0,0:-x"

    # stopped after the checkpoint at step 20, before the break
    resumed = stopped_and_resumed(scene(), tmp_path / "part", stop_after=20)
    with h5py.File(whole.files["result.h5"]) as a, h5py.File(resumed.files["result.h5"]) as b:
        for name, datasets in NAMES.items():
            for d in datasets:
                np.testing.assert_array_equal(a[f"effects/{name}/{d}"][:],
                                              b[f"effects/{name}/{d}"][:])
        np.testing.assert_array_equal(a["frames/1/kind"][:], b["frames/1/kind"][:])


def test_sampling_and_an_unbroken_levee_leave_the_flow_unchanged(tmp_path) -> None:
    # Gauges and loads only read; a levee that never breaks changes no particle: the frames
    # are bit-identical to those of the same scene without the effects.
    plain = levee(1e6, 0.0).model_dump(mode="json")
    plain.update(duration=0.04, outputs={"frames": [0.0, 0.02, 0.04], "images": False})
    watched = json.loads(json.dumps(plain))
    watched["effects"].update(gauges={"points": [{"name": "lake", "at": [0.04]}]},
                              loads={"targets": ["dam", "-y"]})
    plain["effects"] = {}
    plain["obstacles"]["boxes"][0]["breakable"] = None
    files = [engine.run(sc, tmp_path / str(k)).files["result.h5"]
             for k, sc in enumerate((plain, watched))]
    with h5py.File(files[0]) as a, h5py.File(files[1]) as b:
        assert "effects" not in a and sorted(b["effects"]) == ["gauges", "levee_failure",
                                                              "loads"]
        for k in ("0", "1", "2"):
            for name in ("position", "velocity", "pressure", "kind"):
                np.testing.assert_array_equal(a[f"frames/{k}/{name}"][:],
                                              b[f"frames/{k}/{name}"][:])
