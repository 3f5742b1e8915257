"""A run stopped after a checkpoint and resumed from it, to compare with an uninterrupted one."""

from __future__ import annotations

from pathlib import Path

import pytest

import engine
from engine import Cancelled


def stopped_and_resumed(scene: dict, out: Path, stop_after: int,
                        every: int = 10) -> engine.Result:
    """Run `scene` into `out` with a checkpoint every `every` steps, stop it after `stop_after`
    steps (the run must raise Cancelled), resume it from its last checkpoint to the end and
    return the resumed run's result."""
    ckpt = out.parent / f"{out.name}.ckpt"
    calls = []
    with pytest.raises(Cancelled):
        engine.run(scene, out, checkpoint_path=ckpt, checkpoint_every=every,
                   progress=calls.append, should_stop=lambda: len(calls) >= stop_after)
    assert ckpt.exists()
    return engine.run(scene, out, checkpoint_path=ckpt, checkpoint_every=every)
