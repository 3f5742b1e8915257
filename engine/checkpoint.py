"""Checkpoints and staged frames, so that a run killed mid-way resumes where it stopped.

A checkpoint is one .npz (state arrays + a JSON blob of the run's bookkeeping) written under a
temporary name and renamed into place: a kill during the write leaves the previous checkpoint.
Frames are staged one file each beside it, so frames written before the checkpoint survive.
Checkpoints are taken only at steps where the simulation is re-ordered anyway (see
Simulation.rebuild), so a resumed run repeats exactly what the uninterrupted run does.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from engine.simulation import State


def save_checkpoint(path: Path, state: State, meta: dict) -> None:
    tmp = path.with_name(path.name + f".tmp{os.getpid()}.npz")
    np.savez(
        tmp,
        position=state.position,
        velocity=state.velocity,
        pressure=state.pressure,
        kind=state.kind,
        ident=state.ident,
        meta=np.frombuffer(json.dumps({**meta, "effect_state": state.effects}).encode(),
                           dtype=np.uint8),
    )
    os.replace(tmp, path)


def remove_checkpoint(path: Path) -> None:
    """Remove a checkpoint and what lies beside it (staged frames, the inundation grid), once
    the run it belongs to has finished."""
    path.unlink(missing_ok=True)
    shutil.rmtree(path.with_name(path.name + ".frames"), ignore_errors=True)
    path.with_name(path.name + ".inundation.h5").unlink(missing_ok=True)


def load_checkpoint(path: Path) -> tuple[State, dict]:
    with np.load(path) as data:
        meta = json.loads(data["meta"].tobytes().decode())
        state = State(
            position=data["position"].copy(),
            velocity=data["velocity"].copy(),
            pressure=data["pressure"].copy(),
            kind=data["kind"].copy(),
            ident=data["ident"].copy(),
            time=float(meta["time"]),
            step=int(meta["step"]),
            effects=meta.pop("effect_state", {}),
        )
    return state, meta


class FrameStore:
    """Frames staged on disk as frame_<k>.npz until result.h5 is assembled."""

    def __init__(self, directory: Path) -> None:
        self.directory = directory
        directory.mkdir(parents=True, exist_ok=True)

    def put(self, index: int, time: float, arrays: dict[str, np.ndarray]) -> None:
        final = self.directory / f"frame_{index}.npz"
        tmp = self.directory / f"frame_{index}.tmp{os.getpid()}.npz"
        np.savez(tmp, time=np.float64(time), **arrays)
        os.replace(tmp, final)

    def frames(self, count: int) -> Iterator[tuple[float, dict[str, np.ndarray]]]:
        for k in range(count):
            with np.load(self.directory / f"frame_{k}.npz") as data:
                arrays = {name: data[name] for name in data.files if name != "time"}
                yield float(data["time"]), arrays
