"""How fast a long wave travels on water N particles deep: a solitary wave over a flat bed.

    /work/venv/bin/python benchmarks/long_wave_celerity.py [--rows 3,4,6,8,12,16]
        [--amplitude 0.1] [--out runs/long_wave_celerity.json]

Scene (2-D): still water 0.1 m deep over a flat bed 7 m long, dx = 0.1 m / N; a solitary wave of
amplitude A = 0.1 h enters at x = 0 through the inflow effect (crest at the side at k c t = 2.5).
Gauges at x = 1.5 and 4.5 m; the crest's travel time between them (parabolic peak times) gives
the wave's speed, against the solitary wave's c = sqrt(g (h + A)). Prints, per N, the ratio,
the crest heights and the arrival at the first gauge against c, and writes them as JSON.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.append(str(ROOT))  # after PYTHONPATH, so another checkout can be measured

import engine  # noqa: E402
from engine.effects.inflow import solitary_wave  # noqa: E402

G = 9.81
DEPTH = 0.1
LENGTH = 7.0
GAUGES = (1.5, 4.5)


def scene(rows: int, amplitude: float) -> tuple[dict, float, float]:
    """The scene, the solitary wave's speed and its crest time at the side."""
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


def measure(rows: int, amplitude: float) -> dict:
    data, c, t0 = scene(rows, amplitude)
    with tempfile.TemporaryDirectory(prefix="runup-celerity-") as out:
        try:
            report = engine.run(data, out).report
        except engine.SimulationError as exc:
            return {"rows": rows, "failed": str(exc)}
        with h5py.File(Path(out) / "result.h5", "r") as f:
            t = f["effects/gauges/time"][()]
            eta = f["effects/gauges/eta"][()] - DEPTH
    (ta, ha), (tb, hb) = (crest(t, eta[:, i]) for i in range(2))
    speed = (GAUGES[1] - GAUGES[0]) / (tb - ta)
    return {"rows": rows, "dx": DEPTH / rows, "speed_ratio": speed / c,
            "crest_heights_m": [ha, hb], "first_arrival_late_s": ta - t0 - GAUGES[0] / c,
            "steps": report["steps"], "wall_s": report["wall_s"],
            "max_speed": report["max_speed"]}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rows", default="3,4,6,8,12,16", help="particles over the depth")
    ap.add_argument("--amplitude", type=float, default=0.1, help="A / h")
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "long_wave_celerity.json")
    args = ap.parse_args(argv)
    results = []
    for rows in (int(v) for v in args.rows.split(",")):
        r = measure(rows, args.amplitude)
        results.append(r)
        if "failed" in r:
            print(f"N = {rows}: failed: {r['failed']}")
            continue
        print(f"N = {rows} (dx {r['dx']:.4f} m): speed {r['speed_ratio']:.3f} c, crests "
              f"{100 * r['crest_heights_m'][0]:.2f} / {100 * r['crest_heights_m'][1]:.2f} cm "
              f"(A {100 * args.amplitude * DEPTH:.1f}), first gauge "
              f"{r['first_arrival_late_s']:+.2f} s, {r['steps']} steps, {r['wall_s']:.0f} s")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"amplitude_over_depth": args.amplitude, "depth_m": DEPTH,
                                    "results": results}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
