"""Monai Valley in 3-D against the laboratory: gauges 5, 7, 9 and the run-up near (5.1575, 1.88).

    /work/venv/bin/python benchmarks/monai_valley.py [--dx 0.05] [--duration 25]
        [--result DIR | --run-dir DIR | --checkpoint DIR] [--out runs/monai_valley.json]
        [--plot docs/images/monai_gauges.png]

Runs examples/monai_valley_wave.json (the laboratory input wave at x = 0 through the inflow
effect, reflective walls elsewhere, open top; watchdog on) at the given spacing, or with
--result analyses a finished run's directory instead; --checkpoint the latest checkpoint of an
unfinished one (--run-dir, interrupted or still running: gauges and run-up up to the
checkpoint's time, the given --dx). Needs the terrain STL
(`runup terrain monai`). Prints and writes per channel the peak amplitude and time against
the record and the RMS over 10-25 s (engine.validation.monai), the run-up, the wall time and
the watchdog's rollbacks; plots the three channels against the record.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.append(str(ROOT))  # after PYTHONPATH, so another checkout can be measured

import engine  # noqa: E402
from engine.checkpoint import load_checkpoint  # noqa: E402
from engine.progress import Progress  # noqa: E402
from engine.validation import monai  # noqa: E402

SCENE = ROOT / "examples" / "monai_valley_wave.json"
VALIDATION = ROOT.parent / "shared" / "validation"


def run(dx: float, duration: float, out: Path | None) -> Path:
    """Run into out (a new temporary directory if None); a checkpoint there every 100 steps
    lets an interrupted run be resumed by running again with the same --run-dir."""
    scene = json.loads(SCENE.read_text())
    scene.update(dx=dx, duration=duration)
    scene["terrain"]["stl"] = str(ROOT / scene["terrain"]["stl"])  # from any working directory
    scene["outputs"] = {"frames": [0.0, duration], "images": False}
    out = out or Path(tempfile.mkdtemp(prefix="runup-monai-"))
    out.mkdir(parents=True, exist_ok=True)
    print(f"running into {out}", file=sys.stderr, flush=True)
    engine.run(scene, out, progress=_print_progress, checkpoint_path=out / "checkpoint.h5")
    return out


def _print_progress(p: Progress) -> None:
    if p.step % 50 == 0:  # a line every 50 steps: a long run can be watched in its log
        eta = "?" if p.eta_s is None else f"{p.eta_s:.0f} s"
        print(f"t {p.time:.2f}/{p.duration:.0f} s, step {p.step}, wall {p.wall_elapsed:.0f} s, "
              f"eta {eta}", file=sys.stderr, flush=True)


def analyse(result_dir: Path) -> dict:
    h5 = result_dir / "result.h5"
    with h5py.File(h5, "r") as f:
        g = f["effects/gauges"]
        t_run, eta_run = g["time"][()], g["eta"][()]
        scene = json.loads(f.attrs["scene"])
    report = json.loads((result_dir / "report.json").read_text())
    return {**_gauges_and_runup(scene, t_run, eta_run, h5),
            "simulated_s": report["simulated_s"], "steps": report["steps"],
            "fluid": report["particles"]["fluid"],
            "rollbacks": report["watchdog"]["rollbacks"], "max_speed": report["max_speed"],
            "wall_s": report["wall_s"]}


def analyse_checkpoint(run_dir: Path, dx: float) -> dict:
    """The same figures from the latest checkpoint of an unfinished run (engine.checkpoint):
    the gauges' record so far, the inundation grid kept beside it, the wall time to it."""
    state, meta = load_checkpoint(run_dir / "checkpoint.h5")
    gauges = state.effects["gauges"]
    scene = {**json.loads(SCENE.read_text()), "dx": dx}
    grid = run_dir / "checkpoint.h5.inundation.h5"
    return {**_gauges_and_runup(scene, np.asarray(gauges["time"]), np.asarray(gauges["eta"]),
                                grid),
            "unfinished": True, "simulated_s": state.time, "steps": state.step,
            # At the first step, as the finished run's report counts them (the inflow adds more).
            "fluid": int(meta["diagnostics"]["n_fluid"][0]), "rollbacks": len(meta["events"]),
            "max_speed": max(meta["diagnostics"]["max_speed"]),
            "wall_s": meta["wall_before"]}


