"""How many of Numba's threads a step uses, chosen by its size.

On this VM's two vCPUs a parallel region costs a wake-up of the other vCPU, so a step of a
small scene spends more in the hand-offs of its parallel regions (one per kernel, and one per
CG iteration's matrix product) than the second thread saves. One thread against two, in one
process (`python benchmarks/threads_by_size.py`, docs/performance.md): 2-D dam breaks of
5.8e3 to 3.5e5 neighbour pairs took 4.8x to 1.2x as long on two threads, a 3-D block of 6.9e4
pairs 1.2x; 3-D blocks of 2.6e5 and 6.5e5 pairs took 0.91x and 0.79x, and the 1e5 block
(1.3e7 pairs) 0.6x. One thread also makes a small scene's results independent of the
machine's thread count (sums over threads are added in another order).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import numba

# Neighbour pairs of a step (its CSR list, self pairs included) from which it runs threaded:
# between the 2-D a/dx = 80 column (3.5e5, faster on one thread) and the 3-D block of 6.5e5
# (faster on two). The 3-D block of 2.6e5 pairs falls to one thread; it was 0.91x on two in
# one run and 1.13x in another.
THREADED_FROM_PAIRS = 400_000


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
