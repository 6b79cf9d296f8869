"""Kernel interpolation at points that are not particles, for the instruments.

Every function sums over the owned particles p[:n] only, so that the sums of
all ranks add up to the value on one rank (the caller reduces them): a point on
a slab boundary sees every particle once, halo copies never.

- `column_depth`: the water depth above z = 0 at x, D(x) = sum_b dx^2 W1(x - x_b)
  over the fluid particles, with W1 the 1-D cubic spline of smoothing length
  COLUMN_H_FACTOR dx. Each particle stands for its lattice cell of area dx^2 (an
  incompressible particle keeps it). With h1 = 2 dx the cubic spline is a cubic
  B-spline on the column spacing, so sum_i dx W1(x - x_i) = 1 exactly and a still
  lattice of depth d reads d to round-off (with h1 = 1.3 dx, the scene's usual h,
  the sum swings by +-0.3 %, 1.5 % of a 0.2 d wave). The column integral smooths
  over 4 dx in x and does not depend on which particles are flagged as surface.
- `point_sums`: Shepard sums sum_b V_b f_b W(r - r_b) and sum_b V_b W(r - r_b) at
  points, separately over the fluid and over all particles (V_b = m_b / rho0).
"""
from __future__ import annotations

import math

import numpy as np

from .jit import njit
from .kernels import kernel_value
from .particles import FLUID

COLUMN_H_FACTOR = 2.0  # smoothing length of the water-column integral, in dx


@njit(cache=True, inline="always")
def cubic_spline_1d(r: float, h: float) -> float:
    """The 1-D cubic spline, normalised on the line: 2/(3h) {1 - 1.5 q^2 + 0.75 q^3; 0.25 (2 - q)^3}."""
    q = abs(r) / h
    if q >= 2.0:
        return 0.0
    if q < 1.0:
        return (2.0 / (3.0 * h)) * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
    t = 2.0 - q
    return (2.0 / (3.0 * h)) * 0.25 * t * t * t


@njit(cache=True)
def column_depth(points_x, x, kind, n, cell_area, h):
    """Water depth above z = 0 at each of `points_x` (sorted ascending) from the owned fluid particles."""
    depth = np.zeros(points_x.shape[0])
    reach = 2.0 * h
    for b in range(n):
        if kind[b] != FLUID:
            continue
        first = np.searchsorted(points_x, x[b] - reach)
        last = np.searchsorted(points_x, x[b] + reach, side="right")
        for k in range(first, last):
            depth[k] += cell_area * cubic_spline_1d(points_x[k] - x[b], h)
    return depth


@njit(cache=True)
def point_sums(points_x, points_z, x, z, volume, kind, values, n, h, kernel):
    """Shepard sums at points sorted by x: (fluid weight, all weight, fluid sums, all sums), the sums
    of the rows of `values` (one row per interpolated field)."""
    n_points = points_x.shape[0]
    n_values = values.shape[0]
    weight_fluid = np.zeros(n_points)
    weight_all = np.zeros(n_points)
    sums_fluid = np.zeros((n_values, n_points))
    sums_all = np.zeros((n_values, n_points))
    reach = 2.0 * h
    for b in range(n):
        first = np.searchsorted(points_x, x[b] - reach)
        last = np.searchsorted(points_x, x[b] + reach, side="right")
        for k in range(first, last):
            wv = volume[b] * kernel_value(math.sqrt((points_x[k] - x[b]) ** 2 + (points_z[k] - z[b]) ** 2), h, kernel)
            if wv == 0.0:
                continue
            weight_all[k] += wv
            for v in range(n_values):
                sums_all[v, k] += wv * values[v, b]
            if kind[b] == FLUID:
                weight_fluid[k] += wv
                for v in range(n_values):
                    sums_fluid[v, k] += wv * values[v, b]
    return weight_fluid, weight_all, sums_fluid, sums_all
