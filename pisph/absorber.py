"""Absorbing end wall: the right wall of the tank moves with the water leaving through it.

A long wave of elevation eta on depth d carries the depth-mean velocity u = c eta / (d + eta),
c = sqrt(g (d + eta)) (the same relation the piston wave maker follows, `wave_maker.py`). A wall
that moves with that velocity is transparent to the wave: it neither reflects it nor holds back
the mass it carries (a damping zone does both, `damping.py`). eta is read by the column gauge
(`instruments.water_depth`) a few particle spacings in front of the wall, summed over all
ranks; the wall moves by u dt each step, forwards or back, within [L, L + room]; running out of
room ends the run with a message naming `absorber.room`.
"""
from __future__ import annotations

import math

import numpy as np

from .errors import SimulationError
from .instruments import water_depth
from .interpolation import COLUMN_H_FACTOR
from .particles import ABSORBER


class AbsorbingWall:
    def __init__(self, scene, decomposition) -> None:
        self.scene = scene
        self.decomposition = decomposition
        self.depth = scene.still_water_depth
        self.gravity = scene.physics.gravity
        self.start = scene.tank.length  # the wall line at rest
        self.position = 0.0  # displacement of the wall line from its start [m]
        self.velocity = 0.0
        self.elevation = 0.0
        self.reading_offset = 2.0 * COLUMN_H_FACTOR * scene.dx  # gauge this far in front of the wall

    def measure(self, p, n: int) -> float:
        """The wall's velocity for the coming step from eta in front of it (collective)."""
        x = np.array([self.start + self.position - self.reading_offset])
        eta = float(water_depth(x, p, n, self.scene.dx, self.decomposition)[0]) - self.depth
        self.elevation = eta
        depth = max(self.depth + eta, 1e-3 * self.depth)
        self.velocity = math.sqrt(self.gravity * depth) * eta / depth
        return self.velocity

    def move(self, p, n: int, dt: float) -> None:
        """Move the owned wall particles by velocity dt."""
        step = max(self.velocity * dt, -self.position)  # not back past its rest position
        room = self.scene.absorber.room
        if self.position + step > room:
            raise SimulationError(f"absorber: the end wall would leave [{self.start}, {self.start + room}] m "
                                  f"(eta in front of it {self.elevation:.3g} m); give it more absorber.room")
        p.x[:n][p.body[:n] == ABSORBER] += step
        self.position += step
