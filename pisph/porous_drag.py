"""The Darcy-Forchheimer drag of Eq. (4) inside the projection, point-implicit.

Inside a porous zone the step's velocity satisfies

    u_{n+1} = u_n + dt (g + nu lap u_n) - dt grad(P)/rho0 - dt a u_{n+1},   a = nu n_w/K_p + C_f n_w^2 |u_n|/sqrt(K_p),

that is u_{n+1} = u*/(1 + dt a) - dt grad(P) / (rho0 (1 + dt a)), with u* the prediction without drag and
|u| lagged (taken at the step's start: in steady seepage u_n = u_{n+1}, so the balance
f = a u is met exactly). The projection therefore scales the predicted velocity by 1/(1 + dt a) and puts
the same factor into the PPE's coefficient c = 1/(rho0 (1 + dt a)), so that the velocity the PPE makes
divergence-free is the one the particles get. A drag applied to u* alone would leave c = 1/rho0 and the
pressure wrong by the factor 1 + dt a (in still water the hydrostatic pressure inside the medium would be
rho0 g z / (1 + dt a)): tests/test_porous.py sees that. Any K_p is stable: the factor lies in (0, 1].
"""
from __future__ import annotations

import math

import numpy as np

from .geometry import regions_containing
from .jit import njit
from .particles import FLUID, Particles
from .scene import Scene


class PorousDrag:
    """The drag of a scene's porous zones; a stage of the projection only where a scene has zones."""

    def __init__(self, scene: Scene) -> None:
        zones = scene.porous.zones
        self.zones = zones
        nu = scene.physics.nu
        # index -1 (clear water) reads the last entry: no drag
        self.linear = np.array([zone.linear_drag(nu) for zone in zones] + [0.0])
        self.quadratic = np.array([zone.quadratic_drag for zone in zones] + [0.0])

    def locate(self, p: Particles) -> None:
        """p.zone of every particle (owned and halo) from its position: the zones stand still, the water moves."""
        zone = regions_containing(self.zones, p.x, p.z)
        p.zone[:] = np.where(p.kind == FLUID, zone, -1)

    def implicit_factor(self, p: Particles, dt: float) -> np.ndarray:
        """1 / (1 + dt a) per particle (1 in clear water and for solids), a from p.zone and |u_n|."""
        return _implicit_factor(p.zone, p.u, p.w, self.linear, self.quadratic, dt)


@njit(cache=True, fastmath=False)
def _implicit_factor(zone, u, w, linear, quadratic, dt):
    """1 / (1 + dt (linear[z] + quadratic[z] |u|)), z the particle's zone (-1, clear water: the last entry)."""
    factor = np.empty(zone.shape[0])
    clear = linear.shape[0] - 1
    for a in range(zone.shape[0]):
        z = zone[a] if zone[a] >= 0 else clear
        factor[a] = 1.0 / (1.0 + dt * (linear[z] + quadratic[z] * math.hypot(u[a], w[a])))
    return factor
