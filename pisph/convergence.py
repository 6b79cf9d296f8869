"""Differences between runs at successive resolutions and the order of convergence they show.

With an error e(dx) = C dx^p, the differences between successive runs at dx_3 > dx_2 > dx_1 are
D_32 = C (dx_3^p - dx_2^p) and D_21 = C (dx_2^p - dx_1^p); their ratio depends on p alone and rises with
it, so p is found by bisection (the ratios dx_3/dx_2 and dx_2/dx_1 need not be equal). Differences are
RMS norms of one run's series against another's, on the coarser run's samples.
"""
from __future__ import annotations

import numpy as np


def rms_difference(x_a: np.ndarray, y_a: np.ndarray, x_b: np.ndarray, y_b: np.ndarray) -> float:
    """RMS of y_a - y_b over the samples x_a where both are defined (y_b interpolated; NaN = dry)."""
    x_a, y_a, x_b, y_b = (np.asarray(v, float) for v in (x_a, y_a, x_b, y_b))
    good_b = np.isfinite(y_b)
    inside = (x_a >= x_b[good_b].min()) & (x_a <= x_b[good_b].max()) if good_b.any() else np.zeros_like(x_a, bool)
    b = np.interp(x_a, x_b[good_b], y_b[good_b]) if good_b.any() else np.full_like(x_a, np.nan)
    both = inside & np.isfinite(y_a) & np.isfinite(b)
    if not both.any():
        return float("nan")
    return float(np.sqrt(np.mean((y_a[both] - b[both]) ** 2)))


def observed_order(dx: tuple[float, float, float], coarse: float, fine: float) -> float | None:
    """p from D_32 = `coarse` (between dx[0] and dx[1]) and D_21 = `fine` (between dx[1] and dx[2]),
    dx[0] > dx[1] > dx[2]; None when no p in (0.001, 12) fits (differences that grow fit none)."""
    h3, h2, h1 = dx
    if not (coarse > 0 and fine > 0 and h3 > h2 > h1 > 0):
        return None
    target = coarse / fine

    def ratio(p: float) -> float:
        return (h3 ** p - h2 ** p) / (h2 ** p - h1 ** p)

    low, high = 1e-3, 12.0
    if not ratio(low) < target < ratio(high):
        return None
    for _ in range(100):
        mid = 0.5 * (low + high)
        if ratio(mid) < target:
            low = mid
        else:
            high = mid
    return 0.5 * (low + high)
