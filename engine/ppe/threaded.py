"""A CSR matrix whose products with vectors run on Numba's threads.

scipy's sparse matrix-vector product is single-threaded, and in the PPE it is most of the
solve: conjugate gradients' own product and, per iteration, two in the AMG V-cycle (its
residuals; four as pyamg applied it, engine/ppe/v_cycle.py), 80 % of the solve time measured on
a 3-D dam break (docs/performance.md). Each row is summed in the order scipy sums it, so a
product is the same bit for bit whatever the number of threads.
"""

from __future__ import annotations

import numba as nb
import numpy as np
import scipy.sparse as sp

from engine.indices import unsigned


@nb.njit(cache=True, parallel=True)
def _matvec(indptr, indices, data, x):
    n = indptr.size - 1
    out = np.empty(n)
    for i in nb.prange(n):
        s = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            s += data[k] * x[indices[k]]
        out[i] = s
    return out


class ThreadedCSR(sp.csr_matrix):
    """scipy's csr_matrix with `A @ v` (v a vector) computed by `_matvec`."""

    def _matmul_vector(self, other: np.ndarray) -> np.ndarray:
        x = np.ascontiguousarray(other, dtype=np.float64)
        # Unsigned views (engine.indices): with signed ones the product was 2x slower than
        # scipy's (3.5 vs 1.7 ms at 2.3e6 entries); unsigned, it is scipy's speed on one thread.
        return _matvec(unsigned(self.indptr), unsigned(self.indices), self.data, x)
