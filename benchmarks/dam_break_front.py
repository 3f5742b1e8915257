"""The Martin & Moyce (1952) dam-break front at one resolution, point by point.

    /work/venv/bin/python benchmarks/dam_break_front.py [--width-over-dx 40] [--h-over-dx 1.2]
        [--layers-mm 2,3,5] [--out runs/dam_break_front.json]

Runs engine.validation's scene (as tests/engine/test_validation.py does for a/dx = 10 and 20)
with the engine's watchdog, prints Z = x_front / a of the run and of the laboratory data at the
reference times T (T of the run shifted by dam_break.TIME_SHIFT) and the RMS, the same for the
residual height at the back wall (Table 6), and writes them as JSON. As a diagnostic, also the
RMS of the front of the water at least 2, 3 and 5 mm deep (dam_break.layer_front): how much of
the error is a thin tongue.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.append(str(ROOT))  # after PYTHONPATH, so another checkout can be measured

from engine.particles import FLUID  # noqa: E402
from engine.validation import cases, dam_break  # noqa: E402
from service.accuracy import DEFAULT_VALIDATION  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--width-over-dx", type=int, default=40)
    ap.add_argument("--h-over-dx", type=float, default=1.2)
    ap.add_argument("--layers-mm", default="2,3,5", help="depths of the diagnostic fronts")
    ap.add_argument("--wall-friction", action="store_true",
                    help="enable the wall_friction effect (smooth-wall law of the wall)")
    ap.add_argument("--wall-layer", action="store_true",
                    help="with --wall-friction, its wall layer's eddy viscosity too")
    ap.add_argument("--out", default=str(ROOT / "runs" / "dam_break_front.json"))
    args = ap.parse_args(argv)

    layers = [float(mm) for mm in args.layers_mm.split(",")]
    if args.wall_layer and not args.wall_friction:
        ap.error("--wall-layer needs --wall-friction")
    friction = {"wall_layer": args.wall_layer} if args.wall_friction else None
    scene = cases.dam_break_scene(2, args.width_over_dx, h_over_dx=args.h_over_dx,
                                  wall_friction=friction)

    def sample(sim):
        fluid = sim.state.position[sim.state.kind == FLUID]
        return cases.front_and_height(sim) + tuple(
            dam_break.layer_front(fluid, sim.scene.dx, mm / 1000) for mm in layers)

    tic = time.perf_counter()
    run = cases.track(scene, sample)
    wall = time.perf_counter() - tic
    fronts, heights = run["values"][:, 0], run["values"][:, 1]
    ref = dam_break.reference(DEFAULT_VALIDATION)
    href = dam_break.height_reference(DEFAULT_VALIDATION)
    z = dam_break.front_at_reference(run["times"], fronts, ref)
    h = dam_break.height_at_reference(run["times"], heights, href)
    rms = dam_break.rms_error(run["times"], fronts, ref)
    h_rms = dam_break.height_rms_error(run["times"], heights, href)
    for (t_ref, z_ref), z_run in zip(ref, z, strict=True):
        print(f"T = {t_ref:.2f}: Z lab {z_ref:.3f}, run {z_run:.3f} ({z_run - z_ref:+.3f})")
    for (tau_ref, h_ref), h_run in zip(href, h, strict=True):
        print(f"tau = {tau_ref:.2f}: H lab {h_ref:.3f}, run {h_run:.3f} ({h_run - h_ref:+.3f})")
    layer_rms = {f"{mm:g}": dam_break.rms_error(run["times"], run["values"][:, 2 + k], ref)
                 for k, mm in enumerate(layers)}
    print("front of the water at least d deep (diagnostic): "
          + ", ".join(f"d = {mm} mm RMS {r:.4f}" for mm, r in layer_rms.items()))
    print(f"a/dx = {args.width_over_dx}, h = {args.h_over_dx} dx"
          + (", wall friction" if args.wall_friction else "")
          + (" with its wall layer" if args.wall_layer else "") + f": front RMS {rms:.4f}, "
          f"residual height RMS {h_rms:.4f}, {run['steps']} steps, {run['rollbacks']} "
          f"rollbacks, {wall:.1f} s wall"
          + (f", failed: {run['failure']}" if run["failure"] else ""))
    out = {"width_over_dx": args.width_over_dx, "h_over_dx": args.h_over_dx,
           "wall_friction": args.wall_friction, "wall_layer": args.wall_layer, "rms": rms,
           "height_rms": h_rms, "layer_front_rms_by_depth_mm": layer_rms,
           "steps": run["steps"], "rollbacks": run["rollbacks"], "failure": run["failure"],
           "wall_s": wall, "T": ref[:, 0].tolist(), "Z_lab": ref[:, 1].tolist(),
           "Z_run": z.tolist(), "tau": href[:, 0].tolist(), "H_lab": href[:, 1].tolist(),
           "H_run": h.tolist()}
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
