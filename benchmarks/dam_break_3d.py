"""The 3-D dam break of about 1e5 fluid particles, run for 1 s simulated through engine.run
(watchdog on): does it stay stable, and what does a simulated second cost?

    /work/venv/bin/python benchmarks/dam_break_3d.py [--dx 0.018] [--duration 1.0]
        [--out runs/dam_break_3d.json]

The scene is benchmarks/performance.py's: the SPHERIC Test 2 tank without its obstacle
(3.22 x 1 x 1 m), a 1.228 x 1 x 0.55 m column at -x; dx = 0.018 m gives 118,048 fluid
particles. Frames every 0.25 s (no images). Checked on every frame: no non-finite value, no
fluid particle outside the tank, the fluid count unchanged; reported: the watchdog's rollbacks,
the maximum speed against sqrt(2 g H), the surge front (largest x of a fluid particle with two
others within 1.5 dx) and its speed against the dry-bed Ritter front 2 sqrt(g H), wall seconds
per simulated second, s/step and fluid particle-steps per second (report.json's figures).
Numba's compilation is done before the timed run (a tiny scene first).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.append(str(ROOT))  # after PYTHONPATH, so another checkout can be measured

import engine  # noqa: E402
from benchmarks.performance import DAM, TINY, dam_scene  # noqa: E402
from engine.particles import tank_faces  # noqa: E402
from engine.scene import Scene  # noqa: E402
from engine.validation.dam_break import front  # noqa: E402

G = 9.81


def frame_figures(h5: Path, scene: dict) -> list[dict]:
    dx = scene["dx"]
    lo, hi = tank_faces(Scene.model_validate(scene))
    rows = []
    with h5py.File(h5, "r") as f:
        for key in sorted(f["frames"], key=int):
            g = f["frames"][key]
            fluid = g["kind"][()] == 0
            pos, vel = g["position"][()][fluid], g["velocity"][()][fluid]
            inside = np.all((pos >= lo) & (pos <= hi), axis=1)
            rows.append({"time": float(g.attrs["time"]), "n_fluid": int(fluid.sum()),
                         "finite": bool(np.isfinite(pos).all() and np.isfinite(vel).all()),
                         "n_outside": int((~inside).sum()),
                         "front_x": front(pos, dx),
                         "max_speed": float(np.linalg.norm(vel, axis=1).max())})
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dx", type=float, default=DAM["dx"])
    ap.add_argument("--duration", type=float, default=1.0)
    ap.add_argument("--out", default=str(ROOT / "runs" / "dam_break_3d.json"))
    args = ap.parse_args(argv)

    engine.run(TINY, tempfile.mkdtemp(prefix="runup-warm-"))  # compile outside the timing
    scene = dam_scene(args.dx)
    scene["duration"] = args.duration
    scene["outputs"]["frames"] = [round(t, 6) for t in np.arange(0.0, args.duration + 1e-9, 0.25)]
    height = DAM["column"][2]
    out = Path(tempfile.mkdtemp(prefix="runup-dam3d-"))
    last = [0.0]

    def progress(p) -> None:  # noqa: ANN001 - engine.progress.Progress
        if time.perf_counter() - last[0] > 60:
            last[0] = time.perf_counter()
            print(f"  t = {p.time:.3f} s, step {p.step}, {p.wall_elapsed:.0f} s wall", flush=True)

    t0 = time.perf_counter()
    result = engine.run(scene, out, progress=progress)
    wall = time.perf_counter() - t0
    rep = result.report
    frames = frame_figures(result.files["result.h5"], scene)
    ritter = 2.0 * math.sqrt(G * height)
    moving = [f for f in frames if f["front_x"] < 0.95 * DAM["domain"][0]]
    front_speed = ((moving[-1]["front_x"] - moving[0]["front_x"])
                   / (moving[-1]["time"] - moving[0]["time"])) if len(moving) > 1 else None
    summary = {
        "scene": scene, "fluid": rep["particles"]["fluid"], "total": rep["particles"]["total"],
        "steps": rep["steps"], "simulated_s": rep["simulated_s"], "wall_s": wall,
        "wall_per_simulated_s": wall / rep["simulated_s"],
        "s_per_step_mean": sum(rep["phases_s"].values()) / rep["steps"],
        "fluid_particle_steps_per_s": rep["fluid_particle_steps_per_s"],
        "phases_s": rep["phases_s"], "dt": rep["dt"], "ppe": rep["ppe"],
        "rollbacks": rep["watchdog"]["rollbacks"], "events": rep["watchdog"]["events"],
        "density_error_max": rep["density_error_max"],
        "max_speed_over_sqrt_2gH": rep["max_speed"] / math.sqrt(2 * G * height),
        "front_speed_over_ritter": front_speed / ritter if front_speed else None,
        "frames": frames,
        "stable": all(f["finite"] and f["n_outside"] == 0
                      and f["n_fluid"] == rep["particles"]["fluid"] for f in frames),
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(summary, indent=1))
    print(f"{summary['fluid']} fluid ({summary['total']} in all), {summary['steps']} steps, "
          f"{summary['simulated_s']:.3f} s simulated in {wall:.0f} s wall "
          f"({summary['wall_per_simulated_s']:.0f} wall s per simulated s, "
          f"{summary['s_per_step_mean']:.2f} s/step, "
          f"{summary['fluid_particle_steps_per_s']:.3g} fluid particle-steps/s)")
    print(f"rollbacks {summary['rollbacks']}, stable {summary['stable']}, "
          f"density error max {summary['density_error_max']:.3f}, "
          f"max speed {summary['max_speed_over_sqrt_2gH']:.2f} sqrt(2gH), "
          f"front speed {summary['front_speed_over_ritter']} x Ritter")
    for f in frames:
        print(f"  t = {f['time']:.2f}: front x = {f['front_x']:.3f} m, "
              f"max speed {f['max_speed']:.2f} m/s, outside {f['n_outside']}")
    return 0 if summary["stable"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
