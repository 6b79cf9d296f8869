"""Kernel normalisation, moments and derivative (METHOD section 3, Eq. 21)."""
import math

import numpy as np
import pytest

from pisph.kernels import CUBIC_SPLINE, WENDLAND_C2, kernel_derivative, kernel_value

KERNELS = [CUBIC_SPLINE, WENDLAND_C2]


def _grid_sum(kernel, h, spacing, weight):
    n = int(math.ceil(2 * h / spacing)) + 1
    total = 0.0
    for i in range(-n, n + 1):
        for j in range(-n, n + 1):
            total += weight(i * spacing, j * spacing, kernel, h)
    return total * spacing * spacing


@pytest.mark.parametrize("kernel", KERNELS)
def test_kernel_integrates_to_one(kernel):
    # Midpoint-rule integral on a grid of spacing h/40: quadrature error of a C1/C2 kernel is well below 1e-3.
    h = 0.013
    total = _grid_sum(kernel, h, h / 40, lambda x, z, k, hh: kernel_value(math.hypot(x, z), hh, k))
    assert total == pytest.approx(1.0, abs=1e-3)


@pytest.mark.parametrize("kernel", KERNELS)
def test_second_moment_of_gradient_is_minus_identity(kernel):
    # sum V (x_b - x_a) dW/dx_a over a fine grid approximates -integral x dW/dx = -1 (integration by parts).
    h = 0.013

    def xx(x, z, k, hh):
        r = math.hypot(x, z)
        if r == 0.0:
            return 0.0
        return x * kernel_derivative(r, hh, k) * x / r

    assert _grid_sum(kernel, h, h / 40, xx) == pytest.approx(-1.0, abs=2e-3)


@pytest.mark.parametrize("kernel", KERNELS)
def test_derivative_matches_finite_difference_and_support(kernel):
    h = 0.01
    for q in np.linspace(0.05, 1.95, 39):
        r = q * h
        step = 1e-7 * h
        numeric = (kernel_value(r + step, h, kernel) - kernel_value(r - step, h, kernel)) / (2 * step)
        assert kernel_derivative(r, h, kernel) == pytest.approx(numeric, rel=1e-5, abs=1e-6 / h**3)
    assert kernel_value(2.0 * h, h, kernel) == 0.0
    assert kernel_derivative(2.0 * h, h, kernel) == 0.0
    assert kernel_value(0.0, h, kernel) > kernel_value(0.5 * h, h, kernel) > kernel_value(1.5 * h, h, kernel) > 0


def test_cubic_spline_normalisation_constant():
    # Eq. (21): W(0) = 10 / (7 pi h^2).
    h = 0.02
    assert kernel_value(0.0, h, CUBIC_SPLINE) == pytest.approx(10.0 / (7.0 * math.pi * h * h), rel=1e-12)


def test_cubic_spline_equals_the_papers_two_pieces_and_vanishes_beyond_the_support():
    # kernel_value evaluates Eq. (21) without a branch on q; its pieces, written out, must agree to round-off
    # (1e-14 relative: a few operations on numbers of order one), and beyond 2h (pairs of a list with a skin)
    # both W and dW/dr are exactly 0.
    h = 0.013
    sigma = 10.0 / (7.0 * math.pi * h * h)
    for q in np.linspace(0.0, 3.0, 301):
        if q < 1.0:
            piece, slope = 1.0 - 1.5 * q * q + 0.75 * q ** 3, -3.0 * q + 2.25 * q * q
        elif q < 2.0:
            piece, slope = 0.25 * (2.0 - q) ** 3, -0.75 * (2.0 - q) ** 2
        else:
            piece = slope = 0.0
        assert kernel_value(q * h, h, CUBIC_SPLINE) == pytest.approx(sigma * piece, rel=1e-14, abs=1e-14 * sigma)
        assert kernel_derivative(q * h, h, CUBIC_SPLINE) == pytest.approx(sigma / h * slope, rel=1e-14,
                                                                          abs=1e-14 * sigma / h)
    for kernel in KERNELS:
        assert kernel_value(2.5 * h, h, kernel) == 0.0 and kernel_derivative(2.5 * h, h, kernel) == 0.0
