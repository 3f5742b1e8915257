"""`runup bench accuracy`: run the accuracy ladder, fit the cost law, write JSON, a markdown
table and log-log plots of error against wall time.

Outputs (in --out): accuracy.json (every rung: settings, errors, wall times, particles,
steps), accuracy.md (the table), cost_model.json (or --model), images/accuracy_<case>.png (or
--images). The full ladder takes about 10 minutes on the idle project VM; --quick runs a tiny one
in seconds (a smoke test: its figures are not measurements).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
DEFAULT_VALIDATION = Path(os.environ.get("RUNUP_VALIDATION_DIR",
                                         REPO.parent / "shared" / "validation"))


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quick", action="store_true", help="a tiny ladder (seconds; smoke test)")
    p.add_argument("--out", type=Path, default=Path("runs/accuracy"))
    p.add_argument("--model", type=Path, help="where to write the fitted cost model "
                   "(default OUT/cost_model.json; service/cost_model.json is the one used)")
    p.add_argument("--images", type=Path, help="folder for the plots (default OUT/images)")
    p.add_argument("--repeats", type=int, help="timed runs per rung (default 3, quick 1)")
    p.add_argument("--budget", type=float, default=120.0,
                   help="a rung whose first timed run takes longer is not repeated (s)")
    p.add_argument("--validation-dir", type=Path, default=DEFAULT_VALIDATION)
    p.add_argument("--cases", help="comma-separated case names (default all)")
    p.add_argument("--refit", type=Path, metavar="ACCURACY_JSON",
                   help="no runs: fit and write everything again from an earlier accuracy.json")


def _commit() -> str:
    """The engine's commit: RUNUP_ENGINE_COMMIT (for a copy of the sources outside git), else
    git's HEAD."""
    if os.environ.get("RUNUP_ENGINE_COMMIT"):
        return os.environ["RUNUP_ENGINE_COMMIT"]
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, text=True,
                              capture_output=True, timeout=10).stdout.strip() or "unknown"
    except OSError:
        return "unknown"


def _alpha_calibration_s(dims: tuple[int, ...], repeats: int) -> dict[str, float]:
    """Wall seconds of alpha = "auto"'s calibration from an empty cache, per dimension."""
    from engine.alpha import calibrate_alpha
    from engine.validation.cases import CASES

    out = {}
    for d in dims:
        scene = CASES[f"dam_break_{d}d"].scene(10)
        times = []
        for _ in range(repeats):
            with tempfile.TemporaryDirectory(prefix="runup-alpha-") as cache:
                old = os.environ.get("RUNUP_CACHE_DIR")
                os.environ["RUNUP_CACHE_DIR"] = cache
                tic = time.perf_counter()
                calibrate_alpha(scene)
                times.append(time.perf_counter() - tic)
                if old is None:
                    os.environ.pop("RUNUP_CACHE_DIR")
                else:
                    os.environ["RUNUP_CACHE_DIR"] = old
        out[str(d)] = statistics.median(times)
    return out


# ---- from records to the cost law ------------------------------------------------------------
def _scene(rec: dict):  # noqa: ANN202 - engine.scene.Scene
    from engine.scene import Scene

    return Scene.model_validate(rec["scene"])


def _effects(scene) -> tuple[str, ...]:  # noqa: ANN001
    return tuple(sorted(k for k, v in scene.effects if v is not None))


def cost_rows(records: list[dict]) -> list:
    from service.cost_model import CostRow
    from service.estimates import uses_amg, water_drop

    rows = []
    for rec in records:
        t = rec.get("timing")
        if not t or not t["completed"] or not t.get("n_runs"):  # measured runs only
            continue
        sc = _scene(rec)
        rows.append(CostRow(dimensions=rec["dimensions"], particles=t["active_mean"],
                            steps=t["steps"], wall_s=t["wall_s"],
                            flowing=water_drop(sc) > sc.dx, effects=_effects(sc),
                            amg=uses_amg(sc, t["active_mean"]),
                            first_step_s=t.get("compile_s")))
    return rows


