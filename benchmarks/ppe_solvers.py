"""PPE solvers on systems taken from real steps: pyamg SA-preconditioned CG vs Jacobi CG.

    /work/venv/bin/python benchmarks/ppe_solvers.py [--quick] [--max-rows 2.5e5]
        [--out runs/ppe_solvers.json]

Systems: each case runs the engine (engine.simulation.Simulation) for a few steps and keeps
the PPE systems (A, b, x0) that the step hands to its PressureSolver, x0 being the warm start
from the previous pressure. Cases: 2-D and 3-D still tanks and 2-D and 3-D dam breaks at
several sizes (matrix rows from about 1e3 to 2e5; the rows are the active particles, walls and
free-surface particles included as identity rows, which is the size PressureSolver.method_for
compares with AUTO_AMG_THRESHOLD).
On the last captured system, with the engine's own PressureSolver code paths, to rtol 1e-6:
- "cg": Jacobi-preconditioned CG, warm start;
- "amg setup": the smoothed-aggregation hierarchy (PressureSolver._build);
- "amg reused": CG with a V-cycle of the hierarchy built on the previous step's matrix
  (what a step costs while the hierarchy is kept), and in turn with it the same V-cycle as
  pyamg's `aspreconditioner` applies it ("pyamg s": two residual norms more, see
  engine/ppe/v_cycle.py);
- "amg fresh": setup + solve on the same matrix (what a step costs after a rebuild).
Medians of --reps repetitions (setup: fewer above 5e4 rows). maxiter is raised to 5000 here
so that the iteration counts are the true ones (the engine caps at its scene's maxiter).
Per step, AMG costs solve_reused + setup / K with K the steps between hierarchy rebuilds; K is
measured in the capture runs (sim.rebuild calls and stale rebuilds) and reported.
The crossover is the smallest size from which AMG (amortised with the measured K, and,
stricter, with a rebuild every step) beats CG in every case kind.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
RTOL = 1e-6
MAXITER = 5000


def still_scene(dim: int, n_fluid: float) -> dict:
    if dim == 2:
        a = max(8, round(math.sqrt(2.0 * n_fluid)))
        dx = 0.01
        lx, lz = a * dx, (a // 2) * dx
        dom = {"min": [0, 0], "max": [lx, lz + 4 * dx]}
        box = {"min": [0, 0], "max": [lx, lz]}
    else:
        a = max(6, round((2.0 * n_fluid) ** (1 / 3)))
        dx = 0.02
        lx, lz = a * dx, (a // 2) * dx
        dom = {"min": [0, 0, 0], "max": [lx, lx, lz + 4 * dx]}
        box = {"min": [0, 0, 0], "max": [lx, lx, lz]}
    return _scene(dim, f"still-{dim}d", dom, box, dx)


def dam_scene(dim: int, n_fluid: float) -> dict:
    """The SPHERIC Test 2 tank without obstacle (3-D), its x-z section in 2-D."""
    if dim == 2:
        dx = math.sqrt(1.228 * 0.55 / n_fluid)
        dom = {"min": [0, 0], "max": [3.22, 1.0]}
        box = {"min": [0, 0], "max": [1.228, 0.55]}
    else:
        dx = (1.228 * 1.0 * 0.55 / n_fluid) ** (1 / 3)
        dom = {"min": [0, 0, 0], "max": [3.22, 1.0, 1.0]}
        box = {"min": [0, 0, 0], "max": [1.228, 1.0, 0.55]}
    return _scene(dim, f"dam-{dim}d", dom, box, round(dx, 6))


def _scene(dim, name, dom, box, dx) -> dict:
    return {"version": 1, "name": name, "dimensions": dim, "domain": dom,
            "fluid": {"boxes": [box]}, "dx": dx, "duration": 10,
            "time_step": {"cfl": 0.25, "max": 0.005}, "alpha": 0.0,
            "solver": {"method": "cg", "maxiter": MAXITER},
            "outputs": {"frames": [], "images": False}}


def capture(scene_dict: dict, steps: int) -> dict:
    """Run `steps` steps and keep the PPE systems of the last two solves."""
    from engine.particles import build_particles
    from engine.scene import load_scene
    from engine.simulation import Simulation, State

    scene = load_scene(scene_dict)
    particles = build_particles(scene)
    sim = Simulation(scene, State.at_rest(particles), alpha=0.0)
    systems: list = []
    rebuilds = [0]
    solve, rebuild = sim.solver.solve, sim.rebuild

    def keep(matrix, rhs, x0, fixed, labels):  # noqa: ANN001, ANN202
        systems.append((matrix, rhs.copy(), x0.copy(), fixed.copy()))
        del systems[:-2]
        return solve(matrix, rhs, x0, fixed=fixed, labels=labels)

    def count_rebuild() -> None:
        rebuilds[0] += 1
        rebuild()

    sim.solver.solve = keep
    sim.rebuild = count_rebuild
    tic = time.perf_counter()
    for _ in range(steps):
        sim.step()
    return {"systems": systems, "rebuilds": rebuilds[0], "steps": steps,
            "n_fluid": particles.n_fluid, "capture_s": time.perf_counter() - tic,
            "time": sim.state.time,
            "max_speed": float(np.sqrt((sim.state.velocity**2).sum(1)).max())}


def _timed(fn, reps: int):  # noqa: ANN001, ANN202
    times, out = [], None
    for _ in range(reps):
        tic = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - tic)
    return statistics.median(times), out


def _timed_pair(fn_a, fn_b, reps: int):  # noqa: ANN001, ANN202
    """Medians of fn_a and fn_b run in turn, so that the machine's swings fall on both."""
    times_a, times_b, out_a = [], [], None
    for _ in range(reps):
        t_a, out_a = _timed(fn_a, 1)
        times_a.append(t_a)
        times_b.append(_timed(fn_b, 1)[0])
    return statistics.median(times_a), statistics.median(times_b), out_a


