"""Index arrays as the Numba kernels read them: unsigned.

Numba checks every `a[k]` whose index k is a signed integer for Python's negative
wrap-around: a compare and a branch in the innermost loops. With an unsigned k it does not.
The pair loops index by neighbour-list entries (`Neighbours.indptr`, `.nbr`) and by cell
ranges, so those arrays reach the kernels as unsigned views of the same memory: the same
values, the same results bit for bit, and a 1e5 dam-break step 0.80-0.90x the time early in
the collapse, 0.95x in the developed flow, where the untouched PPE solve is half of it
(docs/performance.md, "Unsigned indices"). A kernel must not mix such an index with a signed
integer in arithmetic or in one variable: Numba types uint64 with int64 as float64, which is
no index at all.
"""

from __future__ import annotations

import numpy as np


def unsigned(index: np.ndarray) -> np.ndarray:
    """The same memory read as the unsigned integers of the same width."""
    return index.view(np.dtype(f"u{index.dtype.itemsize}"))
