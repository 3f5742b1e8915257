"""The stability cases of tests/stability, longer: where each holds, where it breaks.

    /work/venv/bin/python benchmarks/stability_long.py [--only NAME[,NAME]] [--watchdog]
        [--jitter 0.01 --seeds 4] [--out runs/stability_long.json]

Each case is stepped with engine.simulation.Simulation (no watchdog) to its duration, or until
it blows up, with two sets of invariants checked after every step (tests/stability/
invariants.py):
- the suite's bounds (`strict`, the Bounds of the test it extends): the first violation is
  recorded (step, time, which invariant) and the run goes on;
- a blow-up (`blowup`): non-finite values, a particle outside the domain, speed above
  5 sqrt(2 g H) (5 x the forcing speed with an inflow), energy growth above 0.5 M g H (not
  with an inflow), a centre half a spacing inside an obstacle, a particle lost or made;
  this ends the run.
With --watchdog each case is also run through engine.run (rollbacks, or the SimulationError
after the last one). With --jitter each case runs --seeds times from its fluid lattice moved by
up to that many dx (seeds 0, 1, ...; the exact lattice at rest hides instabilities: tests/
stability/invariants.jitter_fluid). Prints one line per run and the counts, and writes all
figures as JSON.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from engine.validation import dam_break  # noqa: E402
from tests.stability import cases  # noqa: E402
from tests.stability.invariants import (  # noqa: E402
    IMPACT,
    STILL,
    STREAM,
    SURGE,
    Bounds,
    Monitor,
    fluid_positions,
    start,
)

BLOWUP = Bounds(density_error=1.0, speed_factor=5.0, energy_growth=0.5, residual_factor=1e6,
                penetration=0.5)
BLOWUP_FORCED = Bounds(density_error=1.0, speed_factor=5.0, energy_growth=None,
                       residual_factor=1e6, penetration=0.5)

# name -> (scene, the suite's bounds); longer or harder than the tests.
CASES = {
    "still-tank-10-dt0.5ms-5s": (lambda: cases.still_tank(10, duration=5.0, dt_max=0.0005),
                                 STILL),
    "still-tank-10-dt1ms-5s": (lambda: cases.still_tank(10, duration=5.0, dt_max=0.001), STILL),
    "still-tank-10-5s": (lambda: cases.still_tank(10, duration=5.0, dt_max=0.002), STILL),
    "still-tank-14-5s": (lambda: cases.still_tank(14, duration=5.0, dt_max=0.002), STILL),
    "still-tank-20-5s": (lambda: cases.still_tank(20, duration=5.0, dt_max=0.002), STILL),
    "levee-rest-dry-5s": (lambda: cases.thin_levee(gap_before=0, duration=5.0), STILL),
    "levee-rest-level-5s": (lambda: cases.thin_levee(gap_before=0, duration=5.0,
                                                     basin_level=16), STILL),
    "levee-rest-16-vs-8": (lambda: cases.thin_levee(gap_before=0, duration=1.0,
                                                    basin_level=8), STILL),
    "levee-3d-rest-10-vs-5": (lambda: cases.thin_levee_3d(duration=2.0), STILL),
    "gap-rest-5s": (lambda: cases.gap(thickness=4, basin_level=14, duration=5.0), STILL),
    # Not at rest: the opening (2 to 3.5 dx up) lies under both levels, so the 2 dx of head
    # drive a flow through it (about sqrt(2 g 2 dx) = 0.44 m/s).
    "gap-drain-14-vs-12": (lambda: cases.gap(thickness=4, basin_level=12, duration=1.0),
                           SURGE),
    "dam-break-mm-20": (lambda: dam_break.scene(20), SURGE),
    "dam-break-mm-10-h1": (lambda: dam_break.scene(10, h_over_dx=1.0), SURGE),
    "dam-break-wall-10": (lambda: cases.dam_break_wall(10, duration=0.5), IMPACT),
    "dam-break-wall-10-h1.2": (lambda: cases.dam_break_wall(10, duration=0.5,
                                                            h_over_dx=1.2), IMPACT),
    "dam-break-wall-20": (lambda: cases.dam_break_wall(20, duration=0.5), IMPACT),
    "slope-staircase": (lambda: cases.slope_runup(duration=1.0), IMPACT),
    "slope-tilted": (lambda: cases.tilted_runup(duration=1.0), IMPACT),
    "gap-flow-1.5dx": (lambda: cases.gap(thickness=4, duration=0.5), IMPACT),
    "gap-flow-3dx": (lambda: cases.gap(opening=3.0, thickness=4, duration=0.5), IMPACT),
    "gap-flow-1.5dx-thin": (lambda: cases.gap(thickness=2, duration=0.5), IMPACT),
    "gap-flow-2dx-thin": (lambda: cases.gap(opening=2.0, thickness=2, duration=0.5), IMPACT),
    "levee-surge": (lambda: cases.thin_levee(duration=0.6), IMPACT),
    "open-tank-1.5s": (lambda: cases.open_tank(duration=1.5), SURGE),
    "open-dam-break-10": (lambda: cases.open_dam_break(10, duration=0.4), SURGE),
    "open-dam-break-10-h1.2": (lambda: cases.open_dam_break(10, duration=0.4,
                                                            h_over_dx=1.2), SURGE),
    "inflow-levee-0.4": (lambda: cases.inflow_levee(duration=1.0), STREAM),
    "inflow-levee-0.7": (lambda: cases.inflow_levee(levee_x=0.7, duration=1.0), STREAM),
    "inflow-levee-dx5mm": (lambda: cases.inflow_levee(dx=0.005, duration=0.5), STREAM),
}


def run_case(name: str, watchdog: bool, jitter: float = 0.0, seed: int = 0) -> dict:
    make, bounds = CASES[name]
    data = make()
    data = data if isinstance(data, dict) else data.model_dump(mode="json")
    sim = start(data, jitter=jitter, seed=seed)
    forcing = sum(e.forcing_speed for e in sim.effects)
    strict = Monitor(sim.scene, bounds, fluid_positions(sim), forcing_speed=forcing)
    blowup = Monitor(sim.scene, BLOWUP if bounds.energy_growth is not None else BLOWUP_FORCED,
                     fluid_positions(sim), forcing_speed=forcing)
    out: dict = {"scene": data, "bounds": bounds.__dict__, "first_violation": None,
                 "blowup": None}
    t0 = time.perf_counter()
    duration = sim.scene.duration
    while sim.state.time < duration - 1e-9:
        values = sim.step(dt_cap=duration - sim.state.time).values
        arrays, t = sim.state.arrays(), sim.state.time
        strict.steps = blowup.steps = strict.steps + 1
        if out["first_violation"] is None:
            try:
                strict.check(arrays, values, t, sim.state.effects)
            except AssertionError as e:
                out["first_violation"] = {"step": strict.steps, "time": t, "what": str(e)}
                out["worst_within_bounds"] = dict(strict.worst)
        try:
            blowup.check(arrays, values, t, sim.state.effects)
        except AssertionError as e:
            out["blowup"] = {"step": blowup.steps, "time": t, "what": str(e)}
            break
    out["steps"] = blowup.steps
    out["simulated_s"] = sim.state.time
    out["wall_s"] = round(time.perf_counter() - t0, 2)
    out.setdefault("worst_within_bounds", dict(strict.worst))
    out["worst"] = dict(blowup.worst)
    if watchdog:
        out["watchdog"] = _with_watchdog(data)
    return out


def _with_watchdog(data: dict) -> dict:
    import tempfile

    import engine
    from engine.errors import SimulationError

    with tempfile.TemporaryDirectory() as tmp:
        try:
            report = engine.run(data, tmp).report
            return {"completed": True, "steps": report["steps"],
                    "rollbacks": report["watchdog"]["rollbacks"],
                    "events": report["watchdog"]["events"]}
        except SimulationError as e:
            return {"completed": False, "error": str(e)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--only", default="", help="comma-separated case names")
    parser.add_argument("--watchdog", action="store_true", help="also run through engine.run")
    parser.add_argument("--jitter", type=float, default=0.0,
                        help="move the fluid lattice by up to this many dx per axis (seeded)")
    parser.add_argument("--seeds", type=int, default=1, help="jittered runs per case")
    parser.add_argument("--out", default=str(ROOT / "runs" / "stability_long.json"))
    args = parser.parse_args()
    names = [n for n in args.only.split(",") if n] or list(CASES)
    results = {}
    runs = [(name, seed) for name in names for seed in range(args.seeds if args.jitter else 1)]
    for name, seed in runs:
        r = run_case(name, args.watchdog, args.jitter, seed)
        if args.jitter:
            name = f"{name}#{seed}"
            r["jitter"], r["seed"] = args.jitter, seed
        results[name] = r
        held = "held" if r["blowup"] is None else f"BLOWS UP at step {r['blowup']['step']}"
        first = r["first_violation"]
        bound = "within the suite's bounds" if first is None else (
            f"first out of bounds: {first['what'].split(': ', 1)[1]}")
        line = f"{name:24s} {r['steps']:6d} steps {r['wall_s']:7.1f} s  {held}; {bound}"
        if r["blowup"] is not None:
            line += f"\n{'':24s} blow-up: {r['blowup']['what'].split(': ', 1)[1]}"
        if "watchdog" in r:
            w = r["watchdog"]
            line += (f"\n{'':24s} engine.run: completed, {w['rollbacks']} rollbacks"
                     if w["completed"] else f"\n{'':24s} engine.run: {w['error']}")
        print(line, flush=True)
    held = sum(r["blowup"] is None for r in results.values())
    within = sum(r["first_violation"] is None for r in results.values())
    print(f"{len(results)} runs: {held} held, {within} within the suite's bounds")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=1, default=float))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
