"""The AMG hierarchy is reused through a renumbering of the rows (engine.ppe.solve)."""

import numpy as np
import pyamg
import scipy.sparse as sp

from engine.ppe.solve import PressureSolver


def _poisson(n: int = 80) -> sp.csr_matrix:
    return pyamg.gallery.poisson((n, n), format="csr")  # 6,400 rows: the AMG path


def test_a_permuted_system_reuses_the_hierarchy() -> None:
    rng = np.random.default_rng(3)
    a = _poisson()
    labels = np.arange(a.shape[0]) + 1000
    b = rng.normal(size=a.shape[0])
    solver = PressureSolver("amg", rtol=1e-8)
    x, first = solver.solve(a, b, np.zeros_like(b), labels=labels)
    assert first.setup and first.residual < 1e-8
    order = rng.permutation(a.shape[0])
    a2 = a[order][:, order].tocsr()
    x2, again = solver.solve(a2, b[order], np.zeros_like(b), labels=labels[order])
    assert not again.setup  # no rebuild: the old hierarchy, renumbered
    assert again.iterations <= first.iterations + 1
    assert np.allclose(x2, x[order], rtol=0, atol=1e-6 * np.abs(x).max())


def test_new_and_vanished_rows_still_converge() -> None:
    rng = np.random.default_rng(4)
    a = _poisson()
    n = a.shape[0]
    solver = PressureSolver("amg", rtol=1e-8)
    solver.solve(a, rng.normal(size=n), np.zeros(n), labels=np.arange(n))
    # 100 rows gone, 50 new identity rows (walls that joined): unknown to the hierarchy.
    keep = np.sort(rng.permutation(n)[100:])
    grown = sp.block_diag([a[keep][:, keep], sp.identity(50)]).tocsr()
    labels = np.concatenate([keep, n + np.arange(50)])
    b = rng.normal(size=grown.shape[0])
    x, stats = solver.solve(grown, b, np.zeros_like(b), labels=labels)
    assert stats.residual < 1e-8
    assert np.linalg.norm(grown @ x - b) / np.linalg.norm(b) < 1e-8


def test_unchanged_rows_use_the_hierarchy_as_built() -> None:
    a = _poisson()
    b = np.ones(a.shape[0])
    solver = PressureSolver("amg", rtol=1e-8)
    labels = np.arange(a.shape[0])
    _, first = solver.solve(a, b, np.zeros_like(b), labels=labels)
    _, second = solver.solve(a, b, np.zeros_like(b), labels=labels.copy())
    assert (second.setup, second.iterations) == (False, first.iterations)
