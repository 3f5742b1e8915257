"""`python -m worker [--concurrency N]`: the same as `runup worker`."""

from __future__ import annotations

import argparse
import logging

from worker.loop import run_worker
from worker.settings import WorkerSettings


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m worker", description=__doc__)
    parser.add_argument("--concurrency", type=int, default=1, help="jobs run at once")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(message)s")
    run_worker(WorkerSettings(), args.concurrency)


if __name__ == "__main__":
    main()
