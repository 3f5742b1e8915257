"""Rasterise triangles onto vertical columns of a regular x-y grid (vectorised, no ray library).

Each triangle is projected onto x-y; every grid column inside the projection gets one hit with
the triangle's z there (barycentric interpolation). This replaces per-column ray casting: the
work is one pass over (triangle, candidate column) pairs, done in chunks of numpy arrays.

Two rules for columns that lie exactly on an edge or vertex (common: grid nodes and lattice
columns are often aligned):
- inclusive: a column on a shared edge is hit by both triangles (same z); right for heights.
- exact (top-left rule, as GPUs rasterise): each column is hit by exactly one of the triangles
  sharing an edge, so crossing counts are exact; right for inside/outside parity of solids.
"""

from __future__ import annotations

import numpy as np

_CHUNK = 1_000_000  # (triangle, column) pairs per numpy pass: bounded memory (~150 MB peak)


def _axis(values: np.ndarray) -> tuple[float, float, int]:
    v = np.asarray(values, dtype=np.float64)
    step = float(v[1] - v[0]) if len(v) > 1 else 1.0
    return float(v[0]), step, len(v)


def _edge(ax, ay, bx, by, px, py):  # noqa: ANN001, ANN202 - numpy arrays throughout
    """Edge function (b - a) x (p - a), evaluated in a canonical vertex order so that the two
    triangles sharing an edge get bit-identical values (then on-edge ties are consistent)."""
    swap = (ax > bx) | ((ax == bx) & (ay > by))
    sx = np.where(swap, bx, ax)
    sy = np.where(swap, by, ay)
    ex = np.where(swap, ax, bx)
    ey = np.where(swap, ay, by)
    w = (ex - sx) * (py - sy) - (ey - sy) * (px - sx)
    return np.where(swap, -w, w)


def column_hits(
    vertices: np.ndarray,
    faces: np.ndarray,
    xs: np.ndarray,
    ys: np.ndarray,
    *,
    exact: bool = False,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """All (i, j, z): column (xs[i], ys[j]) crosses a triangle at height z.

    xs and ys must be regular (constant spacing). Vertical triangles (no x-y area) give no hits.
    """
    x0, sx, nx = _axis(xs)
    y0, sy, ny = _axis(ys)
    tri = np.asarray(vertices, dtype=np.float64)[np.asarray(faces)]
    px, py, pz = tri[:, :, 0], tri[:, :, 1], tri[:, :, 2]
    a2 = (px[:, 1] - px[:, 0]) * (py[:, 2] - py[:, 0]) - (px[:, 2] - px[:, 0]) * (
        py[:, 1] - py[:, 0]
    )
    # Orient every triangle counter-clockwise in x-y so that inside means all w >= 0.
    cw = a2 < 0
    for arr in (px, py, pz):
        arr[cw, 1], arr[cw, 2] = arr[cw, 2].copy(), arr[cw, 1].copy()
    a2 = np.abs(a2)
    scale = np.maximum(np.ptp(px, axis=1), np.ptp(py, axis=1))
    flat = a2 > 1e-12 * scale**2
    tol = 1e-9
    i0 = np.clip(np.ceil((px.min(axis=1) - x0) / sx - tol), 0, nx).astype(np.int64)
    i1 = np.clip(np.floor((px.max(axis=1) - x0) / sx + tol), -1, nx - 1).astype(np.int64)
    j0 = np.clip(np.ceil((py.min(axis=1) - y0) / sy - tol), 0, ny).astype(np.int64)
    j1 = np.clip(np.floor((py.max(axis=1) - y0) / sy + tol), -1, ny - 1).astype(np.int64)
    ni = np.maximum(i1 - i0 + 1, 0)
    nj = np.maximum(j1 - j0 + 1, 0)
    counts = np.where(flat, ni * nj, 0)
    tris = np.flatnonzero(counts)
    out_i, out_j, out_z = [], [], []
    start = 0
    csum = np.cumsum(counts[tris])
    while start < len(tris):
        base = csum[start - 1] if start else 0
        stop = int(np.searchsorted(csum, base + _CHUNK, side="right"))
        stop = max(stop, start + 1)
        t_ids = tris[start:stop]
        c = counts[t_ids]
        t = np.repeat(t_ids, c)
        offs = np.repeat(np.cumsum(c) - c, c)
        local = np.arange(len(t), dtype=np.int64) - offs
        ii = i0[t] + local // nj[t]
        jj = j0[t] + local % nj[t]
        qx = x0 + ii * sx
        qy = y0 + jj * sy
        X, Y, Z = px[t], py[t], pz[t]
        w0 = _edge(X[:, 1], Y[:, 1], X[:, 2], Y[:, 2], qx, qy)
        w1 = _edge(X[:, 2], Y[:, 2], X[:, 0], Y[:, 0], qx, qy)
        w2 = _edge(X[:, 0], Y[:, 0], X[:, 1], Y[:, 1], qx, qy)
        if exact:
            inside = np.ones(len(t), dtype=bool)
            for w, (a, b) in ((w0, (1, 2)), (w1, (2, 0)), (w2, (0, 1))):
                dx = X[:, b] - X[:, a]
                dy = Y[:, b] - Y[:, a]
                # Top-left rule: an edge owns its on-edge columns for one of its two
                # directions only, so exactly one of two neighbouring triangles counts them.
                owns = (dy < 0) | ((dy == 0) & (dx > 0))
                inside &= (w > 0) | ((w == 0) & owns)
        else:
            lim = -tol * a2[t]
            inside = (w0 >= lim) & (w1 >= lim) & (w2 >= lim)
        w0, w1, w2 = w0[inside], w1[inside], w2[inside]
        Z = Z[inside]
        z = (w0 * Z[:, 0] + w1 * Z[:, 1] + w2 * Z[:, 2]) / (w0 + w1 + w2)
        out_i.append(ii[inside])
        out_j.append(jj[inside])
        out_z.append(z)
        start = stop
    if not out_i:
        e = np.zeros(0, dtype=np.int64)
        return e, e.copy(), np.zeros(0)
    return np.concatenate(out_i), np.concatenate(out_j), np.concatenate(out_z)


def surface_heights(
    vertices: np.ndarray, faces: np.ndarray, xs: np.ndarray, ys: np.ndarray
) -> np.ndarray:
    """Top surface height z[i, j] over column (xs[i], ys[j]); NaN where no triangle lies above
    or below the column. The top surface is used, so a terrain exported as a closed block
    (with a bottom) works too."""
    ii, jj, z = column_hits(vertices, faces, xs, ys)
    out = np.full(len(xs) * len(ys), -np.inf)
    np.maximum.at(out, ii * len(ys) + jj, z)
    out[np.isneginf(out)] = np.nan
    return out.reshape(len(xs), len(ys))


def inside_solid(
    vertices: np.ndarray,
    faces: np.ndarray,
    xs: np.ndarray,
    ys: np.ndarray,
    zs: np.ndarray,
) -> np.ndarray:
    """Boolean (nx, ny, nz): lattice point (xs[i], ys[j], zs[k]) inside a closed solid.

    Parity of the crossings below each point along the vertical ray; zs must be ascending.
    """
    ii, jj, z = column_hits(vertices, faces, xs, ys, exact=True)
    nz = len(zs)
    kz = np.searchsorted(np.asarray(zs), z, side="right")
    toggles = np.zeros((len(xs), len(ys), nz + 1), dtype=np.int32)
    np.add.at(toggles, (ii, jj, kz), 1)
    return (np.cumsum(toggles, axis=2)[:, :, :nz] % 2).astype(bool)
