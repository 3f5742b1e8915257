"""Numba threading layer and thread count: the same 3-D step under each setting.

    /work/venv/bin/python benchmarks/threading_layer.py [--fluid 3e4] [--steps 6]
        [--budget 60] [--quick] [--out runs/threading_layer.json]

Each configuration runs in its own subprocess with the environment set before anything is
imported: NUMBA_THREADING_LAYER (omp, workqueue; tbb when libtbb is installed),
NUMBA_NUM_THREADS (1, 2) and, for omp, OMP_WAIT_POLICY (passive, which engine/__init__.py
sets by default, or active = busy-waiting). The child warms up on a tiny scene (compilation or
cache load excluded), builds a 3-D still-water block (the one of benchmarks/performance.py),
takes one warm-up step and then up to --steps timed steps, stopping early when --budget
seconds are spent (a busy-waiting runtime can be many times slower). Reported: the median
seconds per step and per phase, the layer Numba actually used, and speedups against the
1-thread run of the same layer and against workqueue with 1 thread.
The machine's 2 vCPUs are shared with other work: repeat (--rounds) and read the ratios.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

# The same still block and phase names as the performance benchmark (run as a script, so its
# folder is on sys.path).
from performance import PHASES, block_scene

ROOT = Path(__file__).resolve().parent.parent


def _sim(scene_dict: dict):  # noqa: ANN202
    from engine.particles import build_particles
    from engine.scene import load_scene
    from engine.simulation import Simulation, State

    scene = load_scene(scene_dict)
    return Simulation(scene, State.at_rest(build_particles(scene)), alpha=0.0)


def child(spec: dict) -> dict:
    import engine  # noqa: F401 - OMP_WAIT_POLICY default and cache dir, before Numba

    os.environ.setdefault("OMP_WAIT_POLICY", "passive")  # (engine did it; made explicit)
    import numba

    tiny = _sim(block_scene(300, dx=0.05))
    tiny.step()
    tiny.step()
    sim = _sim(spec["scene"])
    sim.step()  # cold start: two PPE solves
    walls, phases, iters = [], [], []
    t_end = time.perf_counter() + spec["budget"]
    while len(walls) < spec["steps"]:
        tic = time.perf_counter()
        rec = sim.step()
        walls.append(time.perf_counter() - tic)
        phases.append(rec.phases)
        iters.append(rec.values["ppe_iterations"])
        if time.perf_counter() > t_end and len(walls) >= 2:
            break
    return {
        "layer_used": numba.threading_layer(),
        "numba_threads": numba.config.NUMBA_NUM_THREADS,
        "omp_wait_policy_env": os.environ.get("OMP_WAIT_POLICY"),
        "n_fluid": int(rec.values["n_fluid"]), "n_active": int(rec.values["n_active"]),
        "steps": len(walls), "s_per_step_median": statistics.median(walls),
        "s_per_step_all": walls,
        "phases_median": {p: statistics.median(ph.get(p, 0.0) for ph in phases)
                          for p in PHASES},
        "ppe_iterations_median": statistics.median(iters),
    }


def configs(quick: bool) -> list[dict]:
    out = []
    layers = ["workqueue", "omp"]
    try:
        import ctypes

        ctypes.CDLL("libtbb.so.12")
        layers.append("tbb")
    except OSError:
        pass
    for layer in layers:
        for threads in (1, 2):
            if layer == "omp":
                for policy in ("passive", "active"):
                    if quick and policy == "active":
                        continue
                    out.append({"layer": layer, "threads": threads, "omp_wait_policy": policy})
            else:
                out.append({"layer": layer, "threads": threads, "omp_wait_policy": None})
    return out


def run_config(cfg: dict, spec: dict) -> dict:
    env = {k: v for k, v in os.environ.items()
           if k not in ("NUMBA_THREADING_LAYER", "NUMBA_NUM_THREADS", "OMP_WAIT_POLICY",
                        "OMP_NUM_THREADS")}
    env["NUMBA_THREADING_LAYER"] = cfg["layer"]
    env["NUMBA_NUM_THREADS"] = str(cfg["threads"])
    if cfg["omp_wait_policy"]:
        env["OMP_WAIT_POLICY"] = cfg["omp_wait_policy"]
    proc = subprocess.run(
        [sys.executable, str(Path(__file__).resolve()), "--_child", json.dumps(spec)],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=spec["budget"] + 300,
    )
    if proc.returncode != 0:
        return {**cfg, "error": proc.stderr[-2000:]}
    return {**cfg, **json.loads(proc.stdout.strip().splitlines()[-1])}


def summarise(runs: list[dict]) -> list[dict]:
    """Medians over rounds per configuration, and speedups."""
    # Medians over rounds per configuration.
    table = {}
    for r in runs:
        if "error" in r:
            continue
        key = (_label(r), r["threads"])
        table.setdefault(key, []).append(r)
    summary = []
    for (label, threads), rs in table.items():
        summary.append({
            "config": label, "threads": threads,
            "s_per_step_median": statistics.median(x["s_per_step_median"] for x in rs),
            "phases_median": {p: statistics.median(x["phases_median"][p] for x in rs)
                              for p in PHASES},
            "layer_used": rs[0]["layer_used"], "n_fluid": rs[0]["n_fluid"],
            "n_active": rs[0]["n_active"], "rounds": len(rs),
        })
    ref = {(s["config"], s["threads"]): s["s_per_step_median"] for s in summary}
    base = ref.get(("workqueue", 1))
    for s in summary:
        one = ref.get((s["config"], 1))
        s["speedup_vs_own_1_thread"] = one / s["s_per_step_median"] if one else None
        s["speedup_vs_workqueue_1_thread"] = base / s["s_per_step_median"] if base else None

    return summary


def _label(r: dict) -> str:
    return r["layer"] + (f"/{r['omp_wait_policy']}" if r["omp_wait_policy"] else "")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--fluid", type=float, default=3e4)
    ap.add_argument("--steps", type=int, default=6)
    ap.add_argument("--budget", type=float, default=60.0, help="seconds of steps per config")
    ap.add_argument("--rounds", type=int, default=1, help="repeat all configs, interleaved")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=str(ROOT / "runs" / "threading_layer.json"))
    ap.add_argument("--_child", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args._child is not None:
        print(json.dumps(child(json.loads(args._child))))
        return 0
    if args.quick:
        args.fluid, args.steps, args.budget = 2e3, 2, 10.0
    spec = {"scene": block_scene(args.fluid), "steps": args.steps, "budget": args.budget}
    runs = []
    for rnd in range(args.rounds):
        for cfg in configs(args.quick):
            r = run_config(cfg, spec)
            r["round"] = rnd
            runs.append(r)
            msg = (f"{r['error'].splitlines()[-1]}" if "error" in r else
                   f"{r['s_per_step_median']:.3f} s/step ({r['steps']} steps, "
                   f"layer {r['layer_used']}, {r['numba_threads']} threads)")
            print(f"round {rnd} {_label(r):<14} threads={r['threads']}: {msg}", flush=True)

    summary = summarise(runs)
    print(f"\n{'config':<14} {'thr':>3} {'s/step':>7} {'vs own 1t':>9} {'vs wq 1t':>8}  "
          + " ".join(f"{p[:8]:>8}" for p in PHASES))
    for s in summary:
        own, wq = s["speedup_vs_own_1_thread"], s["speedup_vs_workqueue_1_thread"]
        print(f"{s['config']:<14} {s['threads']:>3} {s['s_per_step_median']:>7.3f} "
              f"{own if own else float('nan'):>9.2f} {wq if wq else float('nan'):>8.2f}  "
              + " ".join(f"{s['phases_median'][p]:>8.3f}" for p in PHASES))
    report = {
        "machine": {"python": platform.python_version(), "platform": platform.platform(),
                    "cpus": os.cpu_count(), "load_avg_start": os.getloadavg()},
        "command": "python benchmarks/threading_layer.py " + " ".join(
            argv if argv is not None else sys.argv[1:]),
        "scene": spec["scene"], "runs": runs, "summary": summary,
        "load_avg_end": os.getloadavg(),
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(report, indent=1))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
