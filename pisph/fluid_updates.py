"""The step's per-particle updates between its pair loops, compiled (numba): each is one pass over the particles
where numpy made three to six, with a temporary array each.

The updates of prediction, filter, filtered positions, correction and move (`projection.py`) are all
value = start + scale (rate - offset) for the fluid and `other` elsewhere (`fluid_update`, or in place); the
neighbour list's cover test and skins are one pass each too. Compiled without floating-point licences (no fused
multiply-add), so each gives the very bits of the numpy expression it replaces.
"""
from __future__ import annotations

import math

import numpy as np

from .jit import njit
from .particles import FLUID


@njit(cache=True, fastmath=False)
def fluid_update(kind, start, scale, rate, offset, other):
    """where(kind == FLUID, start + scale (rate - offset), other) over len(start) particles; offset an array of
    that length, or of length 1 for one value for all."""
    n = start.shape[0]
    out = np.empty(n)
    stride = 1 if offset.shape[0] == n else 0
    for a in range(n):
        out[a] = start[a] + scale * (rate[a] - offset[a * stride]) if kind[a] == FLUID else other[a]
    return out


@njit(cache=True, fastmath=False)
def fluid_update_in_place(kind, values, scale, rate, n):
    """values[a] += scale rate[a] for the fluid particles a < n, in place (positions)."""
    for a in range(n):
        if kind[a] == FLUID:
            values[a] = values[a] + scale * rate[a]


@njit(cache=True, fastmath=False)
def largest_excess(x, z, x0, z0, half_margin, skin):
    """max over particles of |r - r0| + half_margin - skin: how far the farthest particle went beyond what a
    neighbour list allows it (`Projection.cover`); -1 with no particles."""
    if x.shape[0] == 0:
        return -1.0
    excess = -math.inf
    for a in range(x.shape[0]):
        value = math.sqrt((x[a] - x0[a]) ** 2 + (z[a] - z0[a]) ** 2) + half_margin - skin[a]
        if value != value:  # a NaN position: the caller searches again, and the state check ends the run
            return value
        excess = max(excess, value)
    return excess


@njit(cache=True, fastmath=False)
def particle_skins(u, w, spread, beta, accelerated, spread_margin, lift, floor, dt, cap):
    """min(1.1 (|u| + accelerated + beta (spread + spread_margin)) dt + lift + floor, cap) per particle
    (`Projection.skins`); spread an array per particle, or of length 1 for one value for all."""
    n = u.shape[0]
    out = np.empty(n)
    stride = 1 if spread.shape[0] == n else 0
    for a in range(n):
        speed = math.sqrt(u[a] * u[a] + w[a] * w[a])
        own = 1.1 * (speed + accelerated + beta * (spread[a * stride] + spread_margin)) * dt + lift + floor
        out[a] = cap if own > cap else own
    return out
