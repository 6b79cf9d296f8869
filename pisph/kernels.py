"""SPH smoothing kernels in 2-D, as numba device functions.

Both kernels have compact support 2h (q = r/h in [0, 2]).

- Cubic spline (Monaghan & Lattanzio 1985), the paper's Eq. (21):
  W = 10/(7 pi h^2) * {1 - 1.5 q^2 + 0.75 q^3 (q < 1); 0.25 (2 - q)^3 (1 <= q < 2)}.
- Wendland C2 (Wendland 1995) in the 2h-support form used by SPH codes:
  W = 7/(4 pi h^2) * (1 - q/2)^4 (2 q + 1).

Kernels are selected by an integer id so that compiled loops take the id as
an argument instead of a Python callable.
"""
from __future__ import annotations

import math

from .jit import njit

CUBIC_SPLINE = 0
WENDLAND_C2 = 1
KERNEL_IDS = {"cubic_spline": CUBIC_SPLINE, "wendland_c2": WENDLAND_C2}
SUPPORT_RADIUS = 2.0  # in units of h, for both kernels


@njit(cache=True, inline="always")
def kernel_value(r: float, h: float, kernel: int) -> float:
    """W(r, h) for the kernel with id `kernel` (2-D normalisation); 0 for r >= 2h.

    Without a branch on q: the cubic spline is 0.25 (2 - q)_+^3 - (1 - q)_+^3, which expands to the
    two pieces above. In disordered particles the side of q = 1 a neighbour falls on is random, so a
    branch on it is often mispredicted (tests/test_kernels.py checks the pieces)."""
    q = r / h
    if kernel == CUBIC_SPLINE:
        sigma = 10.0 / (7.0 * math.pi * h * h)
        t2 = max(2.0 - q, 0.0)
        t1 = max(1.0 - q, 0.0)
        return sigma * (0.25 * t2 * t2 * t2 - t1 * t1 * t1)
    sigma = 7.0 / (4.0 * math.pi * h * h)
    t = max(1.0 - 0.5 * q, 0.0)
    return sigma * t * t * t * t * (2.0 * q + 1.0)


@njit(cache=True, inline="always")
def kernel_derivative(r: float, h: float, kernel: int) -> float:
    """dW/dr (<= 0) for the kernel with id `kernel`; 0 for r >= 2h, without a branch on q (`kernel_value`).

    The gradient is grad_a W_ab = (r_ab / |r_ab|) dW/dr.
    """
    q = r / h
    if kernel == CUBIC_SPLINE:
        sigma = 10.0 / (7.0 * math.pi * h * h * h)
        t2 = max(2.0 - q, 0.0)
        t1 = max(1.0 - q, 0.0)
        return sigma * (3.0 * t1 * t1 - 0.75 * t2 * t2)
    sigma = 7.0 / (4.0 * math.pi * h * h * h)
    t = max(1.0 - 0.5 * q, 0.0)
    return -sigma * 5.0 * q * t * t * t


def kernel_id(name: str) -> int:
    """The integer id of a kernel given by name ('cubic_spline', 'wendland_c2')."""
    try:
        return KERNEL_IDS[name]
    except KeyError:
        raise ValueError(f"kernel: unknown kernel {name!r}; choose one of {sorted(KERNEL_IDS)}") from None
