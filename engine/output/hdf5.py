"""result.h5: the scene, particle frames and per-step diagnostics.

root attributes: scene (JSON), engine_version, dimensions, dx
/frames/<k>      attribute time; position (N, d), velocity (N, d), pressure (N), kind (N)
                 kind: 0 fluid, 1 wall, 2 structure wall; only walls near fluid are saved
                 3 inflow buffer (water with a prescribed velocity, outside the domain)
/diagnostics/<name>  one value per step (time = simulated time after the step); after a
                 watchdog rollback the steps it threw away stay in (see kept_steps)
/effects/<effect>/<name>  arrays an enabled effect records (gauge and load time series,
                 breaches); see engine.effects.<effect>
Written under a temporary name and renamed into place, so a reader never sees half a file.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

import h5py
import numpy as np


def write_result(
    path: Path,
    *,
    scene_json: str,
    engine_version: str,
    dimensions: int,
    dx: float,
    frames: Iterable[tuple[float, dict[str, np.ndarray]]],
    diagnostics: dict[str, list[float]],
    effects: dict[str, dict[str, np.ndarray]] | None = None,
) -> Path:
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    with h5py.File(tmp, "w") as f:
        f.attrs["scene"] = scene_json
        f.attrs["engine_version"] = engine_version
        f.attrs["dimensions"] = dimensions
        f.attrs["dx"] = dx
        group = f.create_group("frames")
        for k, (t, arrays) in enumerate(frames):
            g = group.create_group(str(k))
            g.attrs["time"] = t
            for name, values in arrays.items():
                g.create_dataset(name, data=values, compression="gzip", compression_opts=1)
        diag = f.create_group("diagnostics")
        for name, values in diagnostics.items():
            diag.create_dataset(name, data=np.asarray(values, dtype=np.float64))
        for effect, arrays in (effects or {}).items():
            if arrays:
                g = f.create_group(f"effects/{effect}")
                for name, values in arrays.items():
                    g.create_dataset(name, data=np.asarray(values))
    os.replace(tmp, path)
    return path


def kept_steps(times: np.ndarray) -> np.ndarray:
    """Which rows of /diagnostics belong to the run that stands: after a watchdog rollback the
    time column goes back, and a step is kept if its time is below that of every later step."""
    later = np.append(np.minimum.accumulate(times[::-1])[::-1][1:], np.inf)  # min of t[i + 1:]
    return times < later
