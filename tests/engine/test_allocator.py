"""engine.allocator: a large block freed by one step is reused by the next without faulting
its pages in again (in a fresh process, since the setting is process-wide)."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

PROBE = """
import resource
import numba, numpy as np
from engine.allocator import keep_freed_memory

@numba.njit
def block(n):  # allocated by Numba's runtime, as the neighbour list is
    out = np.empty(n)
    out[:] = 1.0
    return out

def faults_of_a_second_block():
    block(8_000_000)  # 64 MB, over glibc's largest mmap threshold
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    block(8_000_000)
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before

block(10)
default = faults_of_a_second_block()
assert keep_freed_memory()
print(default, faults_of_a_second_block())
"""


def test_a_freed_large_block_is_reused_without_page_faults() -> None:
    out = subprocess.run([sys.executable, "-c", PROBE], cwd=ROOT, capture_output=True,
                         text=True, timeout=120, check=True)
    default, kept = map(int, out.stdout.split())
    assert default > 10_000  # 64 MB of 4 KiB pages, faulted in again
    assert kept < 100, (default, kept)
