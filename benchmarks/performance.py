"""Engine performance: particle-steps per second, seconds per step by phase, PPE iterations,
peak memory per particle, compile time, and wall seconds per simulated second.

    /work/venv/bin/python benchmarks/performance.py [--sizes 1e4,1e5] [--large] [--quick]
        [--steps N] [--dam-steps N] [--out runs/performance.json]

Cases (all 3-D, built from the scene JSON alone, alpha = 0, no viscosity, no outputs):
- still-water blocks: a fluid box (a x a x a/2 lattice sites, dx = 0.02 m) in a closed tank of
  the same footprint, of about 1e4 and 1e5 fluid particles (--large adds 4e5);
- a dam break: the SPHERIC Test 2 tank without its obstacle (3.22 x 1 x 1 m, a water column
  1.228 x 1 x 0.55 m at the -x end) at dx = 0.018 m, 1.16e5 fluid particles.
Each case runs in a fresh subprocess (its own ru_maxrss high-water mark). The child first
takes one step of a tiny scene, so that Numba's compilation (or cache load) is out of the
timings; then it runs warm-up steps (the cold start does two PPE solves and builds the AMG
hierarchy) and times the next steps. Figures are medians over those steps; the dam break also
reports totals (mean s/step includes the steps that rebuild the AMG hierarchy).
Compilation is measured separately: the first step of the tiny scene in a subprocess with an
empty Numba cache (cold compile) and again with that cache filled (cache load).
Peak memory: ru_maxrss after the whole run minus ru_maxrss after the tiny warm-up scene,
divided by the particle count (all particles, walls included, and fluid only).
The machine is shared: compare ratios within one run, not across runs.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the engine is imported in the child, after engine sets its environment
    from engine.particles import ParticleSet
    from engine.simulation import Simulation

ROOT = Path(__file__).resolve().parents[1]
PHASES = ("neighbours", "sums", "viscosity", "ppe_assembly", "ppe_solve", "shifting", "update")

BLOCK_DX = 0.02
DAM = {"domain": [3.22, 1.0, 1.0], "column": [1.228, 1.0, 0.55], "dx": 0.018}


# ---- scenes ---------------------------------------------------------------------------------
def block_scene(n_fluid: float, dx: float = BLOCK_DX) -> dict:
    """Still water: an a x a x a/2 block of lattice sites filling the tank's footprint, with
    four spacings of air above."""
    a = max(4, round((2.0 * n_fluid) ** (1.0 / 3.0)))
    lx, lz = a * dx, (a // 2) * dx
    return {
        "version": 1, "name": f"still-block-{a}", "dimensions": 3,
        "domain": {"min": [0, 0, 0], "max": [lx, lx, lz + 4 * dx]},
        "fluid": {"boxes": [{"min": [0, 0, 0], "max": [lx, lx, lz]}]},
        "dx": dx, "duration": 1, "time_step": {"cfl": 0.25, "max": 0.005}, "alpha": 0.0,
        "outputs": {"frames": [], "images": False},
    }


def dam_scene(dx: float = DAM["dx"]) -> dict:
    return {
        "version": 1, "name": "dam-break-3d", "dimensions": 3,
        "domain": {"min": [0, 0, 0], "max": DAM["domain"]},
        "fluid": {"boxes": [{"min": [0, 0, 0], "max": DAM["column"]}]},
        "dx": dx, "duration": 1, "time_step": {"cfl": 0.25, "max": 0.005}, "alpha": 0.0,
        "outputs": {"frames": [], "images": False},
    }


TINY = block_scene(300, dx=0.05)


# ---- child: one case in a fresh process -----------------------------------------------------
def _maxrss_bytes() -> int:
    import resource

    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return rss if sys.platform == "darwin" else rss * 1024  # Linux reports KiB


def make_sim(scene_dict: dict) -> tuple[Simulation, ParticleSet]:
    """A simulation of the scene from rest, alpha 0 (the benchmarks' cases), and its particles."""
    from engine.particles import build_particles
    from engine.scene import load_scene
    from engine.simulation import Simulation, State

    scene = load_scene(scene_dict)
    particles = build_particles(scene)
    return Simulation(scene, State.at_rest(particles), alpha=0.0), particles


def child(spec: dict) -> dict:
    t0 = time.perf_counter()
    import engine  # noqa: F401 - sets OMP_WAIT_POLICY and the cache dir before Numba loads

    import_s = time.perf_counter() - t0
    from engine.allocator import keep_freed_memory

    keep_freed_memory()  # as engine.run does
    import numba
    tiny, _ = make_sim(TINY)
    tic = time.perf_counter()
    tiny.step()
    first_step_s = time.perf_counter() - tic
    tic = time.perf_counter()
    tiny.step()
    second_step_s = time.perf_counter() - tic
    del tiny
    out = {"import_s": import_s, "tiny_first_step_s": first_step_s,
           "tiny_second_step_s": second_step_s,
           "numba_threads": numba.config.NUMBA_NUM_THREADS}
    if spec["kind"] == "compile":
        return out
    rss0 = _maxrss_bytes()

    tic = time.perf_counter()
    sim, particles = make_sim(spec["scene"])
    out["build_s"] = time.perf_counter() - tic
    n_total = len(particles.kind)
    out.update(n_particles=n_total, n_fluid=particles.n_fluid)
    records = []
    for k in range(spec["warmup"] + spec["steps"]):
        tic = time.perf_counter()
        rec = sim.step()
        wall = time.perf_counter() - tic
        if k >= spec["warmup"]:
            records.append((wall, rec))
    rss1 = _maxrss_bytes()
    walls = [w for w, _ in records]
    out["steps"] = len(records)
    out["warmup"] = spec["warmup"]
    out["s_per_step_median"] = statistics.median(walls)
    out["s_per_step_mean"] = statistics.fmean(walls)
    out["s_per_step_all"] = walls
    out["phases_median"] = {p: statistics.median(r.phases.get(p, 0.0) for _, r in records)
                            for p in PHASES}
    out["phases_mean"] = {p: statistics.fmean(r.phases.get(p, 0.0) for _, r in records)
                          for p in PHASES}
    out["ppe_iterations_median"] = statistics.median(r.values["ppe_iterations"]
                                                     for _, r in records)
    out["ppe_iterations_all"] = [int(r.values["ppe_iterations"]) for _, r in records]
    out["ppe_residual_max"] = max(r.values["ppe_residual"] for _, r in records)
    out["n_active_median"] = statistics.median(r.values["n_active"] for _, r in records)
    out["ppe_method"] = sim.solver.method_for(int(out["n_active_median"]))
    n_fluid = particles.n_fluid
    out["fluid_particle_steps_per_s"] = n_fluid / out["s_per_step_median"]
    out["peak_rss_delta_bytes"] = rss1 - rss0
    out["peak_bytes_per_particle"] = (rss1 - rss0) / n_total
    out["peak_bytes_per_fluid_particle"] = (rss1 - rss0) / n_fluid
    out["peak_rss_bytes"] = rss1
    dts = [r.values["dt"] for _, r in records]
    out["dt_all"] = dts
    out["dt_mean"] = statistics.fmean(dts)
    out["simulated_s"] = sum(dts)
    out["max_speed_last"] = records[-1][1].values["max_speed"]
    out["time_last"] = sim.state.time
    return out


def run_child(spec: dict, env_extra: dict | None = None, timeout: float = 900) -> dict:
    env = dict(os.environ)
    env.update(env_extra or {})
    proc = subprocess.run(
        [sys.executable, str(Path(__file__).resolve()), "--_child", json.dumps(spec)],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout,
    )
    if proc.returncode != 0:
        raise RuntimeError(f"child failed ({spec['name']}):\n{proc.stderr[-3000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


# ---- parent ---------------------------------------------------------------------------------
def _parse_sizes(text: str) -> list[float]:
    return [float(s) for s in text.split(",") if s.strip()]


def dam_extrapolation(res: dict, scene: dict) -> dict:
    """Wall seconds per simulated second from the steps run, and extrapolated to the flow:
    (a) with the mean dt of the measured steps (early in the collapse, when the fluid is still
    slow: optimistic), (b) with the CFL step at the surge-front speed 2 sqrt(g H) of the
    Ritter solution, dt = C h / (2 sqrt(g H)), capped by time_step.max (what most of the first
    simulated second runs at)."""
    import math

    h = scene["dx"]
    height = scene["fluid"]["boxes"][0]["max"][2]
    cfl = scene["time_step"]["cfl"]
    dt_front = min(cfl * h / (2.0 * math.sqrt(9.81 * height)), scene["time_step"]["max"])
    mean_step = res["s_per_step_mean"]
    return {
        "measured_wall_s": sum(res["s_per_step_all"]),
        "measured_simulated_s": res["simulated_s"],
        "wall_s_per_sim_s_measured": sum(res["s_per_step_all"]) / res["simulated_s"],
        "dt_front": dt_front,
        "front_speed": 2.0 * math.sqrt(9.81 * height),
        "wall_s_per_sim_s_at_front_dt": mean_step / dt_front,
        "steps_per_sim_s_at_front_dt": 1.0 / dt_front,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", default="1e4,1e5", help="fluid particle counts of the blocks")
    ap.add_argument("--large", action="store_true", help="add the 4e5 block (minutes)")
    ap.add_argument("--steps", type=int, default=None, help="timed steps per block")
    ap.add_argument("--warmup", type=int, default=2)
    ap.add_argument("--dam-steps", type=int, default=30)
    ap.add_argument("--no-dam", action="store_true")
    ap.add_argument("--no-compile", action="store_true", help="skip the cold-compile run")
    ap.add_argument("--quick", action="store_true", help="small smoke run (< 30 s)")
    ap.add_argument("--out", default=str(ROOT / "runs" / "performance.json"))
    ap.add_argument("--_child", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args._child is not None:
        print(json.dumps(child(json.loads(args._child))))
        return 0

    sizes = _parse_sizes(args.sizes)
    if args.large:
        sizes.append(4e5)
    dam = dam_scene()
    dam_steps = args.dam_steps
    if args.quick:
        sizes, dam, dam_steps = [2e3], dam_scene(dx=0.09), 4
        args.no_compile = True

    report: dict = {
        "machine": {"python": platform.python_version(), "platform": platform.platform(),
                    "cpus": os.cpu_count(),
                    "load_avg_start": os.getloadavg()},
        "command": " ".join([Path(sys.executable).name, "benchmarks/performance.py"]
                            + (argv if argv is not None else sys.argv[1:])),
        "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "quick": args.quick,
    }

    # Compilation: an empty cache, then the same cache filled.
    if not args.no_compile:
        with tempfile.TemporaryDirectory(prefix="runup-numba-") as cache:
            cold = run_child({"kind": "compile", "name": "cold"}, {"NUMBA_CACHE_DIR": cache})
            warm = run_child({"kind": "compile", "name": "cached"}, {"NUMBA_CACHE_DIR": cache})
        report["compile"] = {
            "cold_first_step_s": cold["tiny_first_step_s"],
            "cached_first_step_s": warm["tiny_first_step_s"],
            "steady_step_s": warm["tiny_second_step_s"],
            "import_s": warm["import_s"],
            "note": "first step of a 300-particle 3-D block; cold = empty NUMBA_CACHE_DIR",
        }
        print(f"compile: cold first step {cold['tiny_first_step_s']:.1f} s, "
              f"from cache {warm['tiny_first_step_s']:.2f} s, "
              f"then {warm['tiny_second_step_s'] * 1e3:.1f} ms/step", flush=True)

    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)

    def save() -> None:  # after every case, so that a later failure keeps what was measured
        out.write_text(json.dumps(report, indent=1))

    save()
    blocks = []
    report["blocks"] = blocks
    for n in sizes:
        steps = args.steps or (3 if args.quick else 10 if n <= 2e4 else 6 if n <= 2e5 else 3)
        scene = block_scene(n)
        res = run_child({"kind": "case", "name": scene["name"], "scene": scene,
                         "warmup": 1 if args.quick else args.warmup, "steps": steps})
        res["case"] = "still-block"
        res["target_fluid"] = n
        res["scene"] = scene
        blocks.append(res)
        save()
        print(f"block {res['n_fluid']:>7d} fluid: {res['s_per_step_median']:.3f} s/step, "
              f"{res['fluid_particle_steps_per_s']:.3g} fluid particle-steps/s", flush=True)

    if not args.no_dam:
        res = run_child({"kind": "case", "name": "dam", "scene": dam,
                         "warmup": 1 if args.quick else 2, "steps": dam_steps})
        res["case"] = "dam-break"
        res["scene"] = dam
        res.update(dam_extrapolation(res, dam))
        report["dam_break"] = res
        print(f"dam break {res['n_fluid']} fluid: {res['s_per_step_median']:.3f} s/step "
              f"(mean {res['s_per_step_mean']:.3f}), dt mean {res['dt_mean']:.2e} s", flush=True)

    report["load_avg_end"] = os.getloadavg()
    save()
    print_table(report)
    print(f"wrote {out}")
    return 0


def print_table(report: dict) -> None:
    rows = list(report.get("blocks", []))
    if "dam_break" in report:
        rows.append(report["dam_break"])
    head = (f"{'case':<12} {'fluid':>8} {'active':>8} {'s/step':>7} {'pstep/s':>9} "
            + " ".join(f"{p[:8]:>8}" for p in PHASES)
            + f" {'PPE it':>6} {'B/part':>7} {'method':>6}")
    print()
    print(head)
    print("-" * len(head))
    for r in rows:
        ph = r["phases_median"]
        print(f"{r['case']:<12} {r['n_fluid']:>8d} {int(r['n_active_median']):>8d} "
              f"{r['s_per_step_median']:>7.3f} {r['fluid_particle_steps_per_s']:>9.3g} "
              + " ".join(f"{ph[p]:>8.3f}" for p in PHASES)
              + f" {r['ppe_iterations_median']:>6.1f} {r['peak_bytes_per_particle']:>7.0f}"
              f" {r['ppe_method']:>6}")
    if "dam_break" in report:
        d = report["dam_break"]
        print(f"\ndam break: {d['steps']} steps, {d['measured_simulated_s']:.3f} s simulated in "
              f"{d['measured_wall_s']:.1f} s wall -> {d['wall_s_per_sim_s_measured']:.0f} s per "
              f"simulated s (early, slow fluid); at the front-speed dt {d['dt_front']:.2e} s: "
              f"{d['wall_s_per_sim_s_at_front_dt']:.0f} s per simulated s")
    if "compile" in report:
        c = report["compile"]
        print(f"compile: cold {c['cold_first_step_s']:.1f} s, "
              f"cached {c['cached_first_step_s']:.2f} s")


if __name__ == "__main__":
    sys.exit(main())
