"""alpha = "auto": the calibration is cached per tank and per engine source."""

import json

import pytest

from engine import alpha
from engine.scene import Scene
from tests.engine.conftest import tank


@pytest.fixture
def cache_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("RUNUP_CACHE_DIR", str(tmp_path))
    return tmp_path


def _scene() -> Scene:
    return Scene.model_validate(tank(2, dx=0.005, alpha="auto"))


def _key() -> str:
    scene = _scene()
    return alpha.cache_key(alpha.tank_scene(scene, alpha.nominal_dt(scene)))


def test_a_choice_of_this_engine_is_reused(cache_dir):
    planted = {"alpha": 0.2, "scores": {"0.2": 0.001}}
    (cache_dir / "alpha.json").write_text(json.dumps({_key(): planted}))
    choice = alpha.calibrate_alpha(_scene())
    assert (choice.alpha, choice.scores, choice.cached) == (0.2, {"0.2": 0.001}, True)


def test_a_choice_of_another_engine_is_not_reused_and_is_dropped(cache_dir, monkeypatch):
    with monkeypatch.context() as older:
        older.setattr(alpha, "engine_digest", lambda: "an-older-engine")
        stale = _key()
    (cache_dir / "alpha.json").write_text(json.dumps({stale: {"alpha": 0.2, "scores": {}}}))
    choice = alpha.calibrate_alpha(_scene())
    assert not choice.cached
    assert set(choice.scores) == {str(a) for a in alpha.CANDIDATES}
    cache = json.loads((cache_dir / "alpha.json").read_text())
    assert set(cache) == {_key()}  # the stale choice is dropped
    assert cache[_key()]["alpha"] == choice.alpha


def test_the_key_follows_the_tank_settings():
    base = _scene()
    other = Scene.model_validate(tank(2, dx=0.005, alpha="auto", solver={"rtol": 1e-8}))
    dt = alpha.nominal_dt(base)
    assert alpha.cache_key(alpha.tank_scene(base, dt)) != alpha.cache_key(
        alpha.tank_scene(other, dt))
    assert alpha.cache_key(alpha.tank_scene(base, dt)) != alpha.cache_key(
        alpha.tank_scene(base, dt / 2))
