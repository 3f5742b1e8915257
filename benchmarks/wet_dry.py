"""Dry terrain costs nothing: the same wet region with 0x, 1x and 4x its area of dry floor.

    /work/venv/bin/python benchmarks/wet_dry.py [--repeats 3] [--steps 30] [--out runs/wet_dry.json]

Scene: 3-D still water, a block of 30 x 30 x 12 lattice sites (dx = 0.02 m, 10,800 fluid
particles) held between the -x wall of the tank and a wall box, beyond which the floor extends
in +x so that the dry floor area is 0, 1 and 4 times the wet footprint. Wall particles join
the neighbour search and the PPE only near fluid (engine.active), so the three should cost the
same per step; the dry floor only adds to the model's size (memory, the per-step cell index of
every particle). Each size runs `repeats` times, interleaved (0x, 1x, 4x, 0x, ...), after a
warm-up that takes Numba's compilation and the cold-start PPE solves out of the timing; the
figure is the median wall time per step and the ratio to the 0x scene, measured in one run.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

from engine.particles import FLUID, build_particles
from engine.scene import load_scene
from engine.simulation import Simulation, State

DX = 0.02
WET = (30, 30, 12)  # lattice sites of the water block


def scene(dry_factor: float) -> dict:
    """The water block held by a wall box (full kernel thickness, up to the lid) at x = wx,
    the dry floor beyond it: the wet problem is the same for every dry_factor."""
    wx, wy, wz = (n * DX for n in WET)
    thick = 3 * DX
    length = wx + thick + wx * dry_factor
    top = wz + 4 * DX
    return {
        "dimensions": 3, "domain": {"min": [0, 0, 0], "max": [length, wy, top]},
        "fluid": {"boxes": [{"min": [0, 0, 0], "max": [wx, wy, wz]}]},
        "obstacles": {"boxes": [{"min": [wx, 0, 0], "max": [wx + thick, wy, top]}]},
        "dx": DX, "duration": 10.0, "time_step": {"cfl": 0.25, "max": 0.005}, "alpha": 0.0,
        "outputs": {"images": False},
    }


def time_steps(dry_factor: float, steps: int, warmup: int = 5) -> dict:
    sc = load_scene(scene(dry_factor))
    particles = build_particles(sc)
    sim = Simulation(sc, State.at_rest(particles), alpha=0.0, particles=particles)
    for _ in range(warmup):
        sim.step()
    walls_active = []
    times = []
    for _ in range(steps):
        tic = time.perf_counter()
        sim.step()
        times.append(time.perf_counter() - tic)
        walls_active.append(sim.n_active - int((sim.state.kind[: sim.n_active] == FLUID).sum()))
    return {"dry_factor": dry_factor, "particles": int(len(particles.kind)),
            "fluid": particles.n_fluid, "active_walls": int(statistics.median(walls_active)),
            "s_per_step": statistics.median(times)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--out", default="runs/wet_dry.json")
    args = ap.parse_args()
    time_steps(0.0, 1, warmup=1)  # compile / load the Numba cache
    factors = (0.0, 1.0, 4.0)
    runs: dict[float, list[dict]] = {f: [] for f in factors}
    for _ in range(args.repeats):
        for f in factors:
            runs[f].append(time_steps(f, args.steps))
    rows = []
    base = statistics.median(r["s_per_step"] for r in runs[0.0])
    for f in factors:
        med = statistics.median(r["s_per_step"] for r in runs[f])
        rows.append({**runs[f][0], "s_per_step": med, "ratio_to_wet_only": med / base,
                     "runs_s_per_step": [r["s_per_step"] for r in runs[f]]})
    print(f"{'dry area':>9} {'particles':>10} {'fluid':>7} {'active walls':>13} "
          f"{'s/step':>8} {'ratio':>6}")
    for r in rows:
        print(f"{r['dry_factor']:>8.0f}x {r['particles']:>10,} {r['fluid']:>7,} "
              f"{r['active_walls']:>13,} {r['s_per_step']:>8.4f} {r['ratio_to_wet_only']:>6.3f}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"repeats": args.repeats, "steps": args.steps, "rows": rows},
                              indent=1))


if __name__ == "__main__":
    main()