def fit_flow(records: list[dict]) -> dict[str, float]:
    """The flow-speed law of service.estimates from the moving-water runs: k in u_max =
    k sqrt(2 g H_drop), the median of their max speed over sqrt(2 g H_drop); then the ramp c
    in u = min(c g t, u_max) that best fits their step counts (least squares in log)."""
    from service.estimates import _g, expected_steps, water_drop

    runs = []
    for rec in records:
        t = rec.get("timing")
        sc = _scene(rec)
        if t and t["completed"] and t.get("n_runs") and water_drop(sc) > sc.dx:
            runs.append((sc, math.sqrt(2 * _g(sc) * water_drop(sc)), t))
    if not runs:
        return {"flow_speed_factor": 1.0, "flow_ramp": 1.0}
    k = statistics.median(t["max_speed"] / u for _, u, t in runs)
    ramps = np.exp(np.linspace(np.log(0.25), np.log(20.0), 161))
    misfit = [sum(math.log(expected_steps(sc, k * u, c, 801) / t["steps"]) ** 2
                  for sc, u, t in runs) for c in ramps]
    c = float(ramps[int(np.argmin(misfit))])
    ratios = [expected_steps(sc, k * u, c) / t["steps"] for sc, u, t in runs]
    return {"flow_speed_factor": float(k), "flow_ramp": c,
            "steps_predicted_over_measured": {"min": min(ratios), "max": max(ratios),
                                              "median": statistics.median(ratios)}}


def error_bands(records: list[dict]) -> dict:
    from engine.validation.cases import CASES

    bands = {}
    for name, case in CASES.items():
        pts = [[rec["resolution"], rec["errors"][case.metric]] for rec in records
               if rec["case"] == name and rec["ladder"] == "dx" and rec["status"] == "measured"]
        if pts:
            bands[name] = {"case": name, "reference": case.reference, "metric": case.metric,
                           "metric_label": case.metric_label,
                           "resolution_label": case.resolution_label,
                           "depth_per_resolution": case.depth_cells(1.0), "points": pts}
    return bands


def extrapolate(records: list[dict], model) -> None:  # noqa: ANN001
    """Fill in the rungs marked extrapolated: cost from the fitted law (service.estimates),
    error from a power law through the case's measured dx ladder."""
    from engine.validation.cases import CASES
    from service.estimates import estimate

    for rec in records:
        if rec["status"] != "extrapolated":
            continue
        est = estimate(_scene(rec), model)
        rec["timing"] = {"completed": True, "wall_s": est.wall_seconds, "steps": est.steps,
                         "active_mean": est.active_particles, "particles": {
                             "total": est.particles}, "n_runs": 0}
        case = CASES[rec["case"]]
        pts = [(r["resolution"], r["errors"][case.metric]) for r in records
               if r["case"] == rec["case"] and r["ladder"] == "dx" and r["status"] == "measured"
               and r["errors"][case.metric] > 0]
        rec["errors"] = {}
        if len(pts) >= 2:
            slope, icpt = np.polyfit(np.log([p[0] for p in pts]), np.log([p[1] for p in pts]), 1)
            rec["error_note"] = f"measured order of convergence {-slope:.2f}"
            if slope < 0:  # only a converging ladder says anything about finer rungs
                rec["errors"][case.metric] = float(np.exp(icpt + slope *
                                                          np.log(rec["resolution"])))
            else:
                rec["error_note"] += ": the error does not fall with dx, not extrapolated"


# ---- outputs ---------------------------------------------------------------------------------
def _fmt(v: float | None, digits: int = 3) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{v:.{digits}g}"


