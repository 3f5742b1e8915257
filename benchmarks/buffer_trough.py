"""The inflow buffer drawing back (a wave trough): a 2-D tank 1 m long, 0.135 m of still water
(Monai's depth at its wave maker; on the lattice, the nearest whole number of spacings), whose
-x side is the buffer; eta falls to a constant trough from t = 0 to 0.3 s, so the buffer
withdraws at the long-wave speed and its columns re-enter the strip one after another. Stepped
without the watchdog.

    /work/venv/bin/python benchmarks/buffer_trough.py [--duration 3] [--out FILE]

For each (dx, trough): the largest speed of any fluid particle and the largest density error.
The water should follow at about the buffer's own speed (3.4 cm/s at -4 mm); anything well
above that is a numerical spike at the buffer.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.append(str(ROOT))  # after PYTHONPATH, so another checkout can be measured

from engine.particles import build_particles  # noqa: E402
from engine.scene import Scene  # noqa: E402
from engine.simulation import Simulation, State  # noqa: E402

DEPTH = 0.135
CASES = ((0.025, -0.004), (0.02, -0.004), (0.03, -0.004), (0.025, -0.008), (0.025, -0.002),
         (0.0125, -0.004))


def tank(dx: float, trough: float, duration: float) -> Scene:
    return Scene.model_validate({
        "dimensions": 2, "domain": {"min": [0, 0], "max": [1.0, 0.3]},
        "fluid": {"boxes": [{"min": [0, 0], "max": [1.0, DEPTH]}]},
        "still_water_level": DEPTH, "dx": dx, "duration": duration, "alpha": 0.0,
        "time_step": {"cfl": 0.25},
        "effects": {"inflow": {"side": "-x", "series": [[0, 0], [0.3, trough], [10, trough]]}}})


def measure(dx: float, trough: float, duration: float) -> dict:
    scene = tank(dx, trough, duration)
    particles = build_particles(scene)
    sim = Simulation(scene, State.at_rest(particles), alpha=0.0, particles=particles)
    fastest = density_error = 0.0
    t0 = time.perf_counter()
    while sim.state.time < duration:
        values = sim.step().values
        fastest = max(fastest, values["max_speed"])
        density_error = max(density_error, values["density_error_max"])
    return {"dx": dx, "trough_m": trough, "steps": sim.state.step, "max_speed": fastest,
            "density_error_max": density_error, "wall_s": time.perf_counter() - t0}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=3.0)
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "buffer_trough.json")
    args = ap.parse_args(argv)
    rows = []
    for dx, trough in CASES:
        row = measure(dx, trough, args.duration)
        rows.append(row)
        print(f"dx {dx} m, trough {1000 * trough:.0f} mm: largest speed {row['max_speed']:.2f} "
              f"m/s, density error {row['density_error_max']:.2f}, {row['steps']} steps")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"duration_s": args.duration, "rows": rows}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