def measure(cap: dict, reps: int) -> dict:
    from engine.ppe.solve import PressureSolver
    from engine.ppe.v_cycle import VCycle

    (a_prev, _, _, _), (a, b, x0, fixed) = cap["systems"][-2], cap["systems"][-1]
    n = a.shape[0]
    bnorm = float(np.linalg.norm(b[~fixed]))  # as PressureSolver.solve measures it
    atol = RTOL * bnorm
    row_nnz = np.diff(a.indptr)
    unknowns = int(np.count_nonzero(row_nnz > 1))

    def resid(x: np.ndarray) -> float:
        return float(np.linalg.norm(b - a @ x)) / bnorm

    cg = PressureSolver("cg", RTOL, MAXITER)
    t_cg, (x_cg, st_cg) = _timed(lambda: cg.solve(a, b, x0, fixed=fixed), reps)

    amg = PressureSolver("amg", RTOL, MAXITER)
    setup_reps = reps if n < 50_000 else 1
    t_setup, _ = _timed(lambda: amg._build(a_prev), setup_reps)
    reused_m = VCycle(amg._hierarchy)
    # pyamg's own application of the same cycle (two residual norms more), for the ratio
    pyamg_m = amg._hierarchy.aspreconditioner(cycle="V")
    levels = len(amg._hierarchy.levels)
    complexity = float(amg._hierarchy.operator_complexity())
    t_reused, t_reused_pyamg, (x_r, it_r, _) = _timed_pair(
        lambda: amg._cg(a, b, x0, reused_m, MAXITER, atol),
        lambda: amg._cg(a, b, x0, pyamg_m, MAXITER, atol), reps)
    amg._build(a)
    fresh_m = VCycle(amg._hierarchy)
    t_fresh_solve, (x_f, it_f, _) = _timed(lambda: amg._cg(a, b, x0, fresh_m, MAXITER, atol),
                                           reps)
    matvec_t, _ = _timed(lambda: a @ b, 5)
    return {
        "rows": n, "unknowns": unknowns, "nnz": int(a.nnz), "nnz_per_row": a.nnz / n,
        "cg_s": t_cg, "cg_iterations": st_cg.iterations, "cg_residual": resid(x_cg),
        "amg_setup_s": t_setup, "amg_levels": levels, "amg_operator_complexity": complexity,
        "amg_reused_solve_s": t_reused, "amg_reused_iterations": it_r,
        "amg_reused_residual": resid(x_r), "amg_reused_pyamg_apply_s": t_reused_pyamg,
        "amg_fresh_solve_s": t_fresh_solve, "amg_fresh_iterations": it_f,
        "amg_fresh_residual": resid(x_f),
        "amg_fresh_total_s": t_setup + t_fresh_solve,
        "matvec_s": matvec_t,
    }


CASES_FULL = [
    ("still", 2, [1e3, 1e4, 5e4, 1.5e5], 3),
    ("still", 3, [1e3, 4e3, 1.5e4, 5e4, 1.2e5], 3),
    ("dam", 2, [1e3, 1e4, 5e4, 1.5e5], 12),
    ("dam", 3, [2e3, 1e4, 4e4, 1e5], 10),
]
CASES_QUICK = [("still", 2, [1e3], 3), ("still", 3, [1e3], 3), ("dam", 3, [2e3], 6)]


