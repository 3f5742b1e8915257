"""Monai Valley (1:400 Okushiri 1993 laboratory run-up): errors of a run against the gauges and
the observed run-up (shared/validation/monai_valley/, README there for units and sources).

Gauges: channels 5, 7 and 9 (eta in cm in the file, metres here). For each channel, over the
window 10-25 s: the peak (largest eta) and its time in the run and in the record, and the RMS of
eta_run - eta_obs at the record's samples (the run interpolated linearly onto them). No time
shift: the input wave is imposed at x = 0 from t = 0, as the benchmark prescribes.

Run-up: the highest ground that was wet within RUNUP_RADIUS of an observed point, from the
run's inundation grid (`/inundation/terrain` where max_depth > 0: some particle stood over the
cell). The grid's cells are coarse next to the valley's steep sides, so this is a figure of the
run at the grid's resolution, not a contour: the note states the grid's cell.
"""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np

CHANNELS = ("ch5", "ch7", "ch9")
WINDOW = (10.0, 25.0)
RUNUP_POINT = (5.1575, 1.88)  # the observed 0.08-0.10 m (six repeats) in the valley
RUNUP_RADIUS = 0.15


def measured_gauges(validation_dir: Path) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """(t, {channel: eta in m}) from MonaiValley_WaveGages.txt (eta in cm there)."""
    data = np.loadtxt(Path(validation_dir) / "monai_valley" / "MonaiValley_WaveGages.txt")
    return data[:, 0], {name: data[:, k + 1] / 100.0 for k, name in enumerate(CHANNELS)}


def observed_runup(validation_dir: Path) -> list[dict]:
    """The observed points: x, y and the six repeats' run-up (m)."""
    rows = []
    for line in (Path(validation_dir) / "monai_valley" / "MonaiValley_OBS_RUNUP.txt").open():
        parts = line.split()
        try:
            values = [float(v) for v in parts]
        except ValueError:
            continue
        if len(values) == 8:
            rows.append({"x": values[0], "y": values[1], "runup": values[2:]})
    return rows


def gauge_errors(t_run: np.ndarray, eta_run: np.ndarray, t_obs: np.ndarray,
                 eta_obs: np.ndarray, window: tuple[float, float] = WINDOW) -> dict[str, float]:
    """Peak amplitude and time of the run and the record over `window`, their errors, and the
    RMS of the difference at the record's samples inside the window and the run's span."""
    end = min(window[1], float(t_run[-1]))
    obs = (t_obs >= window[0]) & (t_obs <= end)
    run = (t_run >= window[0]) & (t_run <= end)
    if not obs.any() or not run.any():
        raise ValueError(f"the run ends at {t_run[-1]:.3g} s, before the window {window}")
    k_obs = np.argmax(np.where(obs, eta_obs, -np.inf))
    k_run = np.argmax(np.where(run, eta_run, -np.inf))
    diff = np.interp(t_obs[obs], t_run, eta_run) - eta_obs[obs]
    peak_obs, peak_run = float(eta_obs[k_obs]), float(eta_run[k_run])
    return {
        "window_end": end,
        "peak_obs": peak_obs, "peak_run": peak_run,
        "peak_error": (peak_run - peak_obs) / peak_obs,
        "peak_time_obs": float(t_obs[k_obs]), "peak_time_run": float(t_run[k_run]),
        "peak_time_error": float(t_run[k_run] - t_obs[k_obs]),
        "rms": float(np.sqrt(np.mean(diff * diff))),
    }


def runup_near(result_h5: Path, point: tuple[float, float] = RUNUP_POINT,
               radius: float = RUNUP_RADIUS) -> dict[str, float | None]:
    """Highest wet ground within `radius` of `point` (see the module docstring); None when no
    cell there was wet."""
    with h5py.File(result_h5, "r") as f:
        g = f["inundation"]
        depth, ground = g["max_depth"][()], g["terrain"][()]
        x, y = g["x"][()], g["y"][()]
    xx, yy = np.meshgrid(x, y)
    near = np.hypot(xx - point[0], yy - point[1]) <= radius
    wet = near & np.isfinite(depth) & (depth > 0.0)
    cell = float(abs(x[1] - x[0])) if len(x) > 1 else float("nan")
    if not wet.any():
        return {"runup": None, "cell": cell}
    k = np.argmax(np.where(wet, ground, -np.inf))
    return {"runup": float(ground.flat[k]), "x": float(xx.flat[k]), "y": float(yy.flat[k]),
            "cell": cell}
