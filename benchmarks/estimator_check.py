"""Check service.estimates against real runs of scenes NOT used in the cost-model fit.

For each scene: the estimate (particles in a step, steps, wall seconds) and the median of
--repeats `engine.run`s (report.json wall_s, frames and images off, after a warm-up that
takes the Numba compile out), then predicted / measured. alpha = "auto" runs from an empty
calibration cache, as the estimate assumes.

    /work/venv/bin/python benchmarks/estimator_check.py            # ~5-10 min on the VM
    /work/venv/bin/python benchmarks/estimator_check.py --only taro-demo --repeats 1 --append
    /work/venv/bin/python benchmarks/estimator_check.py --repredict   # no runs: the estimates
                                      # of service/cost_model.json against the measured times
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

VISC = {"viscosity": {"model": "laminar", "nu": 1e-6}}


SCENES: dict[str, dict] = {
    # 2-D still water, wide and shallow; default time step (force bound, no cap)
    "tank-2d-wide": {
        "dimensions": 2, "domain": {"min": [0, 0], "max": [0.4, 0.15]},
        "fluid": {"boxes": [{"min": [0, 0], "max": [0.4, 0.1]}]},
        "dx": 0.005, "duration": 0.5, "alpha": 0.0},
    # 2-D dam break, a taller and narrower column than Martin & Moyce's, viscosity on; ends
    # before the surge hits the far wall (at 0.3 s the impact blows the engine up)
    "dam-2d-tall": {
        "dimensions": 2, "domain": {"min": [0, 0], "max": [0.5, 0.3]},
        "fluid": {"boxes": [{"min": [0, 0], "max": [0.1, 0.2]}]},
        "dx": 0.004, "duration": 0.12, "time_step": {"cfl": 0.25, "max": 0.002},
        "alpha": 0.0, "effects": VISC},
    # 2-D dam break, 18k fluid particles, no viscosity
    "dam-2d-fine": {
        "dimensions": 2, "domain": {"min": [0, 0], "max": [0.8, 0.3]},
        "fluid": {"boxes": [{"min": [0, 0], "max": [0.2, 0.2]}]},
        "dx": 0.0015, "duration": 0.06, "alpha": 0.0},
    # 2-D water falling onto a step (an obstacle box), alpha = "auto" (calibration included)
    "step-2d-auto": {
        "dimensions": 2, "domain": {"min": [0, 0], "max": [0.3, 0.2]},
        "fluid": {"boxes": [{"min": [0, 0], "max": [0.08, 0.12]}]},
        "obstacles": {"boxes": [{"min": [0.15, 0], "max": [0.2, 0.03]}]},
        "dx": 0.004, "duration": 0.2, "time_step": {"cfl": 0.25, "max": 0.002},
        "alpha": "auto"},
    # 3-D still water, 4,000 fluid particles
    "tank-3d": {
        "dimensions": 3, "domain": {"min": [0, 0, 0], "max": [0.12, 0.12, 0.1]},
        "fluid": {"boxes": [{"min": [0, 0, 0], "max": [0.12, 0.12, 0.06]}]},
        "dx": 0.006, "duration": 0.2, "alpha": 0.0},
    # 3-D dam break, 12,000 fluid particles (about 45,000 in all), viscosity on
    "dam-3d": {
        "dimensions": 3, "domain": {"min": [0, 0, 0], "max": [0.4, 0.1, 0.2]},
        "fluid": {"boxes": [{"min": [0, 0, 0], "max": [0.1, 0.1, 0.15]}]},
        "dx": 0.005, "duration": 0.04, "time_step": {"cfl": 0.25, "max": 0.002},
        "alpha": 0.0, "effects": VISC},
}


def _demo() -> dict:
    """examples/taro_demo.json as shipped (dx 4 m, 2 s of still water, alpha "auto"), terrain
    paths made absolute."""
    data = json.loads((REPO / "examples" / "taro_demo.json").read_text())
    for ref in [data["terrain"], *data.get("structures", [])]:
        ref["stl"] = str(REPO / ref["stl"])
    return {k: v for k, v in data.items() if k not in ("version", "name", "outputs")}


# A terrain scene, the README's demo: run with --only taro-demo (it is not in the default set:
# about 2 minutes a run).
EXTRA = {"taro-demo": _demo}


def _scene(name: str, data: dict) -> dict:
    return {"version": 1, "name": name, "outputs": {"frames": [], "images": False}, **data}


def measure(name: str, data: dict, repeats: int) -> dict:
    import h5py
    import numpy as np

    import engine
    from engine.scene import load_scene
    from service.estimates import estimate

    scene = load_scene(_scene(name, data))
    est = estimate(scene)
    runs = []
    for _ in range(repeats):
        with tempfile.TemporaryDirectory(prefix="runup-check-") as out, \
                tempfile.TemporaryDirectory(prefix="runup-alpha-") as cache:
            os.environ["RUNUP_CACHE_DIR"] = cache
            try:
                rep = engine.run(scene, out).report
            except engine.SimulationError as exc:  # recorded, not a ratio
                return {"scene": name, "dimensions": scene.dimensions, "failed": str(exc),
                        "predicted": {"wall_s": est.wall_seconds, "steps": est.steps}}
            with h5py.File(Path(out) / "result.h5", "r") as f:
                active = float(np.mean(f["diagnostics/n_active"]))
        runs.append({"wall_s": rep["wall_s"], "steps": rep["steps"], "active_mean": active,
                     "particles": rep["particles"]["total"], "fluid": rep["particles"]["fluid"]})
    wall = statistics.median(r["wall_s"] for r in runs)
    r0 = runs[0]
    return {
        "scene": name, "dimensions": scene.dimensions, "particles": r0["particles"],
        "fluid": r0["fluid"], "duration": scene.duration,
        "predicted": {"wall_s": est.wall_seconds, "steps": est.steps,
                      "active": est.active_particles, "particles": est.particles,
                      "flowing": est.flowing, "error_band": est.error_band},
        "measured": {"wall_s": wall, "wall_s_runs": [r["wall_s"] for r in runs],
                     "steps": r0["steps"], "active": r0["active_mean"]},
        "ratio": {"wall_s": est.wall_seconds / wall, "steps": est.steps / r0["steps"],
                  "active": est.active_particles / r0["active_mean"]},
    }


def repredict(row: dict, data: dict) -> dict:
    """The row's estimate again from the current cost model (its measured runs kept)."""
    from engine.scene import load_scene
    from service.estimates import estimate

    est = estimate(load_scene(_scene(row["scene"], data)))
    row["predicted"].update(wall_s=est.wall_seconds, steps=est.steps,
                            active=est.active_particles, particles=est.particles,
                            flowing=est.flowing, error_band=est.error_band)
    if "measured" in row:
        m = row["measured"]
        row["ratio"] = {"wall_s": est.wall_seconds / m["wall_s"], "steps": est.steps / m["steps"],
                        "active": est.active_particles / m["active"]}
    row["repredicted"] = True
    return row


