"""A long wave over a shoaling shelf in 2-D, Monai's cross-shore section: how fine a lattice the
wave needs to arrive.

    /work/venv/bin/python benchmarks/shelf_wave.py [--dx 0.025,0.0125,0.00625]
        [--wave solitary|monai] [--out runs/shelf_wave.json]

Scene: still water 0.135 m deep (Monai's depth at its wave maker; on the lattice, the nearest whole
number of spacings: 0.125 m at dx 0.025 m, 0.1375 m at 0.0125 m) over a flat bed to x = 0.5 m,
then a staircase of obstacle steps rising to 0.03 m of water at x = 4 m (Monai's shelf is 1-4 cm
deep over x = 3-4.5 m), flat to a wall at 4.6 m; the wave enters at x = 0 through the inflow
effect: a solitary wave of 1 cm (crest at the side at k c t = 2.5) or Monai's laboratory input
record. Gauges at x = 1, 2, 3, 3.9 m: the incident crest (the largest eta within 1 s, 1.5 s for
the record, of the linear long-wave arrival, so that the reflection from the wall is not taken)
against the linear arrival t_0 + int dx / sqrt(g (h(x) + A)), and its height. And how noisy
the water is: the share of simulated time in which the largest particle speed exceeds 3 and 10
times the wave's own particle speed u = c A / h (A the largest eta of the input, c = sqrt(g (h
+ A))): a long wave moves no water faster than that, so the rest is spurious.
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
from engine.effects.gauges import read_gauges  # noqa: E402
from engine.effects.inflow import solitary_wave  # noqa: E402
from engine.output.hdf5 import kept_steps  # noqa: E402

DEEP, SHALLOW = 0.135, 0.03
TOE, TOP, LENGTH = 0.5, 4.0, 4.6
AMPLITUDE = 0.01
GAUGES = (1.0, 2.0, 3.0, 3.9)
RECORD = ROOT.parent / "shared" / "validation" / "monai_valley" / "MonaiValley_InputWave.txt"
RECORD_CREST = 12.25  # s, the record's largest eta at x = 0
G = 9.81


def lattice_depth(dx: float) -> float:
    """The depth the water has on the lattice: the fluid box fills whole rows, so a depth of
    5.4 dx stands at 5 dx; still level and wave are taken from there."""
    return max(round(DEEP / dx), 1) * dx


def bed(x: np.ndarray, depth: float) -> np.ndarray:
    return np.clip((x - TOE) / (TOP - TOE), 0.0, 1.0) * (depth - SHALLOW)


def solitary_crest_time(depth: float) -> float:
    c, k = solitary_wave(AMPLITUDE, depth, G)
    return 2.5 / (k * c)


def scene(dx: float, wave: str) -> dict:
    # Step k (top at (k + 1) dx) starts where the slope reaches (k + 1/2) dx.
    depth = lattice_depth(dx)
    rise = depth - SHALLOW
    steps = [{"min": [TOE + (k + 0.5) * dx / rise * (TOP - TOE), 0.0],
              "max": [LENGTH, (k + 1) * dx]} for k in range(int(rise / dx + 1e-9))]
    if wave == "solitary":
        inflow = {"side": "-x", "solitary": {"amplitude": AMPLITUDE, "depth": depth,
                                             "crest_time": solitary_crest_time(depth)}}
        duration = solitary_crest_time(depth) + 7.0
    else:
        inflow = {"side": "-x", "file": str(RECORD)}
        duration = 22.0
    return {"version": 1, "name": f"shelf-{wave}", "dimensions": 2,
            "domain": {"min": [0, 0], "max": [LENGTH, 0.25]},
            "fluid": {"boxes": [{"min": [0, 0], "max": [LENGTH, depth]}]},
            "obstacles": {"boxes": steps}, "still_water_level": depth,
            "dx": dx, "duration": duration, "alpha": 0.0, "time_step": {"cfl": 0.25},
            "effects": {"inflow": inflow, "gauges": {
                "points": [{"name": f"x{x}", "at": [x]} for x in GAUGES], "interval": 0.02}},
            "outputs": {"frames": [], "images": False}}


def linear_arrival(x: float, wave: str, depth: float) -> float:
    xs = np.linspace(0.0, x, 2001)
    slowness = 1.0 / np.sqrt(G * (depth - bed(xs, depth) + AMPLITUDE))
    start = solitary_crest_time(depth) if wave == "solitary" else RECORD_CREST
    return start + float(np.sum(0.5 * (slowness[1:] + slowness[:-1]) * np.diff(xs)))


def wave_speed(wave: str, depth: float) -> float:
    """u = c A / h, the largest particle speed of the long wave at the wave maker."""
    amplitude = AMPLITUDE if wave == "solitary" else float(np.loadtxt(RECORD)[:, 1].max())
    return float(np.sqrt(G * (depth + amplitude)) * amplitude / depth)


def time_shares_above(result_h5: Path, speeds: dict[str, float]) -> dict[str, float]:
    """For each named speed, the share of simulated time whose steps had a largest speed above
    it (steps a watchdog rollback threw away left out)."""
    with h5py.File(result_h5, "r") as f:
        t, dt, vmax = (f[f"diagnostics/{k}"][()] for k in ("time", "dt", "max_speed"))
    kept = kept_steps(t)
    return {name: float(dt[kept & (vmax > v)].sum() / dt[kept].sum())
            for name, v in speeds.items()}


def measure(dx: float, wave: str) -> dict:
    u = wave_speed(wave, lattice_depth(dx))
    with tempfile.TemporaryDirectory(prefix="runup-shelf-") as out:
        try:
            report = engine.run(scene(dx, wave), out).report
        except engine.SimulationError as exc:
            return {"dx": dx, "failed": str(exc)}
        t, eta = read_gauges(Path(out) / "result.h5")
        noisy = time_shares_above(Path(out) / "result.h5", {f"{k}x": k * u for k in (3, 10)})
    eta = eta - lattice_depth(dx)  # they read the surface's height
    window = 1.0 if wave == "solitary" else 1.5
    gauges = []
    for i, x in enumerate(GAUGES):
        linear = linear_arrival(x, wave, lattice_depth(dx))
        near = (t > linear - window) & (t < linear + window)
        k = int(np.argmax(eta[near, i]))
        gauges.append({"x": x, "crest_s": float(t[near][k]), "linear_s": linear,
                       "late_s": float(t[near][k] - linear), "height_m": float(eta[near, i][k])})
    return {"dx": dx, "depth": lattice_depth(dx), "shallow_over_dx": SHALLOW / dx,
            "amplitude_over_dx": AMPLITUDE / dx,
            "steps": report["steps"], "wall_s": report["wall_s"],
            "max_speed": report["max_speed"], "wave_speed": u,
            "time_share_above_wave_speed": noisy, "gauges": gauges}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dx", default="0.025,0.0125,0.00625")
    ap.add_argument("--wave", choices=("solitary", "monai"), default="solitary")
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "shelf_wave.json")
    args = ap.parse_args(argv)
    rows = []
    for dx in (float(v) for v in args.dx.split(",")):
        row = measure(dx, args.wave)
        rows.append(row)
        if "failed" in row:
            print(f"dx {dx}: failed: {row['failed']}")
            continue
        print(f"dx {dx} (shelf {row['shallow_over_dx']:.1f} dx, wave {row['amplitude_over_dx']:.1f}"
              f" dx): {row['steps']} steps, {row['wall_s']:.0f} s, largest speed "
              f"{row['max_speed']:.2f} m/s; above 3 / 10 x the wave's {row['wave_speed']:.3f} m/s "
              f"for {100 * row['time_share_above_wave_speed']['3x']:.0f} / "
              f"{100 * row['time_share_above_wave_speed']['10x']:.0f} % of the time")
        for g in row["gauges"]:
            print(f"  x = {g['x']} m: crest at {g['crest_s']:.2f} s (linear {g['linear_s']:.2f}, "
                  f"{g['late_s']:+.2f}), {100 * g['height_m']:.2f} cm")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"wave": args.wave, "rows": rows}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
