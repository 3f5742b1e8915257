"""engine.run: scene in, result files out (placeholder until the solver lands)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from engine.progress import Progress, Result
from engine.scene import Scene


def run(
    scene: Scene | dict | str,
    out_dir: str | Path | None = None,
    *,
    progress: Callable[[Progress], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
    checkpoint_path: str | Path | None = None,
    checkpoint_every: int = 100,
    max_particles: int | None = None,
) -> Result:
    raise NotImplementedError
