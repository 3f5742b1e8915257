"""What the input side does with a wave that comes back: a 2-D basin 1 m long, 0.1 m of still
water, a reflecting wall at +x; through the -x side a 1 cm pulse, eta = A sin^2(pi t / 0.8 s)
for 0.8 s, after which the record ends. The wall sends the pulse back to the side at about
2.4 s, and what the side reflects passes the gauge at 2.9 s (the long-wave speed is 0.99 m/s).
Run by engine.run (the watchdog on), alpha 0.05.

    /work/venv/bin/python benchmarks/input_reflection.py [--dx 0.01 0.005] [--out FILE]

Two inputs per spacing: the record alone (the buffer's velocity from the outgoing
characteristic, radiating after the record; engine/effects/inflow_radiation.py) and the
record with its simple-wave velocity given as a third column (the buffer a piston, at rest
after the record). For each: the share of the pulse's volume still in the basin at the end;
at a gauge at x = 0.5 m the mean surface over the second in which the incident pulse passes,
then the pulse from the wall, then what the input side sends back (centred on the long-wave
travel times; a mean, as the pulse is one-signed and the gauge's particle-scale noise
averages out), the last two's ratio the side's reflection coefficient; the buffer's fastest
withdrawal against the returning wave's long-wave velocity; the largest speed.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.append(str(ROOT))  # after PYTHONPATH, so another checkout can be measured

from results_file import write_results  # noqa: E402

import engine  # noqa: E402
from engine.scene import Scene  # noqa: E402

G, DEPTH, AMPLITUDE, PULSE, LENGTH, GAUGE, DURATION = 9.81, 0.1, 0.01, 0.8, 1.0, 0.5, 3.6
ALPHA = 0.05


def basin(dx: float, give_velocity: bool) -> tuple[Scene, float]:
    """The scene and the pulse's volume per unit width, W integral of u (d + eta) dt."""
    t = np.linspace(0.0, PULSE, 33)
    eta = AMPLITUDE * np.sin(np.pi * t / PULSE) ** 2
    u = 2 * (np.sqrt(G * (DEPTH + eta)) - math.sqrt(G * DEPTH))
    rows = np.column_stack([t, eta, u] if give_velocity else [t, eta]).tolist()
    scene = Scene.model_validate({
        "dimensions": 2, "domain": {"min": [0, 0], "max": [LENGTH, 2 * DEPTH]},
        "fluid": {"boxes": [{"min": [0, 0], "max": [LENGTH, DEPTH]}]},
        "still_water_level": DEPTH, "dx": dx, "duration": DURATION, "alpha": ALPHA,
        "time_step": {"cfl": 0.25}, "outputs": {"frames": [], "images": False},
        "effects": {"inflow": {"side": "-x", "series": rows},
                    "gauges": {"points": [{"name": "mid", "at": [GAUGE]}], "interval": 0.01}}})
    return scene, float(np.trapezoid((DEPTH + eta) * u, t))


def measure(dx: float, give_velocity: bool) -> dict:
    scene, pulse = basin(dx, give_velocity)
    with tempfile.TemporaryDirectory() as out:
        result = engine.run(scene, out)  # the first case's wall time includes compiling
        with h5py.File(result.files["result.h5"]) as f:
            t, eta = f["effects/gauges/time"][:], f["effects/gauges/eta"][:, 0]
            withdrawal = float(min(f["diagnostics/inflow_velocity"][:].min(), 0.0))
    report = result.report
    eta = eta - eta[0]  # the gauge reads the surface's height; its first sample is the rest level

    def mean(centre: float) -> float:  # over the second the pulse takes to pass
        return float(eta[(t >= centre - 0.5) & (t < centre + 0.5)].mean())

    c0, c = math.sqrt(G * DEPTH), math.sqrt(G * (DEPTH + AMPLITUDE))
    passing = [0.5 * PULSE + (GAUGE + k * LENGTH) / c0 for k in (0, 1, 2)]  # the crest at the gauge
    incident, from_wall, from_side = (mean(tc) for tc in passing)
    return {"dx": dx, "input": "eta and u" if give_velocity else "eta only",
            "steps": report["steps"], "wall_s": report["wall_s"],
            "rollbacks": report["watchdog"]["rollbacks"], "pulse_volume_m2": pulse,
            "left_share": report["effects"]["inflow"]["net_volume"] / pulse,
            "incident_mean_m": incident, "from_wall_mean_m": from_wall,
            "from_side_mean_m": from_side, "reflection": from_side / from_wall,
            "buffer_withdrawal_m_s": withdrawal,
            "returning_wave_velocity_m_s": -2 * (c - c0), "max_speed": report["max_speed"]}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dx", type=float, nargs="+", default=[0.01, 0.005])
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "input_reflection.json")
    args = ap.parse_args(argv)
    rows = []
    print(f"{'dx':>7} {'input':>10} {'left':>6} {'incident':>8} {'wall':>7} {'side':>7} "
          f"{'R':>5} {'withdraw':>8} {'theory':>7} {'max u':>6} {'rollb':>5} {'wall s':>7}")
    for dx in args.dx:
        for give_velocity in (False, True):
            r = measure(dx, give_velocity)
            rows.append(r)
            print(f"{dx:7.4f} {r['input']:>10} {r['left_share']:6.3f} "
                  f"{100 * r['incident_mean_m']:7.2f}c {100 * r['from_wall_mean_m']:6.2f}c "
                  f"{100 * r['from_side_mean_m']:6.2f}c {r['reflection']:5.2f} "
                  f"{r['buffer_withdrawal_m_s']:+8.4f} {r['returning_wave_velocity_m_s']:+7.4f} "
                  f"{r['max_speed']:6.3f} {r['rollbacks']:5d} {r['wall_s']:7.1f}", flush=True)
    write_results(args.out, {"cases": rows})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
