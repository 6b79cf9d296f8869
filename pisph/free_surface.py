"""Free-surface detection (METHOD section 4, paper section 5.1).

A fluid particle whose summation density falls below `ratio * rho0` is a
surface particle and gets P = 0 as a Dirichlet row of the PPE. Wall and
dummy particles are never surface particles: their pressure follows the
fluid through the wall condition (`wall_pressure.py`). A droplet whose
particles reach no surface particle (it sits against walls, which fill its
density) is spray and gets P = 0 too (`unanchored_clusters`).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .particles import FLUID


def detect_free_surface(rho: np.ndarray, kind: np.ndarray, rho0: float, ratio: float) -> np.ndarray:
    return (kind == FLUID) & (rho < ratio * rho0)


@njit(cache=True)
def _root(parent, a):
    while parent[a] != a:
        parent[a] = parent[parent[a]]  # path halving
        a = parent[a]
    return a


@njit(cache=True)
def unanchored_clusters(offsets, indices, x, z, kind, surface, radius, n_owned):
    """Owned fluid particles whose cluster holds neither a surface particle nor a halo particle.

    A cluster is a set of fluid particles linked by pairs closer than `radius` (the kernel support).
    A PPE block of such a cluster sees only walls, whose pressure follows the fluid's (Neumann all
    round): it is singular up to the small gravity and impact terms, and its pressure can take any
    size. Measured: a 4-particle droplet against a wall in the 40-across dam break got 5e18 Pa from a
    solve that converged, and the next step failed. Such droplets are spray: P = 0. Clusters that
    reach the halo are assumed anchored (the rest of them lies on another rank)."""
    n = x.shape[0]
    parent = np.arange(n)
    for a in range(n_owned):
        if kind[a] != FLUID:
            continue
        for k in range(offsets[a], offsets[a + 1]):
            b = indices[k]
            if kind[b] != FLUID or b < a:  # each owned pair once (b < a was linked from b)
                continue
            if (x[a] - x[b]) ** 2 + (z[a] - z[b]) ** 2 >= radius * radius:
                continue
            ra = _root(parent, a)
            rb = _root(parent, b)
            if ra != rb:
                parent[max(ra, rb)] = min(ra, rb)  # the smaller index roots: trees stay shallow in lattice order
    anchored = np.zeros(n, np.bool_)
    for a in range(n):
        if kind[a] == FLUID and (surface[a] or a >= n_owned):
            anchored[_root(parent, a)] = True
    out = np.zeros(n_owned, np.bool_)
    for a in range(n_owned):
        if kind[a] == FLUID and not anchored[_root(parent, a)]:
            out[a] = True
    return out
