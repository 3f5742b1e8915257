"""How many of Numba's threads a step uses, chosen by its size.

On this VM's two vCPUs a parallel region costs a wake-up of the other vCPU, so a step of a
small scene spends more in the hand-offs of its parallel regions (one per kernel, and one per
CG iteration's matrix product) than the second thread saves. One thread against two, in one
process (`python benchmarks/threads_by_size.py`, docs/performance.md), medians of four runs on
the idle machine: 2-D dam breaks of 5.8e3 and 2.3e4 neighbour pairs took 1.70x and 1.33x as
long on two threads, of 8.9e4 and 3.5e5 pairs 1.02x; 3-D blocks of 6.9e4, 2.6e5 and 6.5e5
pairs 0.88x, 0.76x and 0.73x. With the machine loaded by other work the hand-offs cost more:
4.8x, 2.9x, 2.1x, 1.2x and 1.2x, 0.91x, 0.79x. The results are the same bit for bit either way
(tests/engine/test_threads.py).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import numba

# Neighbour pairs of a step (its CSR list, self pairs included) from which it runs threaded.
# Below it one thread was faster idle and loaded, except the 3-D block of 6.9e4 pairs (12 %
# slower idle, 18 % faster loaded); above it two threads were faster idle, and loaded they
# were 0.8-1.2x.
THREADED_FROM_PAIRS = 100_000


def threads_for(pairs: int) -> int:
    """Threads for a step with this many neighbour pairs: as many as the caller has set for
    Numba (all of NUMBA_NUM_THREADS unless it chose fewer), or one."""
    return numba.get_num_threads() if pairs >= THREADED_FROM_PAIRS else 1


@contextmanager
def using_threads(count: int) -> Iterator[None]:
    """Run the block on `count` of Numba's threads (a setting of the calling thread), then
    restore the caller's."""
    before = numba.get_num_threads()
    numba.set_num_threads(count)
    try:
        yield
    finally:
        numba.set_num_threads(before)
