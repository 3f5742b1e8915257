"""Re-measure cost-only rungs of the accuracy ladder (and a few spot-check rungs) on the
current engine, and merge them into an accuracy.json (replacing records with the same case,
ladder and label); then refit with `runup bench accuracy --refit ACCURACY_JSON --model ...`.

The still-water cost rungs are run at two durations each (the short one of the full ladder and
one 2.5x longer), so that the fit can tell the once-a-run cost (model build, first PPE solve,
AMG setup) from the per-step cost.

    /work/venv/bin/python benchmarks/cost_rungs.py --out runs/acc.json   # ~5 min, 3 repeats
    /work/venv/bin/python benchmarks/cost_rungs.py --still --accuracy runs/acc.json  # ~4 min
    /work/venv/bin/python benchmarks/cost_rungs.py --flow --accuracy runs/acc.json   # ~1 min
    /work/venv/bin/python benchmarks/cost_rungs.py --dam --accuracy runs/acc.json    # ~2 min
    /work/venv/bin/python benchmarks/cost_rungs.py --settings --accuracy runs/acc.json  # ~4 min
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))


def still_rungs() -> list:
    """The still tanks' dx rungs, timed again (cost only: their measured errors are kept)."""
    from engine.validation.ladder import Rung

    return ([Rung("still_tank_2d", "dx", c, cost_only=True) for c in (10, 20, 40, 80)]
            + [Rung("still_tank_3d", "dx", c, cost_only=True) for c in (10, 14)])


def flow_rungs() -> list:
    """The moving-water cost rungs of the full ladder, timed again, and each 2.5x longer: the
    short ones see only the start of the collapse, where the PPE is cheapest (a model fitted to
    them alone under-predicted a fine 2-D dam break 0.38x and a 3-D one 0.69x)."""
    from engine.validation.ladder import Rung

    return [Rung("dam_break_2d", "cost", 80, {"duration": d}, cost_only=True)
            for d in (0.03, 0.075)] + [
            Rung("dam_break_3d", "cost", 16, {"duration": d}, cost_only=True)
            for d in (0.04, 0.1)]


def settings_rungs() -> list:
    """The full ladder's rtol, alpha, h/dx and viscosity rungs, timed again (errors kept): the
    viscosity ones are the fit's only pairs of a scene with and without viscosity, and timed
    on an older, slower engine they had the law charge viscosity with the cost of moving water
    (3.1 us a particle-step in 2-D, where the flowing water's own term came out at 0.4 us)."""
    from engine.validation.ladder import full_ladder

    return [replace(r, cost_only=True) for r in full_ladder()
            if r.ladder in ("rtol", "alpha", "h_over_dx", "viscosity")]


def dam_rungs() -> list:
    """The dam breaks' dx rungs, timed again (cost only: their measured errors are kept)."""
    from engine.validation.ladder import Rung

    return ([Rung("dam_break_2d", "dx", r, cost_only=True) for r in (5, 10)]
            + [Rung("dam_break_3d", "dx", r, cost_only=True) for r in (6, 8, 10)])


def rungs() -> list:
    from engine.validation.ladder import Rung

    return [
        Rung("still_tank_2d", "cost", 160, {"duration": 0.1}, cost_only=True),
        Rung("still_tank_2d", "cost", 160, {"duration": 0.25}, cost_only=True),
        Rung("still_tank_3d", "cost", 24, {"duration": 0.06}, cost_only=True),
        Rung("still_tank_3d", "cost", 24, {"duration": 0.15}, cost_only=True),
        # spot checks: has the cost law moved since the ladder was measured?
        Rung("still_tank_2d", "dx", 40),
        Rung("dam_break_2d", "dx", 20),
    ]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--accuracy", type=Path,
                    default=REPO / "benchmarks" / "results" / "accuracy.json")
    ap.add_argument("--out", type=Path, help="merged accuracy.json (default: --accuracy)")
    ap.add_argument("--only-cost", action="store_true", help="skip the spot-check rungs")
    ap.add_argument("--still", action="store_true",
                    help="instead: time the still tanks' dx rungs again (errors kept)")
    ap.add_argument("--flow", action="store_true",
                    help="instead: time the moving-water cost rungs again")
    ap.add_argument("--dam", action="store_true",
                    help="instead: time the dam breaks' dx rungs again (errors kept)")
    ap.add_argument("--settings", action="store_true",
                    help="instead: time the rtol, alpha, h/dx and viscosity rungs again")
    args = ap.parse_args()
    from engine.validation import ladder
    from service.accuracy import DEFAULT_VALIDATION, _commit

    todo = (still_rungs() if args.still else flow_rungs() if args.flow
            else dam_rungs() if args.dam else settings_rungs() if args.settings
            else [r for r in rungs() if r.cost_only or not args.only_cost])
    print(f"warm-up: {ladder.warm_up():.1f} s", flush=True)
    started = time.time()
    new = ladder.run_ladder(todo, DEFAULT_VALIDATION, repeats=args.repeats,
                            log=lambda s: print(s, flush=True))
    for rec in new:
        rec["engine_commit"] = _commit()
        rec["measured"] = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime(started))
    data = json.loads(args.accuracy.read_text())
    key = lambda r: (r["case"], r["ladder"], r["label"])  # noqa: E731
    old = {key(r): r for r in data["records"]}
    for rec in new:
        prev = old.get(key(rec))
        if prev and prev.get("timing", {}).get("completed"):
            rec["previous_wall_s"] = prev["timing"]["wall_s"]
        if prev and not rec.get("errors") and prev.get("errors"):  # timed again only
            for k in ("errors", "error_run", "error_note"):
                if k in prev:
                    rec[k] = prev[k]
            rec["status"] = prev["status"] if rec["status"] != "failed" else "failed"
        t = rec.get("timing", {})
        print(f"{rec['label']:<44} {t.get('wall_s', float('nan')):.3g} s "
              f"(was {rec.get('previous_wall_s', float('nan')):.3g} s), {t.get('steps')} steps,"
              f" runs {t.get('wall_s_runs')}", flush=True)
    replaced = {key(r) for r in new}
    records = [r for r in data["records"] if key(r) not in replaced]
    # new records go after the others of their case
    for rec in new:
        idx = max((i for i, r in enumerate(records) if r["case"] == rec["case"]),
                  default=len(records) - 1)
        records.insert(idx + 1, rec)
    data["records"] = records
    (args.out or args.accuracy).write_text(json.dumps(data, indent=1, default=float) + "\n")
    print(f"wrote {args.out or args.accuracy}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
