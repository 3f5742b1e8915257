"""Solvers for the PPE system A p = b (A symmetric positive definite).

- "amg": conjugate gradients preconditioned by a pyamg smoothed-aggregation V-cycle (Chebyshev
  smoothing, see `_build`). The hierarchy is expensive to build, so it is kept across steps and
  rebuilt only when the particle ordering changes (`invalidate`) or when it no longer converges
  within twice the iterations it needed right after its setup (the matrix has drifted from the
  one it was built on).
- "cg": conjugate gradients with a Jacobi (diagonal) preconditioner: no setup cost, more
  iterations; wins on small systems.
- "auto": "cg" below `AUTO_AMG_THRESHOLD` unknowns, else "amg" (chosen by measurement, see
  benchmarks/ppe_solvers.py and docs/performance.md).
Every solve warm-starts from the previous pressure, and reports iterations and the final
relative residual ||b - A p|| / ||b||, computed afresh (not the solver's recursive estimate).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pyamg
import scipy.sparse as sp
import scipy.sparse.linalg as spla

AUTO_AMG_THRESHOLD = 5_000
SMOOTHER = ("chebyshev", {"degree": 1})


@dataclass(frozen=True)
class SolveStats:
    iterations: int
    residual: float
    setup: bool  # an AMG hierarchy was (re)built for this solve
    method: str


class PressureSolver:
    def __init__(self, method: str = "auto", rtol: float = 1e-6, maxiter: int = 500) -> None:
        if method not in ("auto", "amg", "cg"):
            raise ValueError(f"unknown PPE method {method!r}")
        self.method = method
        self.rtol = rtol
        self.maxiter = maxiter
        self._hierarchy: pyamg.MultilevelSolver | None = None
        self._baseline_iterations: int | None = None

    def invalidate(self) -> None:
        """Forget the AMG hierarchy (the unknowns were renumbered or resized)."""
        self._hierarchy = None
        self._baseline_iterations = None

    def method_for(self, n: int) -> str:
        if self.method != "auto":
            return self.method
        return "amg" if n >= AUTO_AMG_THRESHOLD else "cg"

    def solve(self, matrix: sp.csr_matrix, rhs: np.ndarray, x0: np.ndarray) -> tuple[
        np.ndarray, SolveStats
    ]:
        method = self.method_for(matrix.shape[0])
        bnorm = float(np.linalg.norm(rhs))
        if bnorm == 0.0:
            return np.zeros_like(rhs), SolveStats(0, 0.0, False, method)
        setup = False
        if method == "amg":
            if self._hierarchy is None or self._hierarchy.levels[0].A.shape != matrix.shape:
                self._build(matrix)
                setup = True
            preconditioner = self._hierarchy.aspreconditioner(cycle="V")
        else:
            diag = matrix.diagonal()
            preconditioner = spla.LinearOperator(matrix.shape, matvec=lambda v: v / diag)
        # A reused hierarchy gets twice the iterations it needed when it was built; if that is
        # not enough it has gone stale, and it is rebuilt and the solve continues from there
        # (waiting for a full solve with a stale one cost 15 s on a 1.2e5 dam-break step).
        cap = self.maxiter
        if method == "amg" and not setup:
            cap = min(self.maxiter, 2 * max(self._baseline_iterations or 1, 3))
        x, iterations, converged = self._cg(matrix, rhs, x0, preconditioner, cap)
        if method == "amg" and not converged and not setup:
            self._build(matrix)
            setup = True
            x, more, _ = self._cg(matrix, rhs, x, self._hierarchy.aspreconditioner(cycle="V"),
                                  self.maxiter)
            iterations += more
        if setup:
            self._baseline_iterations = iterations
        residual = float(np.linalg.norm(rhs - matrix @ x)) / bnorm
        return x, SolveStats(iterations, residual, setup, method)

    def _build(self, matrix: sp.csr_matrix) -> None:
        ordered = matrix.sorted_indices()  # assemble() has dropped the zeros already
        # A degree-1 Chebyshev (one matvec) instead of pyamg's symmetric Gauss-Seidel (four
        # sweeps of ~2.5 matvecs each) and a coarse grid solved directly at the ~700 rows of
        # the second level: more iterations, much cheaper ones (docs/performance.md).
        self._hierarchy = pyamg.smoothed_aggregation_solver(
            ordered, symmetry="symmetric", max_coarse=1000, presmoother=SMOOTHER,
            postsmoother=SMOOTHER,
        )

    def _cg(self, matrix, rhs, x0, preconditioner, maxiter) -> tuple[np.ndarray, int, bool]:
        count = [0]

        def tick(_xk: np.ndarray) -> None:
            count[0] += 1

        x, info = spla.cg(
            matrix,
            rhs,
            x0=x0,
            rtol=self.rtol,
            atol=0.0,
            maxiter=maxiter,
            M=preconditioner,
            callback=tick,
        )
        return x, count[0], info == 0