def table(rows: list[dict]) -> str:
    lines = ["| scene | dim | particles (fluid) | in a step: predicted / measured | steps: "
             "predicted / measured | wall s: predicted / measured (median) | ratio |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        if "failed" in r:
            lines.append(f"| {r['scene']} | {r['dimensions']} | - | - | - | - | failed: "
                         f"{r['failed']} |")
            continue
        p, m = r["predicted"], r["measured"]
        lines.append(
            f"| {r['scene']} | {r['dimensions']} | {r['particles']:,} ({r['fluid']:,}) | "
            f"{p['active']:,} / {m['active']:,.0f} | {p['steps']:,} / {m['steps']:,} | "
            f"{p['wall_s']:.3g} / {m['wall_s']:.3g} | **{r['ratio']['wall_s']:.2f}** |")
    return "\n".join(lines) + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--only", help="comma-separated scene names")
    ap.add_argument("--out", type=Path, default=REPO / "benchmarks" / "results" /
                    "estimator_check.json")
    ap.add_argument("--append", action="store_true",
                    help="add the rows to --out (replacing rows of the same scene)")
    ap.add_argument("--repredict", action="store_true",
                    help="no runs: recompute the estimates in --out with the current model")
    args = ap.parse_args()
    from engine.validation.ladder import warm_up
    from service.cost_model import load_model

    if args.repredict:
        out = json.loads(args.out.read_text())
        every = {**SCENES, **{k: f() for k, f in EXTRA.items()}}
        out["rows"] = [repredict(r, every[r["scene"]]) for r in out["rows"]]
        out["model_engine_commit"] = load_model().fit.get("engine_commit")
        args.out.write_text(json.dumps(out, indent=1) + "\n")
        print(table(out["rows"]))
        return 0

    names = args.only.split(",") if args.only else list(SCENES)
    scenes = {**SCENES, **{k: f() for k, f in EXTRA.items() if k in names}}
    print(f"warm-up: {warm_up():.1f} s", flush=True)
    started = time.time()
    rows = []
    for name in names:
        rows.append(measure(name, scenes[name], args.repeats))
        r = rows[-1]
        if "failed" in r:
            print(f"{name}: failed: {r['failed']}", flush=True)
            continue
        print(f"{name}: predicted {r['predicted']['wall_s']:.3g} s, measured "
              f"{r['measured']['wall_s']:.3g} s, ratio {r['ratio']['wall_s']:.2f} "
              f"(steps {r['ratio']['steps']:.2f}, active {r['ratio']['active']:.2f})",
              flush=True)
    model = load_model()
    run = {"repeats": args.repeats, "load_average": list(os.getloadavg()),
           "measured": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime(started))}
    for r in rows:
        r["run"] = run
    if args.append and args.out.exists():
        earlier = json.loads(args.out.read_text())
        for r in earlier["rows"]:
            r.setdefault("run", {k: earlier.get(k) for k in ("repeats", "load_average",
                                                              "measured")})
        rows = [r for r in earlier["rows"] if r["scene"] not in names] + rows
    out = {"engine_commit": model.fit.get("engine_commit"), "rows": rows}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(out, indent=1) + "\n")
    print(table(rows))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