def table(records: list[dict]) -> str:
    from engine.validation.cases import CASES

    lines = ["| case | ladder | setting | fluid | in a step (mean) | steps | wall s (median, runs) "
             "| error | other measures | status |", "|---" * 10 + "|"]
    for rec in records:
        case = CASES[rec["case"]]
        t = rec.get("timing", {})
        err = rec.get("errors", {})
        others = ", ".join(f"{k} {_fmt(v)}" for k, v in err.items()
                           if k not in (case.metric, "reference_points"))
        if rec.get("error_note"):
            others = f"{others}; {rec['error_note']}" if others else rec["error_note"]
        fluid = (t.get("particles") or {}).get("fluid")
        if t.get("completed"):
            wall = f"{t['wall_s']:.3g} ({t['n_runs']})" if t["n_runs"] else f"~{t['wall_s']:.3g}"
        else:
            wall = f"failed after {t.get('elapsed_s', 0):.3g}" if t else "-"
        status = rec["status"]
        er = rec.get("error_run", {})
        if er.get("failure"):
            status += f": {er['failure']}"
        elif er.get("rollbacks"):
            status += f" ({er['rollbacks']} rollbacks)"
        lines.append(
            f"| {rec['case']} | {rec['ladder']} | {rec['label']} | {fluid or '-'} | "
            f"{_fmt(t.get('active_mean'), 4) if t else '-'} | {t.get('steps', '-')} | {wall} | "
            f"{_fmt(err.get(case.metric))} | {others or '-'} | {status} |")
    return "\n".join(lines) + "\n"


def plot(records: list[dict], images: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from engine.validation.cases import CASES

    images.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, case in CASES.items():
        recs = [r for r in records if r["case"] == name and r.get("timing", {}).get("completed")]
        if not any(case.metric in r.get("errors", {}) for r in recs):
            continue
        metrics = [case.metric]
        if name.startswith("still_tank"):
            metrics += ["spurious_speed_ratio", "surface_displacement_dx"]
        fig, axes = plt.subplots(1, len(metrics), figsize=(4.6 * len(metrics), 3.8),
                                 squeeze=False)
        for ax, metric in zip(axes[0], metrics, strict=True):
            _panel(ax, recs, metric, case)
        fig.suptitle(textwrap.fill(f"{name}: {case.reference}", 45 * len(metrics)), fontsize=9)
        failed = [r["label"] for r in records if r["case"] == name and r["status"] == "failed"]
        note = textwrap.fill("blew up (not plotted): " + "; ".join(failed), 80 * len(metrics))
        if failed:
            fig.text(0.01, 0.01, note, fontsize=7)
        fig.tight_layout(rect=(0, 0.03 * (note.count("\n") + 2) if failed else 0, 1, 1))
        path = images / f"accuracy_{name}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    return paths


def _panel(ax, recs: list[dict], metric: str, case) -> None:  # noqa: ANN001
    from matplotlib.ticker import FormatStrFormatter, LogLocator, NullFormatter

    styles = {"dx": "o-", "rtol": "s", "alpha": "^", "h_over_dx": "D", "viscosity": "v"}
    for ladder, style in styles.items():
        group = [r for r in recs if r["ladder"] == ladder and metric in r["errors"]]
        meas = [r for r in group if r["status"] != "extrapolated"]
        if meas:
            x = [r["timing"]["wall_s"] for r in meas]
            y = [max(r["errors"][metric], 1e-12) for r in meas]
            ax.plot(x, y, style, label=ladder if ladder != "dx" else "dx ladder")
            for k, (r, xi, yi) in enumerate(zip(meas, x, y, strict=True)):
                key, value = next(iter(r["params"].items()), ("", ""))
                tag = (str(r["resolution"]) if ladder == "dx"
                       else f"{key.replace('_over_dx', '/dx')} {value} @{r['resolution']}")
                if r["status"] == "failed":
                    tag += " (failed)"
                offset = (4, 4) if ladder == "dx" else (6, -10 - 8 * (k % 3))
                ax.annotate(tag, (xi, yi), textcoords="offset points", xytext=offset,
                            fontsize=6, color="black" if ladder == "dx" else "dimgrey")
        for r in recs:  # extrapolated cost without an error: a vertical line at its time
            if ladder == "dx" and r["status"] == "extrapolated" and metric not in r["errors"]:
                ax.axvline(r["timing"]["wall_s"], color="grey", ls=":", lw=1)
                ax.annotate(f"{r['resolution']}: cost extrap., error not known",
                            (r["timing"]["wall_s"], 0.5), xycoords=("data", "axes fraction"),
                            rotation=90, fontsize=6, ha="right", va="center")
        extra = [r for r in group if r["status"] == "extrapolated"]
        if extra:
            x = [r["timing"]["wall_s"] for r in extra]
            y = [r["errors"][metric] for r in extra]
            ax.plot(x, y, "o--", mfc="none", color="grey", label="extrapolated")
            for r, xi, yi in zip(extra, x, y, strict=True):
                ax.annotate(f"{r['resolution']} (extrap.)", (xi, yi), textcoords="offset points",
                            xytext=(4, 4), fontsize=7)
    ax.set_xscale("log")
    ax.set_yscale("log")
    for axis, (lo, hi) in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
        wide = math.log10(hi / lo) > 2  # over two decades: label the decades only
        axis.set_major_locator(LogLocator(subs=(1.0,) if wide else (1.0, 2.0, 5.0)))
        axis.set_major_formatter(FormatStrFormatter("%g"))
        axis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("wall time (s), median of runs")
    ax.set_ylabel(case.metric_label if metric == case.metric else metric)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)


