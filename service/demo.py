"""Preloading the demo terrain, so a newcomer can run a job from the browser at once.

`engine.terrain.demo.write_demo` writes the demo's STL files (ground and two levees) and a
scene that refers to them. Here they become uploaded terrains (owner "": visible to every
API key), and the scene, with their ids in place of the paths, is saved as
DATA_DIR/demo-scene.json (app.state.demo_scene), ready to POST to /v1/jobs.
"""

from __future__ import annotations

import json
import logging
import shutil
import tempfile
from pathlib import Path
from typing import Any

from service.settings import Settings
from service.terrain_check import inspect_terrain
from worker.store import JobStore, new_id

log = logging.getLogger("runup.api")

DEMO_PREFIX = "demo-"
SCENE_FILE = "demo-scene.json"


def demo_scene_path(settings: Settings) -> Path:
    return settings.data_dir / SCENE_FILE


def load_demo_scene(settings: Settings) -> dict[str, Any] | None:
    path = demo_scene_path(settings)
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def _register(store: JobStore, settings: Settings, src: Path, name: str) -> str:
    filename = f"{DEMO_PREFIX}{name}.stl"
    existing = store.find_terrain_by_filename(filename)
    if existing is not None:
        return existing["id"]
    terrain_id = new_id()
    final = settings.terrains_dir / f"{terrain_id}.stl"
    shutil.copyfile(src, final)
    try:
        info = inspect_terrain(final, settings.max_triangles)
        store.add_terrain(terrain_id, owner="", filename=filename, path=str(final.resolve()),
                          size_bytes=final.stat().st_size, info=info)
    except BaseException:
        final.unlink(missing_ok=True)
        raise
    return terrain_id


def _all_registered(store: JobStore, scene: dict[str, Any]) -> bool:
    refs = [scene["terrain"]["stl"]] if scene.get("terrain") else []
    refs += [s["stl"] for s in scene.get("structures", [])]
    return all(store.get_terrain(r) is not None for r in refs)


def preload_demo_terrain(settings: Settings, size: str = "demo") -> dict[str, Any] | None:
    """Register the demo's terrains once; returns the demo scene (terrain ids), or None."""
    try:
        from engine.terrain.demo import write_demo
    except ImportError:
        return None
    store = JobStore.from_url(settings.resolved_database_url)
    try:
        known = load_demo_scene(settings)
        if known is not None and _all_registered(store, known):
            return known
        settings.terrains_dir.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=settings.terrains_dir, prefix=".demo-") as tmp:
            scene_file = write_demo(tmp, size)  # type: ignore[arg-type]
            scene = json.loads(Path(scene_file).read_text())
            if scene.get("terrain"):
                tid = _register(store, settings, Path(scene["terrain"]["stl"]), "terrain")
                scene["terrain"]["stl"] = tid
            for s in scene.get("structures", []):
                s["stl"] = _register(store, settings, Path(s["stl"]), s["name"])
        path = demo_scene_path(settings)
        tmp_path = path.with_suffix(".json.tmp")
        tmp_path.write_text(json.dumps(scene, indent=2) + "\n")
        tmp_path.replace(path)
        log.info("demo terrain preloaded; its scene is %s", path)
        return scene
    except Exception as exc:  # noqa: BLE001 - the demo is a convenience, never a blocker
        log.warning("could not preload the demo terrain: %s", exc)
        return None
    finally:
        store.dispose()
