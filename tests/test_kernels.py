"""Kernel normalisation, moments and derivative (METHOD section 3, Eq. 21)."""
import math
import os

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


_DENSITY_OF_TWO = """
import numpy as np
from pisph import operators, jit
from pisph.kernels import CUBIC_SPLINE
from pisph.neighbours import build_neighbour_list
x, z = np.array([0.0, 0.005]), np.zeros(2)
nl = build_neighbour_list(x, z, 0.013)
rho = operators.predicted_density(nl.offsets, nl.indices, x, z, np.full(2, 0.025), np.zeros(2, np.int8), 0.0065,
                                  CUBIC_SPLINE, 2, 0.0)
print(rho[0], jit.cache_directory())
"""


def test_the_cache_follows_every_module_of_the_package(tmp_path):
    # numba checks a cached loop against its own file only: `operators.predicted_density` inlines
    # `kernels.kernel_value`, so a change to kernels.py alone must still reach it. A copy of the package, run twice
    # in fresh processes (the first compiles into the copy's cache), with the cubic spline's constant doubled in
    # between: the density of the second run is twice the first's (to round-off) and the cache is another one.
    import shutil
    import subprocess
    import sys
    from pathlib import Path

    import pisph
    copy = tmp_path / "pisph"
    shutil.copytree(Path(pisph.__file__).parent, copy, ignore=shutil.ignore_patterns("__pycache__"))
    env = {key: value for key, value in os.environ.items() if key != "NUMBA_CACHE_DIR"}
    env["PYTHONPATH"] = str(tmp_path)

    def density():
        out = subprocess.run([sys.executable, "-c", _DENSITY_OF_TWO], env=env, cwd=tmp_path, capture_output=True,
                             text=True, timeout=600)
        assert out.returncode == 0, out.stderr
        value, cache = out.stdout.split()
        assert Path(cache).is_relative_to(copy)  # the copy, not this checkout
        return float(value), cache

    before, cache_before = density()
    assert density() == (before, cache_before)  # a second run of the same package: the same cache, the same value
    kernels = copy / "kernels.py"
    text, cubic = kernels.read_text(), "sigma = 10.0 / (7.0 * math.pi * h * h)\n"
    assert text.count(cubic) == 1
    kernels.write_text(text.replace(cubic, cubic.replace("10.0", "20.0")))
    after, cache_after = density()
    assert cache_after != cache_before
    assert after == pytest.approx(2.0 * before, rel=1e-12)
