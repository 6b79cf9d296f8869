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

import numpy as np

from .geometry import regions_containing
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
        speed = np.hypot(p.u, p.w)
        drag = self.linear[p.zone] + self.quadratic[p.zone] * speed
        return 1.0 / (1.0 + dt * drag)
