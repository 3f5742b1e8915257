"""The 3-D dam break's step with one and two Numba threads, and with the PPE's matrix-vector
products threaded (engine.ppe.threaded) or scipy's (single-threaded).

    /work/venv/bin/python benchmarks/ppe_threads.py [--fluid 3e4] [--until 0.3] [--rounds 1]
        [--out runs/ppe_threads.json]

The scene is benchmarks/ppe_solvers.py's dam break (the SPHERIC Test 2 tank without its
obstacle) at about --fluid fluid particles, stepped with engine.simulation.Simulation from rest
to --until seconds; each configuration runs in its own subprocess with NUMBA_NUM_THREADS set
before Numba loads, the first step (the cold start: two solves and an AMG setup) untimed.
Printed and written per configuration: wall seconds of the timed steps, seconds per phase, CG
iterations (median, mean) and AMG setups. Configurations alternate within each round, so
compare within a round; run it on an otherwise idle machine.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CONFIGS = [(1, "threaded"), (2, "threaded"), (2, "scipy")]


def worker(fluid: float, until: float, products: str) -> dict:
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from ppe_solvers import dam_scene

    import engine  # noqa: F401 - the engine's thread settings before Numba loads
    import engine.ppe.assemble as assemble
    from engine.particles import build_particles
    from engine.scene import load_scene
    from engine.simulation import Simulation, State

    if products == "scipy":
        import scipy.sparse as sp

        assemble.ThreadedCSR = sp.csr_matrix
    data = dam_scene(3, fluid)
    data["solver"] = {"method": "auto"}
    scene = load_scene(data)
    particles = build_particles(scene)
    sim = Simulation(scene, State.at_rest(particles), alpha=0.0)
    sim.step()
    phases: dict[str, float] = {}
    iterations, setups, steps = [], 0, 0
    tic = time.perf_counter()
    while sim.state.time < until:
        record = sim.step()
        steps += 1
        for k, v in record.phases.items():
            phases[k] = phases.get(k, 0.0) + v
        iterations.append(record.values["ppe_iterations"])
        setups += int(record.values["ppe_setups"])
    return {"fluid": particles.n_fluid, "steps": steps, "time": sim.state.time,
            "wall_s": time.perf_counter() - tic, "phases_s": phases,
            "ppe_iterations_median": statistics.median(iterations),
            "ppe_iterations_mean": statistics.fmean(iterations), "ppe_setups": setups}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--fluid", type=float, default=3e4)
    ap.add_argument("--until", type=float, default=0.3)
    ap.add_argument("--rounds", type=int, default=1)
    ap.add_argument("--out", default=str(ROOT / "runs" / "ppe_threads.json"))
    ap.add_argument("--worker", nargs=2, metavar=("THREADS", "PRODUCTS"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        print(json.dumps(worker(args.fluid, args.until, args.worker[1])))
        return 0
    results = []
    for rnd in range(args.rounds):
        for threads, products in CONFIGS:
            env = dict(os.environ, NUMBA_NUM_THREADS=str(threads))
            out = subprocess.run([sys.executable, __file__, "--fluid", str(args.fluid),
                                  "--until", str(args.until), "--worker", str(threads),
                                  products], env=env, capture_output=True, text=True,
                                 check=True)
            r = json.loads(out.stdout.strip().splitlines()[-1])
            r.update(round=rnd, threads=threads, products=products)
            results.append(r)
            ph = r["phases_s"]
            print(f"round {rnd} threads {threads} {products:8s} {r['steps']} steps "
                  f"{r['wall_s']:7.1f} s  ppe_solve {ph.get('ppe_solve', 0):6.1f}  "
                  f"neighbours {ph.get('neighbours', 0):6.1f}  sums {ph.get('sums', 0):6.1f}  "
                  f"it. {r['ppe_iterations_median']:.0f} setups {r['ppe_setups']}", flush=True)
    meta = {"command": " ".join(sys.argv), "load_average": list(os.getloadavg()),
            "measured": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps({"meta": meta, "runs": results}, indent=1) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