def crossover(rows: list[dict]) -> dict:
    """Per case kind: the smallest size from which AMG is faster in every larger size too."""
    out = {}
    for kind in sorted({r["kind"] for r in rows}):
        rs = sorted((r for r in rows if r["kind"] == kind), key=lambda r: r["rows"])
        for key in ("amg_amortised_s", "amg_every_step_s", "amg_reused_solve_s"):
            first = None
            for k in range(len(rs)):
                if all(r[key] < r["cg_s"] for r in rs[k:]):
                    first = rs[k]["rows"]
                    break
            out[f"{kind}:{key}"] = first
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--max-rows", type=float, default=2.5e5,
                    help="skip sizes whose estimated matrix rows exceed this")
    ap.add_argument("--only", default=None, help="comma list of case kinds, e.g. dam-3d")
    ap.add_argument("--out", default=str(ROOT / "runs" / "ppe_solvers.json"))
    args = ap.parse_args(argv)
    import engine  # noqa: F401 - OMP_WAIT_POLICY and the cache dir before Numba loads
    from engine.particles import estimate_particle_count
    from engine.ppe.solve import AUTO_AMG_THRESHOLD
    from engine.scene import load_scene

    cases = CASES_QUICK if args.quick else CASES_FULL
    only = set(args.only.split(",")) if args.only else None
    rows = []
    head = (f"{'case':<9} {'fluid':>7} {'rows':>7} {'nnz/r':>5} {'cg s':>7} {'it':>5} "
            f"{'setup s':>8} {'reuse s':>8} {'it':>4} {'pyamg s':>8} {'fresh s':>8} {'it':>4} "
            f"{'K':>5} "
            f"{'amort s':>8} {'winner':>6}")
    print(head, flush=True)
    for kind, dim, sizes, steps in cases:
        name = f"{kind}-{dim}d"
        if only and name not in only:
            continue
        for size in sizes:
            sd = (still_scene if kind == "still" else dam_scene)(dim, size)
            if estimate_particle_count(load_scene(sd)) > 2 * args.max_rows:
                continue
            cap = capture(sd, steps)
            shapes = [sy[0].shape for sy in cap["systems"]]
            if len(shapes) < 2 or shapes[-1] != shapes[-2]:
                cap = capture(sd, steps + 1)  # a re-ordering between the last two: one more
            m = measure(cap, args.reps)
            if m["rows"] > args.max_rows:
                continue
            # Steps per hierarchy rebuild: the re-orderings seen in the capture run (the
            # initial one excluded, at least one counted);
            # still water never re-orders: only the stale rule rebuilds; take 50 steps.
            k_steps = steps / max(cap["rebuilds"], 1) if kind == "dam" else 50.0
            m.update(kind=name, target_fluid=size, n_fluid=cap["n_fluid"], dx=sd["dx"],
                     capture_steps=steps, capture_rebuilds=cap["rebuilds"],
                     steps_per_rebuild=k_steps, capture_time=cap["time"],
                     capture_max_speed=cap["max_speed"])
            m["amg_amortised_s"] = m["amg_reused_solve_s"] + m["amg_setup_s"] / k_steps
            m["amg_every_step_s"] = m["amg_fresh_total_s"]
            m["winner"] = "amg" if m["amg_amortised_s"] < m["cg_s"] else "cg"
            rows.append(m)
            _save(args.out, {"partial": True, "rows": rows})
            print(f"{name:<9} {m['n_fluid']:>7d} {m['rows']:>7d} {m['nnz_per_row']:>5.0f} "
                  f"{m['cg_s']:>7.3f} {m['cg_iterations']:>5d} {m['amg_setup_s']:>8.3f} "
                  f"{m['amg_reused_solve_s']:>8.3f} {m['amg_reused_iterations']:>4d} "
                  f"{m['amg_reused_pyamg_apply_s']:>8.3f} {m['amg_fresh_total_s']:>8.3f} "
                  f"{m['amg_fresh_iterations']:>4d} "
                  f"{k_steps:>5.1f} {m['amg_amortised_s']:>8.3f} {m['winner']:>6}", flush=True)
    cross = crossover(rows)
    print("\ncrossover (smallest rows from which AMG wins at every larger size; None = never):")
    for k, v in cross.items():
        print(f"  {k:<40} {v}")
    report = {
        "machine": {"python": platform.python_version(), "platform": platform.platform(),
                    "cpus": os.cpu_count(), "load_avg_start": os.getloadavg()},
        "command": "python benchmarks/ppe_solvers.py " + " ".join(
            argv if argv is not None else sys.argv[1:]),
        "rtol": RTOL, "maxiter": MAXITER, "reps": args.reps,
        "auto_amg_threshold_in_code": AUTO_AMG_THRESHOLD,
        "rows": rows, "crossover": cross, "load_avg_end": os.getloadavg(),
    }
    print(f"wrote {_save(args.out, report)}")
    return 0


def _save(path: str, report: dict) -> Path:
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(report, indent=1))
    return out


if __name__ == "__main__":
    sys.exit(main())
