"""Accuracy against wall time: the validation ladder, the fitted cost law, the plots.

The same as `runup bench accuracy`, with the repository's paths as defaults: results in
benchmarks/results/ (accuracy.json, accuracy.md), the cost model in service/cost_model.json
(what `runup estimate` and POST /v1/estimates use), the plots in docs/images/.

    /work/venv/bin/python benchmarks/accuracy.py            # the full ladder, ~10 min idle
    /work/venv/bin/python benchmarks/accuracy.py --quick --out runs/accuracy-quick
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from service.accuracy import add_arguments, run  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    add_arguments(ap)
    ap.set_defaults(out=REPO / "benchmarks" / "results", model=REPO / "service" /
                    "cost_model.json", images=REPO / "docs" / "images")
    args = ap.parse_args()
    if args.quick and args.out == REPO / "benchmarks" / "results":
        ap.error("--quick would overwrite the measured results: give --out")
    if args.quick:
        args.model = args.images = None
    return run(args)


if __name__ == "__main__":
    sys.exit(main())
