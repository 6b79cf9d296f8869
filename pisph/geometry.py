"""Initial particles of a scene: fluid lattices and tank walls (METHOD section 4).

Every particle sits at the centre of a dx x dx cell, so a wall line lies half
a spacing from the first fluid and the first wall layer. The wall is one layer
of WALL particles backed by DUMMY layers that fill the kernel support; every
solid particle carries the unit normal of its wall (diagonal in corners),
which the wall pressure condition uses.
"""
from __future__ import annotations

import math

import numpy as np

from .errors import SceneError
from .kernels import SUPPORT_RADIUS, kernel_id, kernel_value
from .particles import ABSORBER, DUMMY, FLUID, PADDLE, WALL, Particles
from .scene import Scene


def lattice_mass(scene: Scene) -> float:
    """Particle mass that makes the summation density of a full lattice exactly rho0.

    m = rho0 / sum_b W(r_ab) over an infinite lattice of spacing dx (self included),
    so a fluid at rest starts with rho = rho0 and no spurious PPE source.
    """
    dx, h = scene.dx, scene.h
    n = int(math.ceil(SUPPORT_RADIUS * h / dx)) + 1
    i, j = np.meshgrid(np.arange(-n, n + 1), np.arange(-n, n + 1))
    r = np.hypot(i, j).ravel() * dx
    kid = kernel_id(scene.kernel)
    total = sum(kernel_value(float(rb), h, kid) for rb in r)
    return scene.physics.rho0 / total


def wall_layers(scene: Scene) -> int:
    """Number of wall + dummy layers that fill the kernel support 2h behind the wall."""
    return int(math.ceil(SUPPORT_RADIUS * scene.h / scene.dx))


def build_particles(scene: Scene) -> Particles:
    """All particles of the scene, fluid first, with gids 0..n-1."""
    dx = scene.dx
    xs, zs = [], []
    for block in scene.fluid:
        nx = max(int(round((block.x_max - block.x_min) / dx)), 1)
        nz = max(int(round((block.z_max - block.z_min) / dx)), 1)
        gx, gz = np.meshgrid(block.x_min + (np.arange(nx) + 0.5) * dx, block.z_min + (np.arange(nz) + 0.5) * dx)
        xs.append(gx.ravel())
        zs.append(gz.ravel())
    fx, fz = np.concatenate(xs), np.concatenate(zs)
    _check_overlap(fx, fz, dx)

    bx, bz, bkind, bnx, bnz, bbody = _tank_walls(scene)
    n_fluid = fx.size
    n = n_fluid + bx.size
    kind = np.concatenate([np.full(n_fluid, FLUID, np.int8), bkind])
    p = Particles.empty(n)
    p.x[:] = np.concatenate([fx, bx])
    p.z[:] = np.concatenate([fz, bz])
    p.rho[:] = scene.physics.rho0
    p.mass[:] = lattice_mass(scene)
    p.kind[:] = kind
    p.gid[:] = np.arange(n)
    p.normal_x[n_fluid:] = bnx
    p.normal_z[n_fluid:] = bnz
    p.body[n_fluid:] = bbody
    return p


def _check_overlap(x: np.ndarray, z: np.ndarray, dx: float) -> None:
    cells = np.stack([np.floor(x / dx), np.floor(z / dx)], axis=1)
    if np.unique(cells, axis=0).shape[0] != cells.shape[0]:
        raise SceneError("fluid: fluid blocks overlap")


def _tank_walls(scene: Scene):
    """Wall and dummy particles of the tank: the floor, the side walls (not in a periodic tank)
    and the lid (if asked), each with the kernel support filled behind it.

    With a wave maker, the left wall above the floor is the piston (body PADDLE): it slides in +x
    over the floor, which runs under it. Returns positions, kinds, unit normals into the tank
    (diagonal in the corners) and bodies.
    """
    dx, tank = scene.dx, scene.tank
    layers = wall_layers(scene)
    nx = int(round(tank.length / dx))
    nz = int(round(tank.height / dx)) if tank.lid else int(math.ceil(tank.height / dx))
    if abs(nx * dx - tank.length) > 1e-6 * tank.length:
        raise SceneError(f"tank.length: {tank.length} is not a whole number of dx ({dx})")
    if tank.lid and abs(nz * dx - tank.height) > 1e-6 * tank.height:
        raise SceneError(f"tank.height: {tank.height} is not a whole number of dx ({dx}), as a lid needs")
    side = 0 if tank.periodic else layers
    top = layers if tank.lid else 0
    # an absorbing end wall moves out into `room`: the floor runs on under it
    extra = int(math.ceil(scene.absorber.room / dx)) if scene.absorber is not None else 0
    i, j = np.meshgrid(np.arange(-side, nx + side + extra), np.arange(-layers, nz + top))
    i, j = i.ravel(), j.ravel()
    solid = (i < 0) | (i >= nx) | (j < 0) | (j >= nz if tank.lid else False)
    solid &= (i < nx + side) | (j < 0)  # beyond the end wall: floor only
    i, j = i[solid], j[solid]
    normal_x = np.where(i < 0, 1.0, np.where(i >= nx, -1.0, 0.0))
    normal_z = np.where(j < 0, 1.0, np.where(j >= nz, -1.0, 0.0))
    # The first layer is the wall; deeper ones are dummies.
    first = np.where(i < 0, i == -1, np.where(i >= nx, i == nx, True)) & np.where(j < 0, j == -1, np.where(j >= nz, j == nz, True))
    if scene.absorber is not None:  # the floor the end wall uncovers as it moves out is plain floor
        under = (i >= nx) & (j < 0)
        normal_x[under] = 0.0
        first[under] = j[under] == -1
    kind = np.where(first, WALL, DUMMY).astype(np.int8)
    norm = np.hypot(normal_x, normal_z)
    body = np.zeros(i.size, np.int8)
    if scene.wave_maker is not None:
        body[(i < 0) & (j >= 0)] = PADDLE
    if scene.absorber is not None:
        body[(i >= nx) & (j >= 0)] = ABSORBER
    return (i + 0.5) * dx, (j + 0.5) * dx, kind, normal_x / norm, normal_z / norm, body
