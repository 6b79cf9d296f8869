"""Damping zone at the downstream end of a flume (METHOD section 4, the paper's Eq. 25-26).

Fluid velocities in x0 <= x <= x0 + L are scaled after every step by a factor f(x):

- profile "paper" (Eq. 25-26, read literally): f = 1 - exp(-beta (L - (x - x0))), beta in 1/m.
  Applied every step, the damping per unit time depends on dt, and with beta L of order 1
  the factor at the zone start is already well below 1 (0.86 for beta L = 2): the zone
  entrance acts like a wall, and reflects (docs/validation.md#far-end).
- profile "smooth" (the default): du/dt = -sigma(x) u, integrated exactly over the step,
  f = exp(-sigma(x) dt), with sigma = beta sqrt(g/d) s^2 and s = (x - x0)/L: zero at the
  entrance, rising smoothly to beta sqrt(g/d) at the end wall. The rate does not depend
  on dt, and the slow rise lets a long wave enter without seeing an impedance jump.

Velocity damping cannot remove mass: the water a wave carries into the zone stays there
and runs back out as a long, low wave (part of the reflection, tests/test_flume.py).
"""
from __future__ import annotations

import math

import numpy as np

from .scene import Damping


class DampingZone:
    """The damping of one scene's zone, applied to the owned fluid particles."""

    def __init__(self, damping: Damping, tank_end: float, depth: float, gravity: float) -> None:
        self.damping = damping
        self.start = tank_end - damping.length
        self.rate = damping.beta * math.sqrt(gravity / depth) if gravity > 0 else damping.beta

    def factor(self, x: np.ndarray, dt: float) -> np.ndarray:
        """f(x) for one step of dt (1 outside the zone)."""
        length = self.damping.length
        s = np.clip((x - self.start) / length, 0.0, 1.0)
        if self.damping.profile == "paper":
            f = 1.0 - np.exp(-self.damping.beta * length * (1.0 - s))
        else:
            f = np.exp(-self.rate * s * s * dt)
        return np.where(x >= self.start, f, 1.0)

    def apply(self, x: np.ndarray, u: np.ndarray, w: np.ndarray, fluid: np.ndarray, dt: float) -> None:
        """Scale u and w of the fluid particles in the zone, in place."""
        inside = np.flatnonzero(fluid & (x >= self.start))
        if inside.size:
            f = self.factor(x[inside], dt)
            u[inside] *= f
            w[inside] *= f