def _gauges_and_runup(scene: dict, t_run: np.ndarray, eta_run: np.ndarray,
                      inundation_h5: Path) -> dict:
    t_obs, observed = monai.measured_gauges(VALIDATION)
    names = [point["name"] for point in scene["effects"]["gauges"]["points"]]
    channels = {name: monai.gauge_errors(t_run, eta_run[:, names.index(name)], t_obs,
                                         observed[name]) for name in monai.CHANNELS}
    observed_runup = monai.observed_runup(VALIDATION)[0]["runup"]
    return {"dx": scene["dx"], "channels": channels, "runup": monai.runup_near(inundation_h5),
            "runup_observed": [min(observed_runup), max(observed_runup)],
            "series": {"t": t_run.tolist(),
                       **{n: eta_run[:, names.index(n)].tolist() for n in monai.CHANNELS}}}


def plot(summary: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t_obs, observed = monai.measured_gauges(VALIDATION)
    fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
    for ax, name in zip(axes, monai.CHANNELS, strict=True):
        keep = t_obs <= 25.0
        ax.plot(t_obs[keep], 100 * observed[name][keep], "k-", lw=1, label="laboratory")
        ax.plot(summary["series"]["t"], 100 * np.asarray(summary["series"][name]), "C0-",
                lw=1.2, label=f"Runup dx = {summary['dx']} m")
        e = summary["channels"][name]
        ax.set_title(f"{name}: peak {100 * e['peak_run']:.2f} cm vs {100 * e['peak_obs']:.2f} "
                     f"cm, at {e['peak_time_run']:.2f} s vs {e['peak_time_obs']:.2f} s, "
                     f"RMS {100 * e['rms']:.2f} cm", fontsize=9)
        ax.set_ylabel("eta (cm)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("t (s)")
    axes[-1].set_xlim(0, 25)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dx", type=float, default=0.05)
    ap.add_argument("--duration", type=float, default=25.0)
    ap.add_argument("--result", type=Path, help="analyse this finished run instead of running")
    ap.add_argument("--run-dir", type=Path, help="run (or resume a run) in this directory")
    ap.add_argument("--checkpoint", type=Path,
                    help="analyse the latest checkpoint of an unfinished run in this directory")
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "monai_valley.json")
    ap.add_argument("--plot", type=Path, default=ROOT / "runs" / "monai_gauges.png")
    args = ap.parse_args(argv)
    if args.checkpoint is not None:
        summary = analyse_checkpoint(args.checkpoint, args.dx)
    else:
        summary = analyse(args.result or run(args.dx, args.duration, args.run_dir))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(summary, indent=1))
    plot(summary, args.plot)
    print(f"dx {summary['dx']} m, {summary['fluid']} fluid, {summary['steps']} steps, "
          f"{summary['simulated_s']:.2f} s simulated, wall {summary['wall_s']} s, "
          f"rollbacks {summary['rollbacks']}, max speed {summary['max_speed']:.2f} m/s")
    for name, e in summary["channels"].items():
        print(f"  {name}: peak {100 * e['peak_run']:.2f} cm (lab {100 * e['peak_obs']:.2f}, "
              f"{100 * e['peak_error']:+.0f} %), at {e['peak_time_run']:.2f} s (lab "
              f"{e['peak_time_obs']:.2f}, {e['peak_time_error']:+.2f} s), RMS 10-"
              f"{e['window_end']:.0f} s {100 * e['rms']:.2f} cm")
    r = summary["runup"]
    reached = "no wet cell" if r["runup"] is None else f"{r['runup']:.3f} m"
    print(f"  run-up within {monai.RUNUP_RADIUS} m of {monai.RUNUP_POINT}: {reached} (grid "
          f"cell {r['cell']:.3g} m; observed {summary['runup_observed'][0]}-"
          f"{summary['runup_observed'][1]} m)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
