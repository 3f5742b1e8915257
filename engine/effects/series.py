"""Time series sampled every `interval` seconds of simulated time (gauges, loads).

The series lives in the effect's entry of sim.state.effects, as lists (JSON for checkpoints;
a watchdog rollback restores the samples taken up to the snapshot with the rest of the state).
A sample is taken at the end of the first step that reaches each multiple of the interval; its
recorded time is the state's time then (later than the nominal one by less than a step). A
step longer than the interval gives one sample, not one per multiple it jumps over.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

EPS_T = 1e-9


def new_series(fields: tuple[str, ...]) -> dict[str, Any]:
    return {"next": 0, "time": [], **{f: [] for f in fields}}


def due(series: dict[str, Any], time: float, interval: float) -> bool:
    return time >= series["next"] * interval - EPS_T


def record(series: dict[str, Any], time: float, interval: float,
           **rows: np.ndarray) -> None:
    series["time"].append(float(time))
    for name, row in rows.items():
        series[name].append(np.asarray(row, dtype=np.float64).tolist())
    series["next"] = math.floor((time + EPS_T) / interval) + 1


def arrays(series: dict[str, Any], shapes: dict[str, tuple[int, ...]]) -> dict[str, np.ndarray]:
    """The series as arrays (n_samples, *shape), empty ones shaped too."""
    out = {"time": np.asarray(series["time"], dtype=np.float64)}
    for name, shape in shapes.items():
        out[name] = np.asarray(series[name], dtype=np.float64).reshape((-1, *shape))
    return out
