"""Preloading the demo terrain, so a newcomer can run a job from the browser at once."""

from __future__ import annotations

import logging
import shutil
from pathlib import Path

from service.settings import Settings
from service.terrain_check import inspect_terrain
from worker.store import JobStore, new_id

log = logging.getLogger("runup.api")

DEMO_FILENAME = "demo-terrain.stl"


def _demo_stl(dest: Path) -> Path | None:
    """Ask engine.terrain.demo for the demo STL, if that module exists."""
    try:
        from engine.terrain import demo
    except ImportError:
        return None
    for name in ("write_demo_stl", "demo_stl", "build_demo_terrain", "demo_terrain_path"):
        fn = getattr(demo, name, None)
        if callable(fn):
            try:
                out = fn(dest)
            except TypeError:
                out = fn()
            path = Path(out) if out else dest
            return path if path.is_file() else None
    return None


def preload_demo_terrain(settings: Settings) -> str | None:
    """Register the demo terrain once (owner "": visible to every key); returns its id."""
    store = JobStore.from_url(settings.resolved_database_url)
    try:
        existing = store.find_terrain_by_filename(DEMO_FILENAME)
        if existing is not None:
            return existing["id"]
        settings.terrains_dir.mkdir(parents=True, exist_ok=True)
        terrain_id = new_id()
        final = settings.terrains_dir / f"{terrain_id}.stl"
        src = _demo_stl(settings.terrains_dir / ".demo-build.stl")
        if src is None:
            return None
        shutil.copyfile(src, final)
        info = inspect_terrain(final, settings.max_triangles)
        store.add_terrain(terrain_id, owner="", filename=DEMO_FILENAME, path=str(final.resolve()),
                          size_bytes=final.stat().st_size, info=info)
        log.info("demo terrain preloaded as %s", terrain_id)
        return terrain_id
    except Exception as exc:  # noqa: BLE001 - the demo is a convenience, never a blocker
        log.warning("could not preload the demo terrain: %s", exc)
        return None
    finally:
        store.dispose()
