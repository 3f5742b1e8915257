"""Keep freed memory in the process for the next step instead of handing it back to the OS.

glibc serves every allocation over its mmap threshold (32 MB at most) with a fresh mmap and
unmaps it on free, so each step's per-pair arrays (the neighbour list and its kernel factors,
the PPE matrix: 1e7 entries at 1e5 particles) were new pages, faulted in one by one from
Numba's threads, which contend for the kernel's lock on the process's memory map. In one
process on the 1e5 still block (docs/performance.md): the neighbour list's fill 161 ms
instead of 224 ms, and the same fill into buffers kept from the step before 123 ms.
Without mmap (M_MMAP_MAX = 0) large blocks come from the heap, and a trim threshold of 2 GB
keeps what is freed there for the next step. The peak memory hardly changes (what a step
frees the next one takes again: +1 % in the 1e5 dam break, resident memory flat over its
837 steps); the process keeps its high-water mark until it exits, so
this is for processes that run a simulation (engine.run, the benchmarks), not the service.
A no-op where the C library has no mallopt (not glibc).
"""

from __future__ import annotations

import ctypes
import ctypes.util
from functools import cache

M_TRIM_THRESHOLD = -1  # glibc's malloc.h
M_MMAP_MAX = -4
TRIM_THRESHOLD_BYTES = 2**31 - 1  # mallopt takes an int


@cache
def keep_freed_memory() -> bool:
    """Set glibc's malloc to keep freed memory for reuse (once per process); False where the
    C library does not offer it."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c"))
        mallopt = libc.mallopt
    except (OSError, AttributeError, TypeError):
        return False
    mallopt.argtypes = (ctypes.c_int, ctypes.c_int)
    return bool(mallopt(M_MMAP_MAX, 0)) and bool(mallopt(M_TRIM_THRESHOLD,
                                                         TRIM_THRESHOLD_BYTES))
