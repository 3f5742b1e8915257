"""How fast a long wave travels on water N particles deep: a solitary wave over a flat bed.

    /work/venv/bin/python benchmarks/long_wave_celerity.py [--rows 3,4,6,8,12,16]
        [--amplitude 0.1] [--out runs/long_wave_celerity.json]

The case is engine.validation.long_wave (2-D, still water 0.1 m deep over a flat bed 7 m long,
dx = 0.1 m / N, a solitary wave of amplitude A = 0.1 h through the inflow effect, gauges at
x = 1.5 and 4.5 m). Prints, per N, the crest's speed over c = sqrt(g (h + A)), the crest
heights and the arrival at the first gauge against c, and writes them as JSON.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.append(str(ROOT))  # after PYTHONPATH, so another checkout can be measured

from engine.validation.long_wave import DEPTH, measure  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rows", default="3,4,6,8,12,16", help="particles over the depth")
    ap.add_argument("--amplitude", type=float, default=0.1, help="A / h")
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "long_wave_celerity.json")
    args = ap.parse_args(argv)
    results = []
    for rows in (int(v) for v in args.rows.split(",")):
        r = measure(rows, args.amplitude)
        results.append(r)
        if "failed" in r:
            print(f"N = {rows}: failed: {r['failed']}")
            continue
        print(f"N = {rows} (dx {r['dx']:.4f} m): speed {r['speed_ratio']:.3f} c, crests "
              f"{100 * r['crest_heights_m'][0]:.2f} / {100 * r['crest_heights_m'][1]:.2f} cm "
              f"(A {100 * args.amplitude * DEPTH:.1f}), first gauge "
              f"{r['first_arrival_late_s']:+.2f} s, {r['steps']} steps, {r['wall_s']:.0f} s")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"amplitude_over_depth": args.amplitude, "depth_m": DEPTH,
                                    "results": results}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
