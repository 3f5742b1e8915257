"""The quintic spline: normalised to one, gradient equal to finite differences."""

import numpy as np
import pytest

from engine.kernel import kernel, kernel_f


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("h", [0.01, 1.0])
def test_kernel_integrates_to_one(dim: int, h: float) -> None:
    # Radial quadrature: int W dV = int_0^3h W(r) S_d r^(d-1) dr, S_2 = 2 pi, S_3 = 4 pi.
    r = np.linspace(0.0, 3.0 * h, 200_001)
    w = np.array([kernel(x, h, dim) for x in r[::100]])
    rr = r[::100]
    shell = 2 * np.pi * rr if dim == 2 else 4 * np.pi * rr**2
    integral = np.trapezoid(w * shell, rr)
    assert integral == pytest.approx(1.0, abs=2e-6)


@pytest.mark.parametrize("dim", [2, 3])
def test_kernel_vanishes_at_support(dim: int) -> None:
    assert kernel(3.0, 1.0, dim) == 0.0
    assert kernel(2.999999, 1.0, dim) > 0.0
    assert kernel_f(3.5, 1.0, dim) == 0.0


@pytest.mark.parametrize("dim", [2, 3])
def test_gradient_matches_finite_differences(dim: int) -> None:
    h, eps = 0.7, 1e-6
    for r in np.linspace(0.05, 2.95, 40):
        dw = (kernel(r + eps, h, dim) - kernel(r - eps, h, dim)) / (2 * eps)
        assert kernel_f(r, h, dim) * r == pytest.approx(dw, rel=1e-6, abs=1e-9)


def test_gradient_finite_at_origin() -> None:
    # (1/r) dW/dr has a finite limit at r = 0: the value there equals the value just beside it.
    assert kernel_f(0.0, 1.0, 3) == pytest.approx(kernel_f(1e-5, 1.0, 3), rel=1e-6)
