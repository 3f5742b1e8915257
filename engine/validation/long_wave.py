"""A solitary wave over a flat bed: how fast a long wave travels on water N particles deep.

Scene (2-D): still water DEPTH deep over a flat bed LENGTH long, dx = DEPTH / N; a solitary
wave of amplitude A enters at x = 0 through the inflow effect (its crest at the side at
k c t = 2.5). Gauges at GAUGES; the crest's travel time between them (parabolic peak times)
gives the wave's speed, against the solitary wave's c = sqrt(g (h + A)). Used by
benchmarks/long_wave_celerity.py (N = 3-16) and tests/engine/test_long_wave.py (N = 6).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

import engine
from engine.effects.gauges import read_gauges
from engine.effects.inflow import solitary_wave

G = 9.81
DEPTH = 0.1
LENGTH = 7.0
GAUGES = (1.5, 4.5)


def scene(rows: int, amplitude: float) -> tuple[dict, float, float]:
    """The scene for N = rows and A = amplitude * DEPTH, the solitary wave's speed and its
    crest time at the side."""
    a = amplitude * DEPTH
    c, k = solitary_wave(a, DEPTH, G)
    t0 = 2.5 / (k * c)
    return {"version": 1, "name": f"long-wave-{rows}", "dimensions": 2,
            "domain": {"min": [0, 0], "max": [LENGTH, 2.5 * DEPTH]},
            "fluid": {"boxes": [{"min": [0, 0], "max": [LENGTH, DEPTH]}]},
            "still_water_level": DEPTH, "dx": DEPTH / rows,
            "duration": t0 + (GAUGES[1] + 0.5) / c, "alpha": 0.0, "time_step": {"cfl": 0.25},
            "effects": {"inflow": {"side": "-x", "solitary": {"amplitude": a, "depth": DEPTH,
                                                              "crest_time": t0}},
                        "gauges": {"points": [{"name": f"x{x}", "at": [x]} for x in GAUGES],
                                   "interval": 0.01}},
            "outputs": {"frames": [], "images": False}}, c, t0


def crest(t: np.ndarray, eta: np.ndarray) -> tuple[float, float]:
    """Time and height of the largest eta, the time refined by a parabola through three
    samples."""
    j = int(np.argmax(eta))
    if 0 < j < len(t) - 1:
        y0, y1, y2 = eta[j - 1], eta[j], eta[j + 1]
        curvature = y0 - 2 * y1 + y2
        if curvature < 0:
            return float(t[j] + 0.5 * (y0 - y2) / curvature * (t[1] - t[0])), float(y1)
    return float(t[j]), float(eta[j])


def measure(rows: int, amplitude: float = 0.1) -> dict:
    """Run the scene; the crest's speed between the gauges over c, the crest heights, the
    first crest's lateness against c, and the run's figures (or `failed` and why)."""
    data, c, t0 = scene(rows, amplitude)
    with tempfile.TemporaryDirectory(prefix="runup-celerity-") as out:
        try:
            report = engine.run(data, out).report
        except engine.SimulationError as exc:
            return {"rows": rows, "failed": str(exc)}
        t, eta = read_gauges(Path(out) / "result.h5")
    eta = eta - DEPTH
    (ta, ha), (tb, hb) = (crest(t, eta[:, i]) for i in range(2))
    speed = (GAUGES[1] - GAUGES[0]) / (tb - ta)
    return {"rows": rows, "dx": DEPTH / rows, "speed_ratio": speed / c,
            "crest_heights_m": [ha, hb], "first_arrival_late_s": ta - t0 - GAUGES[0] / c,
            "steps": report["steps"], "wall_s": report["wall_s"],
            "max_speed": report["max_speed"]}
