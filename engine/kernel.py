"""Quintic spline kernel (Morris 1997), support 3h, one code path for 2-D and 3-D.

W(q) = sigma * [(3-q)^5 - 6(2-q)^5 + 15(1-q)^5], each bracket present while its base is > 0,
with sigma = 7 / (478 pi h^2) in 2-D and 1 / (120 pi h^3) in 3-D (method.md), and 1 / (120 h)
in 1-D (the column sums of engine.effects.gauges integrate over the horizontal only).
"""

from __future__ import annotations

import math

import numba as nb


@nb.njit(cache=True, inline="always")
def sigma(h: float, dim: int) -> float:
    if dim == 1:
        return 1.0 / (120.0 * h)
    if dim == 2:
        return 7.0 / (478.0 * math.pi * h * h)
    return 1.0 / (120.0 * math.pi * h * h * h)


@nb.njit(cache=True, inline="always")
def w_of_q(q: float) -> float:
    """Unnormalised kernel shape."""
    if q >= 3.0:
        return 0.0
    a = 3.0 - q
    w = a * a * a * a * a
    if q < 2.0:
        b = 2.0 - q
        w -= 6.0 * b * b * b * b * b
        if q < 1.0:
            c = 1.0 - q
            w += 15.0 * c * c * c * c * c
    return w


@nb.njit(cache=True, inline="always")
def dw_dq(q: float) -> float:
    """Derivative of the unnormalised shape with respect to q."""
    if q >= 3.0:
        return 0.0
    a = 3.0 - q
    d = -5.0 * a * a * a * a
    if q < 2.0:
        b = 2.0 - q
        d += 30.0 * b * b * b * b
        if q < 1.0:
            c = 1.0 - q
            d -= 75.0 * c * c * c * c
    return d


@nb.njit(cache=True, inline="always")
def kernel(r: float, h: float, dim: int) -> float:
    return sigma(h, dim) * w_of_q(r / h)


@nb.njit(cache=True, inline="always")
def kernel_f(r: float, h: float, dim: int) -> float:
    """F(r) = (1/r) dW/dr, so that grad_i W_ij = F(r_ij) * (x_i - x_j). F <= 0.

    At r -> 0 the quintic's slope vanishes, so F stays finite (limit taken at r = 0)."""
    if r < 1e-12 * h:
        # dw/dq ~ w''(0) q near 0, so (1/r) dW/dr -> sigma w''(0) / h^2, w''(0) = -120.
        return sigma(h, dim) * (20.0 * 27.0 - 120.0 * 8.0 + 300.0) / (h * h)
    return sigma(h, dim) * dw_dq(r / h) / (h * r)
