"""One thread against two by scene size: where the second thread pays (engine.threads).

    /work/venv/bin/python benchmarks/threads_by_size.py [--out runs/threads_by_size.json]

2-D Martin & Moyce columns (a/dx 10-80) and 3-D still blocks (500-5,000 fluid). In one
process, each scene steps 3 times, then 3 rounds of 8 steps on one thread and 8 on two
(forced, past engine.threads' choice); medians per step and the step's neighbour pairs.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.append(str(ROOT))  # after PYTHONPATH, so another checkout can be measured

import engine  # noqa: E402, F401 - sets the threading environment before Numba loads
from benchmarks.performance import block_scene, make_sim  # noqa: E402
from engine.particles import build_particles  # noqa: E402
from engine.simulation import Simulation, State  # noqa: E402
from engine.threads import THREADED_FROM_PAIRS, using_threads  # noqa: E402
from engine.validation import cases  # noqa: E402


def _dam(width_over_dx: int) -> Simulation:
    scene = cases.dam_break_scene(2, width_over_dx)
    particles = build_particles(scene)
    return Simulation(scene, State.at_rest(particles), alpha=0.0, particles=particles)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=str(ROOT / "runs" / "threads_by_size.json"))
    args = ap.parse_args(argv)
    scenes = [(f"2-D dam break a/dx {a}", lambda a=a: _dam(a)) for a in (10, 20, 40, 80)]
    scenes += [(f"3-D still block {n}", lambda n=n: make_sim(block_scene(n))[0])
               for n in (500, 2000, 5000)]
    load_start = os.getloadavg()
    rows = []
    for name, make in scenes:
        sim = make()
        for _ in range(3):
            sim.step()
        seconds: dict[int, list[float]] = {1: [], 2: []}
        for _ in range(3):
            for threads in (1, 2):
                with using_threads(threads):
                    for _ in range(8):
                        tic = time.perf_counter()
                        sim._step(float("inf"))  # noqa: SLF001 - the step at a forced count
                        seconds[threads].append(time.perf_counter() - tic)
        one, two = (statistics.median(seconds[t]) for t in (1, 2))
        rows.append({"case": name, "n_active": sim.n_active, "pairs": sim._pairs,  # noqa: SLF001
                     "one_thread_s": one, "two_threads_s": two, "two_over_one": two / one})
        print(f"{name:22s} active {sim.n_active:6d} pairs {sim._pairs:9d}  "  # noqa: SLF001
              f"1 thread {one * 1e3:7.2f} ms  2 threads {two * 1e3:7.2f} ms  2/1 {two / one:.2f}",
              flush=True)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    # The 2/1 ratio depends on what else the machine runs (docs/performance.md): keep the load.
    Path(args.out).write_text(json.dumps({
        "threaded_from_pairs": THREADED_FROM_PAIRS, "started": time.strftime("%Y-%m-%d %H:%M"),
        "load_average_start": load_start, "load_average_end": os.getloadavg(), "rows": rows},
        indent=1))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
