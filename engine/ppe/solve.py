"""Solvers for the PPE system A p = b (A symmetric positive definite).

- "amg": conjugate gradients preconditioned by a pyamg smoothed-aggregation V-cycle (Chebyshev
  smoothing, see `_build`; applied by `engine.ppe.v_cycle`, without pyamg's residual norms).
  The hierarchy is expensive to build, so it is kept across steps while it pays: it is rebuilt
  on `invalidate` (a checkpoint, a watchdog rollback), before a solve once the last solve cost
  more iterations than the hierarchy's mean cost per solve so far (its setup counted as
  `SETUP_ITERATIONS`), and within a solve that has not converged after the iterations a fresh
  hierarchy would have needed plus its setup (the matrix has drifted from the one it was built
  on). Counted in iterations, not seconds, so that a run's results do not depend on the
  machine's load. When the rows are re-ordered or some come and go (the particles re-ordered by
  cell, the active set changed, an inflow column), the caller passes each row's particle
  identity (`labels`) and the kept hierarchy is applied through that renumbering
  (`_Relabelled`); rows it has never seen get the Jacobi step.
- "cg": conjugate gradients with a Jacobi (diagonal) preconditioner: no setup cost, more
  iterations; wins on small systems.
- "auto": "cg" below `AUTO_AMG_THRESHOLD` unknowns, else "amg" (chosen by measurement, see
  benchmarks/ppe_solvers.py and docs/performance.md).
Every solve warm-starts from the previous pressure, and reports iterations and the final
relative residual ||b - A p|| / ||b||, computed afresh (not the solver's recursive estimate),
||b|| over the equation rows (`fixed` rows left out).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pyamg
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from engine.ppe.v_cycle import VCycle

AUTO_AMG_THRESHOLD = 5_000
# The setup of a hierarchy in CG iterations of its solve: 42 on a 3-D dam-break system of
# 4.9e4 rows (0.82 s against 19.6 ms an iteration). Re-measured since the setup was halved
# (strength=None): 28-59 over 2-D and 3-D dam-break systems of 1e4-1.5e5 rows, median 36
# (benchmarks/ppe_solvers.py, two runs, docs/performance.md). Kept at 40, inside that spread.
SETUP_ITERATIONS = 40
SMOOTHER = ("chebyshev", {"degree": 1})
HIERARCHY_SEED = 0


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
        self._baseline_iterations = 0  # of the solve right after the setup
        self._cost = 0  # iterations spent with this hierarchy, its setup included
        self._solves = 0  # with this hierarchy
        self._last = 0  # iterations of the last solve
        self._labels: np.ndarray | None = None  # the rows' identities at the setup
        self._by_label: np.ndarray | None = None  # argsort of _labels, once per setup

    def invalidate(self) -> None:
        """Forget the AMG hierarchy (the next AMG solve builds one)."""
        self._hierarchy = None

    def method_for(self, n: int) -> str:
        if self.method != "auto":
            return self.method
        return "amg" if n >= AUTO_AMG_THRESHOLD else "cg"

    def solve(self, matrix: sp.csr_matrix, rhs: np.ndarray, x0: np.ndarray,
              fixed: np.ndarray | None = None,
              labels: np.ndarray | None = None) -> tuple[np.ndarray, SolveStats]:
        """Solve A p = b from x0. `fixed` marks rows that only prescribe a value (scaled
        diagonal rows, engine.ppe.assemble): they are left out of ||b|| so that their scale
        does not loosen the tolerance on the equations. `labels`: an identity per row, stable
        across re-orderings (None: the rows never move; a change of size then rebuilds)."""
        method = self.method_for(matrix.shape[0])
        bnorm = float(np.linalg.norm(rhs if fixed is None else rhs[~fixed]))
        if bnorm == 0.0:
            bnorm = float(np.linalg.norm(rhs))
        if bnorm == 0.0:
            return np.zeros_like(rhs), SolveStats(0, 0.0, False, method)
        atol = self.rtol * bnorm
        if method == "amg":
            x, iterations, setup = self._amg(matrix, rhs, x0, atol, labels)
        else:
            diag = matrix.diagonal()
            jacobi = spla.LinearOperator(matrix.shape, matvec=lambda v: v / diag)
            x, iterations, _ = self._cg(matrix, rhs, x0, jacobi, self.maxiter, atol)
            setup = False
        residual = float(np.linalg.norm(rhs - matrix @ x)) / bnorm
        return x, SolveStats(iterations, residual, setup, method)

    def _amg(self, matrix: sp.csr_matrix, rhs: np.ndarray, x0: np.ndarray, atol: float,
             labels: np.ndarray | None) -> tuple[np.ndarray, int, bool]:
        stale = self._solves > 0 and self._last > self._cost / self._solves
        if (self._hierarchy is None or stale or (
                labels is None and self._hierarchy.levels[0].A.shape != matrix.shape)):
            x, iterations = self._fresh(matrix, rhs, x0, atol, labels)
            return x, iterations, True
        # Past the iterations of a fresh hierarchy plus its setup, rebuilding would have been
        # cheaper: rebuild and go on from there (waiting for a full solve with a stale one cost
        # 15 s on a 1.2e5 dam-break step).
        cap = min(self.maxiter, self._baseline_iterations + SETUP_ITERATIONS)
        x, iterations, converged = self._cg(matrix, rhs, x0, self._kept(matrix, labels), cap,
                                            atol)
        if not converged:
            x, more = self._fresh(matrix, rhs, x, atol, labels)
            return x, iterations + more, True
        self._last = iterations
        self._cost += iterations
        self._solves += 1
        return x, iterations, False

    def _kept(self, matrix: sp.csr_matrix, labels: np.ndarray | None) -> spla.LinearOperator:
        v_cycle = VCycle(self._hierarchy)
        if labels is None or np.array_equal(labels, self._labels):
            return v_cycle
        return _Relabelled(v_cycle, self._labels, self._by_label, labels, matrix.diagonal())

    def _fresh(self, matrix: sp.csr_matrix, rhs: np.ndarray, x0: np.ndarray, atol: float,
               labels: np.ndarray | None) -> tuple[np.ndarray, int]:
        self._labels = None if labels is None else labels.copy()
        self._by_label = None if labels is None else np.argsort(labels, kind="stable")
        self._build(matrix)
        x, iterations, _ = self._cg(matrix, rhs, x0, VCycle(self._hierarchy), self.maxiter,
                                    atol)
        self._baseline_iterations = self._last = iterations
        self._cost = SETUP_ITERATIONS + iterations
        self._solves = 1
        return x, iterations

    def _build(self, matrix: sp.csr_matrix) -> None:
        ordered = matrix.sorted_indices()  # assemble() has dropped the zeros already
        # pyamg starts its spectral-radius estimates (prolongator smoothing, Chebyshev) from
        # numpy's global random generator, so the hierarchy, and every pressure after it,
        # changed from one run to the next; seeded here and restored after.
        outside = np.random.get_state()
        np.random.seed(HIERARCHY_SEED)
        try:
            # A degree-1 Chebyshev (one matvec) instead of pyamg's symmetric Gauss-Seidel
            # (four sweeps of ~2.5 matvecs each) and a coarse grid solved directly at the ~700
            # rows of the second level: more iterations, much cheaper ones. No strength
            # filter: the default (symmetric, theta 0) keeps every connection, so the
            # aggregates and the hierarchy are the same, and skipping it saved a third of the
            # setup (docs/performance.md).
            self._hierarchy = pyamg.smoothed_aggregation_solver(
                ordered, symmetry="symmetric", strength=None, max_coarse=1000,
                presmoother=SMOOTHER, postsmoother=SMOOTHER,
            )
        finally:
            np.random.set_state(outside)

    def _cg(self, matrix, rhs, x0, preconditioner, maxiter, atol) -> tuple[np.ndarray, int,
                                                                          bool]:
        count = [0]

        def tick(_xk: np.ndarray) -> None:
            count[0] += 1

        x, info = spla.cg(
            matrix,
            rhs,
            x0=x0,
            rtol=0.0,
            atol=atol,
            maxiter=maxiter,
            M=preconditioner,
            callback=tick,
        )
        return x, count[0], info == 0


class _Relabelled(spla.LinearOperator):
    """A preconditioner M built for rows labelled `old` (by_label: its argsort), applied to
    rows labelled `new`:
    S^T M S + D^-1 (I - S^T S), S taking each new row to its old place and D the diagonal of
    the new matrix on the rows M has not seen; symmetric positive definite when M is, so
    conjugate gradients may use it."""

    def __init__(self, m: spla.LinearOperator, old: np.ndarray, by_label: np.ndarray,
                 new: np.ndarray, diagonal: np.ndarray) -> None:
        super().__init__(dtype=np.float64, shape=(new.size, new.size))
        at = np.minimum(np.searchsorted(old[by_label], new), old.size - 1)
        seen = old[by_label][at] == new
        self._m, self._n_old = m, old.size
        self._new, self._old = np.flatnonzero(seen), by_label[at[seen]]
        self._inverse_diagonal = np.where(seen, 0.0, 1.0 / diagonal)

    def _matvec(self, v: np.ndarray) -> np.ndarray:
        v = np.asarray(v).ravel()
        w = np.zeros(self._n_old)
        w[self._old] = v[self._new]
        out = v * self._inverse_diagonal
        out[self._new] = np.asarray(self._m.matvec(w)).ravel()[self._old]
        return out
