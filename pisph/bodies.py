"""Moving solid bodies: the wave maker's piston and the absorbing end wall.

Each body is a set of solid particles (`Particles.body`) that moves rigidly in x. A step asks every
body, in this order: `set_velocity` (the velocity over the coming step, before the halo is built),
`wall_condition` (what the wall pressure of the projection sees), `move` (with the fluid's move to r_{n+1},
before the density correction and the shifting: `projection.Projection.move_bodies`),
and `bounds` (the wall lines the fluid stays between, for the diagnostics and the failure check).
Only the bodies a scene has are made.

- `Piston`: the solitary-wave paddle of `wave_maker.SolitaryPaddle`; its velocity over a step is the
  analytic one at the step's end, its position the Newton solution of the trajectory there.
- `AbsorbingWall`: the right end wall moving with the depth-mean velocity of a long wave leaving the
  tank, u = c eta / (d + eta), c = sqrt(g (d + eta)), so it neither reflects the wave nor holds back the
  mass it carries (a damping zone does both, `damping.py`). eta is read by the column gauge
  (`instruments.water_depth`) delta = 4 dx in front of the wall, summed over all ranks, and taken as it was
  delta / c ago, when the wave now at the wall passed the gauge (reading it now is a phase lead that sends
  back a pulse of up to 0.77 k delta A). It moves within [L, L + room]; running out of room ends the run
  naming `absorber.room`. Its reflection: tests/test_flume.py and docs/validation.md.
"""
from __future__ import annotations

import math

import numpy as np

from .errors import SimulationError
from .instruments import water_depth
from .interpolation import COLUMN_H_FACTOR
from .jit import njit
from .particles import ABSORBER, FLUID, PADDLE, Particles


class Piston:
    """The wave maker: a piston at the left end of the tank following a solitary-wave trajectory."""

    def __init__(self, scene) -> None:
        self.paddle = scene.paddle()
        self.dx = scene.dx
        self.start = self.paddle.position(0.0)  # X(0) of the trajectory
        self.x = self.start  # X(t) at the current time
        self.face = scene.tank.x_min  # the face's rest position

    def set_velocity(self, owned: Particles, time: float, dt: float) -> None:
        owned.u[owned.body == PADDLE] = self.paddle.velocity(time + dt)

    def move(self, p: Particles, n: int, time: float, dt: float) -> None:
        position = self.paddle.position(time + dt)
        p.x[:n][p.body[:n] == PADDLE] += position - self.x
        self.x = position

    def state(self) -> dict:
        """What a checkpoint keeps (`checkpoint.py`)."""
        return {"x": self.x}

    def restore(self, state: dict) -> None:
        self.x = state["x"]

    def bounds(self) -> tuple[float, float]:
        """The wall line the fluid stays in front of (x0, none on the other side): the face at its
        displacement from the rest position (its first particles stand dx/2 behind it)."""
        return self.face + self.x - self.start, math.inf

    def wall_condition(self, p: Particles, u, normal_x, normal_z, impact):
        """Velocity, normal and impact weight of the solid particles for the wall pressure, with the floor
        under the piston's foot taken as part of the piston (`wall_pressure.wall_weights`).

        The piston slides over the floor, so behind its face below the floor line stand floor particles.
        With the fixed floor's condition (normal +z, at rest, no impact term) the pressure they extrapolate
        knows nothing of the horizontal gradient with which the piston accelerates the fluid, and the first
        columns curl at the foot. Every solid particle below the piston's lowest particle and behind its
        face takes the piston's velocity, normal +x and impact weight 1 (tests/test_wave_maker.py).
        Arrays are new (the particles' own fields are not changed)."""
        return _under_the_piston(p.body, p.kind, p.x, p.z, p.u, 0.5 * self.dx, u, normal_x, normal_z, impact)


