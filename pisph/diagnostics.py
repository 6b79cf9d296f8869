"""Integral quantities of a run, reduced over every rank."""
from __future__ import annotations

import numpy as np

from .particles import FLUID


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
    sl = slice(0, n_owned)
    fluid = p.kind[sl] == FLUID
    m = p.mass[sl][fluid]
    u, w, z, rho = p.u[sl][fluid], p.w[sl][fluid], p.z[sl][fluid], p.rho[sl][fluid]
    surface = p.free_surface[sl][fluid]
    speed2 = u * u + w * w
    connected = rho >= 0.5 * rho0
    sums = decomposition.sum_each([0.5 * np.sum(m * speed2), np.sum(m * gravity * z),
                                   np.sum(np.where(surface, m / rho0, m / rho)), m.size])
    x = p.x[sl][fluid]
    depth = 0.0
    if m.size:
        depth = float(np.max(tank.floor_at(x) - z))
        depth = max(depth, float(end_walls[0] - x.min()), float(x.max() - end_walls[1]))
        if tank.lid:
            depth = max(depth, float(z.max() - tank.height))
    front = float(x[connected].max()) if connected.any() else -np.inf
    maxima = decomposition.max_each([np.sqrt(speed2.max()) if m.size else 0.0, front, max(depth, 0.0)])
    # one reduction each for the sums and the maxima: the diagnostics run every step
    return {"kinetic_energy": float(sums[0]), "potential_energy": float(sums[1]), "volume": float(sums[2]),
            "n_fluid": float(sums[3]), "max_speed": float(maxima[0]), "front_x": float(maxima[1]),
            "wall_penetration": float(maxima[2])}