def run(args: argparse.Namespace) -> int:
    from engine.validation import ladder
    from service.cost_model import fit, save_model

    rungs = ladder.quick_ladder() if args.quick else ladder.full_ladder()
    if args.cases:
        keep = set(args.cases.split(","))
        rungs = [r for r in rungs if r.case in keep]
    repeats = args.repeats or (1 if args.quick else 3)
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    started = time.time()
    if args.refit:
        earlier = json.loads(args.refit.read_text())
        records, repeats = earlier["records"], earlier["repeats"]
        fit_info = {k: earlier["cost_model"]["fit"].get(k) for k in
                    ("engine_commit", "measured", "quick", "load_average")}
        alpha_auto_s = earlier["cost_model"].get("alpha_auto_s", {})
        machine_s = earlier["machine_time_s"]
    else:
        print(f"warm-up (Numba compile or cache load): {ladder.warm_up():.1f} s", flush=True)
        records = ladder.run_ladder(rungs, args.validation_dir, repeats=repeats,
                                    budget_s=args.budget, log=lambda s: print(s, flush=True))
        fit_info = {"engine_commit": _commit(), "quick": bool(args.quick),
                    "measured": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime(started)),
                    "load_average": list(os.getloadavg())}
        dims = tuple(sorted({r.case.endswith("3d") + 2 for r in rungs}))
        alpha_auto_s = {} if args.quick else _alpha_calibration_s(dims, repeats)
        machine_s = time.time() - started
    rows = cost_rows(records)
    model = fit(rows)
    model.fit.update(**fit_info, **fit_flow(records))
    model.alpha_auto_s = alpha_auto_s
    model.error_bands = error_bands(records)
    extrapolate(records, model)
    model_path = save_model(model, args.model or out / "cost_model.json")
    result = {"engine_commit": model.fit["engine_commit"], "quick": model.fit["quick"],
              "repeats": repeats, "machine_time_s": machine_s,
              "records": records, "cost_model": model.to_json()}
    (out / "accuracy.json").write_text(json.dumps(result, indent=1, default=float) + "\n")
    md = table(records)
    (out / "accuracy.md").write_text(md)
    images = plot(records, args.images or out / "images")
    print(md)
    print(f"cost model: exponent {model.exponent}, {model.fit['predicted_over_measured']}")
    print(f"wrote {out / 'accuracy.json'}, {out / 'accuracy.md'}, {model_path}, "
          + ", ".join(str(p) for p in images))
    return 0
