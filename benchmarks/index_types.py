"""Signed against unsigned neighbour indices (engine.indices), step by step in one process.

    /work/venv/bin/python benchmarks/index_types.py [--case dam|block] [--steps 20]
        [--skip 0] [--out runs/index_types.json]

The 3-D cases of benchmarks/performance.py (the 1e5 dam break, the 1e5 still block) run
`--steps` steps after four warm-up steps (and `--skip` more, to measure a developed flow),
alternating: on even steps the search hands out signed arrays (`engine.neighbours.unsigned`
replaced by the identity, as the engine was before session 17), on odd steps unsigned ones.
Both give the same numbers bit for bit, so the two halves follow one trajectory and the
machine's load, which swung 1.5x between runs minutes apart, falls on both alike. Prints the
median of each phase and of the step (wall), and of the step without the PPE solve, whose CG
count changes from step to step and which the index type does not touch (the PPE's own products
read unsigned views in both halves).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--case", choices=("dam", "block"), default="dam")
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--skip", type=int, default=0, help="steps run before the comparison")
    ap.add_argument("--out", default=str(ROOT / "runs" / "index_types.json"))
    args = ap.parse_args(argv)
    from performance import block_scene, dam_scene, make_sim

    import engine  # noqa: F401 - OMP_WAIT_POLICY and the cache dir before Numba loads
    import engine.neighbours as neighbours
    from engine.allocator import keep_freed_memory

    keep_freed_memory()  # as engine.run does
    unsigned = neighbours.unsigned
    kinds = {"signed": lambda index: index, "unsigned": unsigned}
    sim, _ = make_sim(dam_scene() if args.case == "dam" else block_scene(1e5))
    order = ["signed", "unsigned"]
    for k in range(4):  # both signatures compiled or loaded; the cold start's two solves
        neighbours.unsigned = kinds[order[k % 2]]
        sim.step()
    for _ in range(args.skip):  # on unsigned indices, as the last warm-up step
        sim.step()
    steps: dict[str, list[dict[str, float]]] = {"signed": [], "unsigned": []}
    try:
        for k in range(args.steps):
            kind = order[k % 2]
            neighbours.unsigned = kinds[kind]
            tic = time.perf_counter()
            phases = dict(sim.step().phases)
            phases["step"] = time.perf_counter() - tic
            phases["step_without_ppe_solve"] = phases["step"] - phases.get("ppe_solve", 0.0)
            steps[kind].append(phases)
    finally:
        neighbours.unsigned = unsigned
    medians = {kind: {key: statistics.median(p.get(key, 0.0) for p in rows)
                      for key in rows[0]} for kind, rows in steps.items()}
    print(f"{args.case}: {sim.state.position.shape[0]} particles, {args.steps // 2} steps each, "
          f"to t = {sim.state.time:.3f} s")
    for key, before in medians["signed"].items():
        after = medians["unsigned"][key]
        ratio = after / before if before else float("nan")
        print(f"{key:<24} signed {before:8.4f} s  unsigned {after:8.4f} s  ratio {ratio:.3f}")
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    with open(args.out, "w") as f:
        json.dump({"case": args.case, "skip": args.skip, "steps_each": args.steps // 2,
                   "time_end": sim.state.time, "medians": medians, "steps": steps}, f, indent=1)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