@njit(cache=True)
def _under_the_piston(body, kind, x, z, piston_u, half, u, normal_x, normal_z, impact):
    """(u, normal_x, normal_z, impact) with every solid particle behind the piston's face (its largest x + half)
    and below its foot (its lowest z - half), not of the piston, given the piston's velocity (that of its first
    particle), normal +x and impact weight 1 (`Piston.wall_condition`); the arrays as they are if there is none."""
    face = -math.inf
    foot = math.inf
    first = -1
    for a in range(body.shape[0]):
        if body[a] == PADDLE:
            face = max(face, x[a])
            foot = min(foot, z[a])
            if first < 0:
                first = a
    if first < 0:
        return u, normal_x, normal_z, impact
    face += half
    foot -= half
    under = np.zeros(body.shape[0], np.bool_)
    for a in range(body.shape[0]):
        under[a] = kind[a] != FLUID and body[a] != PADDLE and x[a] < face and z[a] < foot
    if not under.any():
        return u, normal_x, normal_z, impact
    u, normal_x, normal_z, impact = u.copy(), normal_x.copy(), normal_z.copy(), impact.copy()
    for a in range(body.shape[0]):
        if under[a]:
            u[a] = piston_u[first]
            normal_x[a] = 1.0
            normal_z[a] = 0.0
            impact[a] = 1.0
    return u, normal_x, normal_z, impact


class AbsorbingWall:
    """The right end wall as an absorbing piston (see the module docstring)."""

    def __init__(self, scene, decomposition) -> None:
        self.scene = scene
        self.decomposition = decomposition
        self.depth = scene.still_water_depth
        self.gravity = scene.physics.gravity
        self.start = scene.tank.x_max  # the wall line at rest
        self.position = 0.0  # displacement of the wall line from its start [m]
        self.velocity = 0.0
        self.elevation = 0.0
        self.reading_offset = 2.0 * COLUMN_H_FACTOR * scene.dx  # gauge this far in front of the wall
        self.readings: list[tuple[float, float]] = []  # (time, eta at the gauge), the last delta / c of them

    def set_velocity(self, owned: Particles, time: float, dt: float) -> None:
        owned.u[owned.body == ABSORBER] = self.measure(owned, len(owned), time)

    def measure(self, p, n: int, time: float) -> float:
        """The wall's velocity for the coming step from eta in front of it (collective): the reading
        of the gauge delta / c ago, c = sqrt(g (d + eta)), interpolated between the stored ones."""
        x = np.array([self.start + self.position - self.reading_offset])
        now = float(water_depth(x, p, n, self.scene.dx, self.decomposition)[0]) - self.depth
        self.readings.append((time, now))
        lag = self.reading_offset / math.sqrt(self.gravity * max(self.depth + now, 1e-3 * self.depth))
        while len(self.readings) > 2 and self.readings[1][0] <= time - lag:
            self.readings.pop(0)  # keep one reading at or before time - lag
        times, values = zip(*self.readings)
        eta = float(np.interp(time - lag, times, values))  # within delta / c of the start: the first reading
        self.elevation = eta
        depth = max(self.depth + eta, 1e-3 * self.depth)
        self.velocity = math.sqrt(self.gravity * depth) * eta / depth
        return self.velocity

    def move(self, p: Particles, n: int, time: float, dt: float) -> None:
        """Move the owned wall particles by velocity dt."""
        step = max(self.velocity * dt, -self.position)  # not back past its rest position
        room = self.scene.absorber.room
        if self.position + step > room:
            raise SimulationError(f"absorber: the end wall would leave [{self.start}, {self.start + room}] m "
                                  f"(eta in front of it {self.elevation:.3g} m); give it more absorber.room")
        p.x[:n][p.body[:n] == ABSORBER] += step
        self.position += step

    def state(self) -> dict:
        """What a checkpoint keeps (`checkpoint.py`)."""
        return {"position": self.position, "velocity": self.velocity, "elevation": self.elevation}

    def restore(self, state: dict) -> None:
        self.position, self.velocity, self.elevation = state["position"], state["velocity"], state["elevation"]

    def bounds(self) -> tuple[float, float]:
        """The wall line the fluid stays behind (x1): the end wall where it has moved to."""
        return -math.inf, self.start + self.position

    def wall_condition(self, p: Particles, u, normal_x, normal_z, impact):
        return u, normal_x, normal_z, impact


def moving_bodies(scene, decomposition) -> list:
    """The moving bodies of a scene (none for most)."""
    bodies: list = []
    if scene.wave_maker is not None:
        bodies.append(Piston(scene))
    if scene.absorber is not None:
        bodies.append(AbsorbingWall(scene, decomposition))
    return bodies
