"""Integral quantities of a run, reduced over every rank, and the scan of the state check."""
from __future__ import annotations

import math

import numpy as np

from .jit import njit
from .particles import FLUID


@njit(cache=True)
def _fluid_totals(kind, mass, u, w, x, z, rho, surface, n, gravity, rho0, floor_ends, floor_heights):
    """One pass over the owned fluid: (kinetic, potential, volume, count, largest speed^2, front, depth below the
    floor, smallest x, largest x, largest z) of `fluid_diagnostics`; front -inf without a connected particle."""
    kinetic = potential = volume = 0.0
    count = 0
    speed2 = 0.0
    front = depth = x_high = z_high = -np.inf
    x_low = np.inf
    last = floor_ends.shape[0] - 1
    for a in range(n):
        if kind[a] != FLUID:
            continue
        count += 1
        v2 = u[a] * u[a] + w[a] * w[a]
        kinetic += 0.5 * mass[a] * v2
        potential += mass[a] * gravity * z[a]
        volume += mass[a] / rho0 if surface[a] else mass[a] / rho[a]
        speed2 = max(speed2, v2)
        if rho[a] >= 0.5 * rho0:
            front = max(front, x[a])
        piece = min(np.searchsorted(floor_ends, x[a]), last)  # `Tank.floor_table`'s rule
        depth = max(depth, floor_heights[piece] - z[a])
        x_low = min(x_low, x[a])
        x_high = max(x_high, x[a])
        z_high = max(z_high, z[a])
    return kinetic, potential, volume, count, speed2, front, depth, x_low, x_high, z_high


def fluid_diagnostics(p, n_owned: int, decomposition, gravity: float, rho0: float,
                      tank, end_walls: tuple[float, float]) -> dict[str, float]:
    """Kinetic and potential energy, volume, fastest speed, surge front and wall penetration of the fluid.

    Volume is sum m/rho over interior fluid particles plus m/rho0 over surface particles
    (a surface particle's summation density is truncated by the missing kernel support,
    so m/rho there would count empty space as fluid).
    Surge front: largest x of a fluid particle with density >= 0.5 rho0, which leaves out
    isolated spray.
    Wall penetration: how far the deepest fluid particle is past a wall line (`end_walls`, the x of the
    end walls where they are now, infinite if periodic; the floor; z = height under a lid); the first wall particles
    sit dx/2 behind the line, and the run stops when a particle gets past them.
    """
    kinetic, potential, volume, count, speed2, front, depth, x_low, x_high, z_high = _fluid_totals(
        p.kind, p.mass, p.u, p.w, p.x, p.z, p.rho, p.free_surface, n_owned, gravity, rho0, *tank.floor_table())
    sums = decomposition.sum_each([kinetic, potential, volume, count])
    if count:
        depth = max(depth, end_walls[0] - x_low, x_high - end_walls[1])
        if tank.lid:
            depth = max(depth, z_high - tank.height)
    else:
        depth = 0.0
    maxima = decomposition.max_each([np.sqrt(speed2), front, max(depth, 0.0)])
    # one reduction each for the sums and the maxima: the diagnostics run every step
    return {"kinetic_energy": float(sums[0]), "potential_energy": float(sums[1]), "volume": float(sums[2]),
            "n_fluid": float(sums[3]), "max_speed": float(maxima[0]), "front_x": float(maxima[1]),
            "wall_penetration": float(maxima[2])}


@njit(cache=True)
def state_scan(kind, x, z, u, w, n, x0, x1, z0, z1, speed_limit):
    """The owned fluid's faults, in one pass: (fastest, its speed, too fast, first out, how many out) with `fastest`
    the particle of the largest speed (the first NaN or infinite one if any), `too fast` when some speed is not at
    most speed_limit, `first out` the first particle not strictly inside x0 < x < x1, z0 < z < z1 (or not finite),
    -1 if none (`Simulation._check_state`)."""
    fastest = -1
    top = -1.0
    fastest_speed = 0.0
    too_fast = False
    first_out = -1
    outside = 0
    for a in range(n):
        if kind[a] != FLUID:
            continue
        speed = math.sqrt(u[a] * u[a] + w[a] * w[a])
        key = speed if math.isfinite(speed) else math.inf
        if key > top:
            fastest = a
            top = key
            fastest_speed = speed
        if not speed <= speed_limit:
            too_fast = True
        inside = (math.isfinite(x[a]) and math.isfinite(z[a]) and x[a] > x0 and x[a] < x1 and z[a] > z0
                  and z[a] < z1)
        if not inside:
            outside += 1
            if first_out < 0:
                first_out = a
    return fastest, fastest_speed, too_fast, first_out, outside
