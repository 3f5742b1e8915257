"""Cell-list neighbour search equals brute force (a wall row: its fluid neighbours and itself)."""

import numpy as np
import pytest

from engine.kernel import kernel, kernel_f
from engine.neighbours import CellGrid, cell_order, find_neighbours


@pytest.mark.parametrize("dim", [2, 3])
def test_equals_brute_force(dim: int) -> None:
    rng = np.random.default_rng(1)
    n, h = 600 if dim == 2 else 1500, 0.03
    pos = rng.uniform(0.0, 0.5, (n, dim))
    is_wall = rng.uniform(size=n) < 0.3
    grid = CellGrid.covering(pos.min(0), pos.max(0), 3 * h)
    nb = find_neighbours(pos, grid, h, 2.0, is_wall)
    d = np.linalg.norm(pos[:, None, :] - pos[None, :, :], axis=2)
    for i in range(0, n, 7):
        near = d[i] < 3 * h
        if is_wall[i]:  # no step uses a wall-wall pair
            near &= ~is_wall
            near[i] = True
        expected = set(np.flatnonzero(near))
        row = slice(nb.indptr[i], nb.indptr[i + 1])
        got = nb.nbr[row]
        assert set(got.tolist()) == expected
        for j, f in zip(got, nb.fij[row], strict=True):
            assert f == pytest.approx(kernel_f(d[i, j], h, dim), rel=1e-12)
        rho = sum(2.0 * kernel(d[i, j], h, dim) for j in expected)
        rho_wall = sum(2.0 * kernel(d[i, j], h, dim) for j in expected if is_wall[j])
        assert nb.rho[i] == pytest.approx(rho, rel=1e-12)
        assert nb.rho_wall[i] == pytest.approx(rho_wall, rel=1e-12, abs=1e-300)


def test_cell_order_groups_cells() -> None:
    rng = np.random.default_rng(2)
    pos = rng.uniform(0, 1, (500, 3))
    grid = CellGrid.covering(np.zeros(3), np.ones(3), 0.2)
    order = cell_order(pos, grid)
    assert sorted(order.tolist()) == list(range(500))
    cells = np.floor((pos[order] - grid.origin) / grid.size).astype(int)
    lin = cells[:, 0] + grid.shape[0] * (cells[:, 1] + grid.shape[1] * cells[:, 2])
    assert np.all(np.diff(lin) >= 0)
