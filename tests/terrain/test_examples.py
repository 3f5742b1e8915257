"""The demo terrain, the Monai Valley scene and the `runup terrain` commands."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from engine.scene import load_scene
from engine.terrain import monai
from engine.terrain.commands import main as terrain_main
from engine.terrain.demo import SHORE, write_demo, write_demo_stl
from engine.terrain.model import build_terrain_model, estimate_terrain_particles
from engine.terrain.stl import read_stl
from tests.terrain.test_model import _check_full_support

REPO = Path(__file__).resolve().parents[2]


def test_small_demo_model(tmp_path: Path) -> None:
    scene = load_scene(write_demo(tmp_path, "small").read_text())
    model = build_terrain_model(scene)
    n = len(model.fluid) + len(model.wall) + sum(len(v) for v in model.structure_walls.values())
    assert 1000 < len(model.fluid) < 5000 and n < 15000
    # Water only in the bay (seaward of the shoreline), still water at z = 0.
    assert model.fluid[:, 0].max() < SHORE * 0.5
    assert model.fluid[:, 2].max() < 0.0
    assert set(model.structure_walls) == {"levee_seaward", "levee_landward"}
    for pts in model.structure_walls.values():
        assert len(pts) > 100
        assert pts[:, 2].max() > 10.0  # the crest stands ~10 m above the plain
    _check_full_support(model, scene.wall_layers)


def test_committed_demo_scene_builds() -> None:
    scene = load_scene((REPO / "examples" / "taro_demo.json").read_text())
    model = build_terrain_model(scene)
    total = len(model.fluid) + len(model.wall) + sum(map(len, model.structure_walls.values()))
    assert 20_000 < total < 60_000
    nf, nw = estimate_terrain_particles(scene)
    assert nf >= len(model.fluid) and nw >= len(model.wall)


def test_baked_levee_stl(tmp_path: Path) -> None:
    stl = write_demo_stl(tmp_path / "baked.stl", "small")
    mesh = read_stl(stl)
    # The levee crest (13 m) is in the ground now, on the 2 m fine grid.
    assert mesh.bounds[1][2] > 12.9
    data = json.loads((REPO / "examples" / "taro_demo.json").read_text())
    data.update(structures=[], terrain={"stl": str(stl)})
    data["domain"]["max"][:2] = [240.0, 160.0]
    model = build_terrain_model(load_scene(data))
    assert len(model.fluid) > 1000


needs_monai = pytest.mark.skipif(
    not monai.bathymetry_path().is_file(), reason="shared validation data not beside the checkout"
)


@needs_monai
def test_monai_grid_is_elevation() -> None:
    g = monai.read_monai_grid()
    assert g.z.shape == (393, 244) and g.cell == 0.014
    assert g.z[0, 0] == pytest.approx(-0.13535)  # deepest at the wave-maker side
    assert g.z.max() == pytest.approx(0.125)  # land, up the valley


@needs_monai
def test_monai_scene(tmp_path: Path) -> None:
    scene_path = monai.write_monai(tmp_path, dx=0.05, cell=0.056)
    scene = load_scene(scene_path.read_text())
    model = build_terrain_model(scene)
    assert 5000 < len(model.fluid) < 15000
    assert model.fluid[:, 2].max() < 0.0
    ground = model.height_at(model.fluid[:, 0], model.fluid[:, 1])
    assert np.all(model.fluid[:, 2] > ground)
    side = json.loads((tmp_path / "monai_valley" / "terrain.meta.json").read_text())
    assert "depth" in side["note"]


def test_validation_dir_override(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setenv("RUNUP_VALIDATION_DIR", str(tmp_path))
    assert monai.bathymetry_path() == tmp_path / "monai_valley" / monai.BATHYMETRY
    with pytest.raises(Exception, match="RUNUP_VALIDATION_DIR"):
        monai.read_monai_grid()


def test_terrain_commands(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pts = tmp_path / "pts.xyz"
    X, Y = np.meshgrid(np.arange(0, 10.1, 1.0), np.arange(0, 6.1, 1.0), indexing="ij")
    np.savetxt(pts, np.c_[X.ravel(), Y.ravel(), 0.1 * X.ravel()])
    out = tmp_path / "t.stl"
    rc = terrain_main(["build", str(pts), "--out", str(out), "--cell", "1",
                       "--fine-region", "a:2,2,5,4:0.5"])  # fmt: skip
    assert rc == 0 and out.is_file() and (tmp_path / "t.meta.json").is_file()
    assert "fine region a at 0.5" in capsys.readouterr().out
    assert terrain_main(["inspect", str(out)]) == 0
    assert json.loads(capsys.readouterr().out)["checks"]["kind"] == "height field"
    bad = tmp_path / "bad.stl"
    bad.write_bytes(b"")
    assert terrain_main(["inspect", str(bad)]) == 2
    assert "empty file" in capsys.readouterr().err
    assert terrain_main(["build", str(pts), "--out", str(out), "--fine-region", "oops"]) == 2
