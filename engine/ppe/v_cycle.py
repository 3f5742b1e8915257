"""One V-cycle of a pyamg hierarchy as a preconditioner, without pyamg's residual norms.

pyamg's `aspreconditioner` applies the hierarchy through `MultilevelSolver.solve(b,
maxiter=1)`, which computes ||b - A x|| before the cycle (x = 0) and after it, for a stopping
test that one cycle never uses: two products with the finest matrix per application, on top of
the cycle's own two (the residual before restriction and the one in the post-smoother). With
conjugate gradients' own product that was five products with the finest matrix per iteration
where three do the work. `VCycle` runs the same cycle (pyamg's `__solve` for cycle "V": the
same operations in the same order, so the same result to the last bit) and nothing else.
"""

from __future__ import annotations

import numpy as np
import pyamg
import scipy.sparse.linalg as spla


class VCycle(spla.LinearOperator):
    """M b = one V-cycle of `hierarchy` from x = 0."""

    def __init__(self, hierarchy: pyamg.MultilevelSolver) -> None:
        fine = hierarchy.levels[0].A
        super().__init__(dtype=fine.dtype, shape=fine.shape)
        self._levels = hierarchy.levels
        self._coarse_solver = hierarchy.coarse_solver

    def _matvec(self, b: np.ndarray) -> np.ndarray:
        b = np.ravel(b)
        if len(self._levels) == 1:  # a system no larger than the coarsest: solved directly
            return self._coarse_solver(self._levels[0].A, b)
        x = np.zeros_like(b)
        self._cycle(0, x, b)
        return x

    def _cycle(self, lvl: int, x: np.ndarray, b: np.ndarray) -> None:
        level = self._levels[lvl]
        level.presmoother(level.A, x, b)
        coarse_b = level.R @ (b - level.A @ x)
        coarse_x = np.zeros_like(coarse_b)
        if lvl == len(self._levels) - 2:
            coarse_x[:] = self._coarse_solver(self._levels[-1].A, coarse_b)
        else:
            self._cycle(lvl + 1, coarse_x, coarse_b)
        x += level.P @ coarse_x  # coarse-grid correction
        level.postsmoother(level.A, x, b)
