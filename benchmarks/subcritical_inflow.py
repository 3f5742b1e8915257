"""Water pushed into standing water through the inflow buffer (the case Monai and the demo
need): a 2-D channel 2 m long with 0.1 m of still water, closed at +x, dx = 0.01 m, alpha 0,
stepped without the watchdog for 3 s.

    /work/venv/bin/python benchmarks/subcritical_inflow.py [--duration 3] [--out FILE]

Cases: a 1 cm solitary wave (crest at the inlet at t = 1 s) and constant streams of 0.05 and
0.1 m/s at the still level. For each: the time reached, the first watchdog sign if any, and
the largest speed of any fluid particle (the flows themselves move at about 0.1 m/s, so
anything above about 0.3 m/s is a numerical spike).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.append(str(ROOT))  # after PYTHONPATH, so another checkout can be measured

from engine.particles import build_particles  # noqa: E402
from engine.scene import Scene  # noqa: E402
from engine.simulation import Simulation, State  # noqa: E402
from engine.watchdog import SPEED_FACTOR, Watchdog  # noqa: E402

DEPTH = 0.1
INFLOWS = {
    "solitary-1cm": {"side": "-x", "solitary": {"amplitude": 0.01, "depth": DEPTH,
                                                 "crest_time": 1.0}},
    "stream-0.05": {"side": "-x", "height": 0.0, "velocity": 0.05},
    "stream-0.1": {"side": "-x", "height": 0.0, "velocity": 0.1},
}


def channel(inflow: dict, duration: float) -> Scene:
    return Scene.model_validate({
        "version": 1, "name": "subcritical-channel", "dimensions": 2,
        "domain": {"min": [0, 0], "max": [2.0, 0.3]},
        "fluid": {"boxes": [{"min": [0, 0], "max": [2.0, DEPTH]}]},
        "still_water_level": DEPTH, "dx": 0.01, "duration": duration,
        "time_step": {"cfl": 0.25, "max": 0.002}, "alpha": 0.0,
        "effects": {"inflow": inflow}, "outputs": {"frames": [], "images": False}})


def run_case(scene: Scene) -> dict:
    particles = build_particles(scene)
    sim = Simulation(scene, State.at_rest(particles), alpha=0.0, particles=particles)
    judge = Watchdog(speed_limit=SPEED_FACTOR * math.sqrt(2 * 9.81 * DEPTH) + 1.0)
    tic = time.perf_counter()
    trouble, top = None, 0.0
    while sim.state.time < scene.duration - 1e-9 and trouble is None:
        values = sim.step(dt_cap=scene.duration - sim.state.time).values
        top = max(top, values["max_speed"])
        trouble = judge.trouble(values)
    return {"reached_s": sim.state.time, "steps": sim.state.step, "trouble": trouble,
            "max_speed": top, "wall_s": time.perf_counter() - tic}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=3.0)
    ap.add_argument("--out", default=str(ROOT / "runs" / "subcritical_inflow.json"))
    args = ap.parse_args(argv)
    rows = {}
    for name, inflow in INFLOWS.items():
        rows[name] = row = run_case(channel(inflow, args.duration))
        print(f"{name:14s} reached {row['reached_s']:.3f} s ({row['steps']} steps), largest "
              f"speed {row['max_speed']:.2f} m/s, {row['trouble'] or 'no watchdog sign'}, "
              f"{row['wall_s']:.0f} s wall", flush=True)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
