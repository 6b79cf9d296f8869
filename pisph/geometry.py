"""Initial particles of a scene: water and the solid boundaries around it (METHOD section 4).

Every particle sits at the centre of a cell of a dx lattice that starts at the tank's x_min and at z = 0,
so a wall line on the lattice lies half a spacing from the first fluid and the first wall layer.

- The open region is the tank (x_min < x < x_max, floor(x) < z, z < height under a lid) less the solid
  blocks. Water fills the open cells below the water level and inside the fluid rectangles.
- The solid boundary is made of pieces at most dx/2 long of the tank's outline (walls, floor pieces,
  the steps between them, the lid) and of the blocks' outlines, each kept where the open region lies on
  its inner side (so a block's face on the floor, and the floor under it, are not boundaries).
- Every solid cell within `wall_layers` cells (largest coordinate difference) of the boundary is a
  solid particle: WALL if it is within dx of the boundary, DUMMY behind. Its normal points into the
  fluid from the nearest boundary piece; where several are nearest (a corner) it is the normalised sum
  of theirs, so a concave corner's particles get the diagonal.
- With a wave maker the solid particles left of the tank's start above the floor there are the piston
  (body PADDLE); with an absorbing end wall the wall right of the tank's end is body ABSORBER, with
  normal -x, and the floor runs on under the room it may move into.
"""
from __future__ import annotations

import math

import numpy as np

from .errors import SceneError
from .jit import njit
from .kernels import SUPPORT_RADIUS, kernel_id, kernel_value
from .particles import ABSORBER, DUMMY, FLUID, PADDLE, WALL, Particles
from .scene import Region, Scene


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
    lattice = _Lattice(scene)
    fx, fz = lattice.water()
    bx, bz, bkind, bnx, bnz, bbody = lattice.solids()
    n_fluid = fx.size
    n = n_fluid + bx.size
    p = Particles.empty(n)
    p.x[:] = np.concatenate([fx, bx])
    p.z[:] = np.concatenate([fz, bz])
    p.rho[:] = scene.physics.rho0
    p.mass[:] = lattice_mass(scene)
    p.kind[:] = np.concatenate([np.full(n_fluid, FLUID, np.int8), bkind])
    p.gid[:] = np.arange(n)
    p.normal_x[n_fluid:] = bnx
    p.normal_z[n_fluid:] = bnz
    p.body[n_fluid:] = bbody
    p.zone[:] = -1
    p.zone[:n_fluid] = regions_containing(scene.porous.zones, fx, fz)
    return p


def open_region(scene: Scene):
    """is_open(x, z): which points lie in the scene's open region (the tank less its solids)."""
    return _Lattice(scene).open


def still_water(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """Cell centres of the water below the scene's water level (none without one)."""
    if scene.water_level is None:
        return np.zeros(0), np.zeros(0)
    return _Lattice(scene).below_level()


def _whole(value: float, dx: float, key: str, origin: float = 0.0) -> int:
    """value - origin as a whole number of dx, or a SceneError naming the key."""
    steps = (value - origin) / dx
    if abs(steps - round(steps)) > 1e-6 * max(1.0, abs(steps)):
        raise SceneError(f"{key}: {value} is not a whole number of dx ({dx}) from {origin}")
    return int(round(steps))


class _Lattice:
    """The cell-centred lattice of a scene and what lies where on it."""

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        self.dx = dx = scene.dx
        tank = scene.tank
        self.layers = wall_layers(scene)
        self.nx = _whole(tank.x_max, dx, "tank.length", tank.x_min)
        for k, piece in enumerate(tank.floor_pieces[:-1]):
            _whole(piece.x_max, dx, f"tank.floor[{k}].x_max", tank.x_min)
        self.floor_j = {k: _whole(piece.z, dx, f"tank.floor[{k}].z") for k, piece in enumerate(tank.floor_pieces)}
        if tank.lid:
            self.top_j = _whole(tank.height, dx, "tank.height (a lid needs it)")
        else:
            self.top_j = int(math.ceil(tank.height / dx - 1e-9))
        self.extra = int(math.ceil(scene.absorber.room / dx)) if scene.absorber is not None else 0

    # -- the open region -------------------------------------------------------------
    def x_of(self, i):
        return self.scene.tank.x_min + (np.asarray(i) + 0.5) * self.dx

    def z_of(self, j):
        return (np.asarray(j) + 0.5) * self.dx

    def in_blocks(self, x: np.ndarray, z: np.ndarray) -> np.ndarray:
        inside = np.zeros(x.shape, bool)
        for block in self.scene.blocks:
            inside |= block.contains(x, z)
        return inside

    def open(self, x: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Points of the open region (where water may be)."""
        tank = self.scene.tank
        inside = z > tank.floor_at(np.clip(x, tank.x_min, tank.x_max))
        if not tank.periodic:
            inside &= (x > tank.x_min) & (x < tank.x_max)
        if tank.lid:
            inside &= z < tank.height
        return inside & ~self.in_blocks(x, z)

    def water(self) -> tuple[np.ndarray, np.ndarray]:
        """Cell centres of the water: the open cells below the water level, then each fluid rectangle's
        cells (on its own lattice from its corner) that are open."""
        scene, dx, tank = self.scene, self.dx, self.scene.tank
        xs, zs = [], []
        if scene.water_level is not None:
            x, z = self.below_level()
            xs.append(x)
            zs.append(z)
        for block in scene.fluid:
            nx = max(int(round((block.x_max - block.x_min) / dx)), 1)
            nz = max(int(round((block.z_max - block.z_min) / dx)), 1)
            gx, gz = np.meshgrid(block.x_min + (np.arange(nx) + 0.5) * dx, block.z_min + (np.arange(nz) + 0.5) * dx)
            x, z = gx.ravel(), gz.ravel()
            keep = self.open(x, z)
            xs.append(x[keep])
            zs.append(z[keep])
        fx, fz = np.concatenate(xs), np.concatenate(zs)
        cells = np.stack([np.floor((fx - tank.x_min) / dx), np.floor(fz / dx)], axis=1)
        if np.unique(cells, axis=0).shape[0] != cells.shape[0]:
            raise SceneError("fluid: fluid blocks overlap (each other or the water below water_level)")
        if fx.size == 0:
            raise SceneError("fluid: the scene's water has no particle outside the solids")
        return fx, fz

    def below_level(self) -> tuple[np.ndarray, np.ndarray]:
        """The open cells below the water level."""
        tank, dx = self.scene.tank, self.dx
        i, j = np.meshgrid(np.arange(self.nx), np.arange(int(math.floor(tank.bottom / dx)), self.top_j))
        x, z = self.x_of(i.ravel()), self.z_of(j.ravel())
        keep = (z < self.scene.water_level) & self.open(x, z)
        return x[keep], z[keep]

    # -- the solid boundary ------------------------------------------------------------
    def boundary(self) -> tuple[np.ndarray, np.ndarray]:
        """(segments (k, 4) as x0 z0 x1 z1, unit normals (k, 2) into the open region) of the boundary
        pieces, each at most dx/2 long, kept where the open region lies on the normal's side."""
        tank, dx = self.scene.tank, self.dx
        top = self.z_of(self.top_j) if not tank.lid else tank.height
        edges = []  # (x0, z0, x1, z1, nx, nz)
        pieces = tank.floor_pieces
        start = tank.x_min
        for k, piece in enumerate(pieces):
            edges.append((start, piece.z, piece.x_max, piece.z, 0.0, 1.0))
            if k + 1 < len(pieces):  # the step to the next piece faces the lower side
                nxt = pieces[k + 1].z
                edges.append((piece.x_max, min(piece.z, nxt), piece.x_max, max(piece.z, nxt),
                              1.0 if nxt < piece.z else -1.0, 0.0))
            start = piece.x_max
        if not tank.periodic:
            edges.append((tank.x_min, pieces[0].z, tank.x_min, top, 1.0, 0.0))
            edges.append((tank.x_max, pieces[-1].z, tank.x_max, top, -1.0, 0.0))
        if tank.lid:
            edges.append((tank.x_min, tank.height, tank.x_max, tank.height, 0.0, -1.0))
        for block in self.scene.blocks:
            v = block.vertices  # counter-clockwise: the outward normal is on the right of each edge
            for (x0, z0), (x1, z1) in zip(v, np.roll(v, -1, axis=0)):
                length = math.hypot(x1 - x0, z1 - z0)
                if length > 0:
                    edges.append((x0, z0, x1, z1, (z1 - z0) / length, -(x1 - x0) / length))
        segments, normals = [], []
        for x0, z0, x1, z1, nx, nz in edges:
            count = max(int(math.ceil(math.hypot(x1 - x0, z1 - z0) / (0.5 * dx) - 1e-9)), 1)
            t = np.linspace(0.0, 1.0, count + 1)
            sx, sz = x0 + (x1 - x0) * t, z0 + (z1 - z0) * t
            mx, mz = 0.5 * (sx[1:] + sx[:-1]), 0.5 * (sz[1:] + sz[:-1])
            keep = self.open(mx + 1e-3 * dx * nx, mz + 1e-3 * dx * nz)
            keep &= self._beside_tank(mx, mz)
            segments.append(np.stack([sx[:-1], sz[:-1], sx[1:], sz[1:]], axis=1)[keep])
            normals.append(np.tile([nx, nz], (int(keep.sum()), 1)))
        return np.concatenate(segments), np.concatenate(normals)

    def _beside_tank(self, x: np.ndarray, z: np.ndarray) -> np.ndarray:
        tank = self.scene.tank
        return (x >= tank.x_min - 1e-9) & (x <= tank.x_max + 1e-9)

    def solids(self):
        """Positions, kinds, unit normals into the fluid and bodies of the solid particles."""
        scene, tank, dx, layers = self.scene, self.scene.tank, self.dx, self.layers
        side = 0 if tank.periodic else layers
        bottom = int(math.floor(tank.bottom / dx)) - layers
        top = self.top_j + (layers if tank.lid else 0)
        i, j = np.meshgrid(np.arange(-side, self.nx + side + self.extra), np.arange(bottom, top))
        x, z = self.x_of(i.ravel()), self.z_of(j.ravel())
        absorber = np.zeros(x.shape, bool)
        if scene.absorber is not None:  # the end wall and the room behind it: the floor runs on under both
            beyond = x > tank.x_max
            floor_end = tank.floor_pieces[-1].z
            absorber = beyond & (x < tank.x_max + layers * dx) & (z > floor_end)
            keep_out = beyond & ~absorber & (z > floor_end)
            x, z, absorber = x[~keep_out], z[~keep_out], absorber[~keep_out]
        solid = ~self.open(x, z)
        x, z, absorber = x[solid], z[solid], absorber[solid]
        segments, normals = self.boundary()
        if scene.absorber is not None:  # the floor under the room, as a boundary of its own
            end, floor_end = tank.x_max, tank.floor_pieces[-1].z
            xs = np.arange(end, end + (self.extra + layers) * dx + 1e-9, 0.5 * dx)
            segments = np.concatenate([segments, np.stack([xs[:-1], np.full(xs.size - 1, floor_end), xs[1:],
                                                           np.full(xs.size - 1, floor_end)], axis=1)])
            normals = np.concatenate([normals, np.tile([0.0, 1.0], (xs.size - 1, 1))])
        reach, distance, nx, nz = nearest_boundary(x, z, segments, normals, 1e-6 * dx)
        near = reach < layers * dx - 1e-9 * dx
        x, z, absorber = x[near], z[near], absorber[near]
        distance, nx, nz = distance[near], nx[near], nz[near]
        kind = np.where(distance < dx * (1 - 1e-9), WALL, DUMMY).astype(np.int8)
        body = np.zeros(x.size, np.int8)
        if scene.wave_maker is not None:
            body[(x < tank.x_min) & (z > float(tank.floor_at(tank.x_min)))] = PADDLE
        if scene.absorber is not None:
            body[absorber] = ABSORBER
            nx[absorber], nz[absorber] = -1.0, 0.0
            kind[absorber] = np.where(x[absorber] < tank.x_max + dx, WALL, DUMMY)
        return x, z, kind, nx, nz, body


@njit(cache=True)
def nearest_boundary(x, z, segments, normals, tol):
    """For each point: (largest coordinate difference and distance to the nearest boundary point, unit
    normal nx, nz). Pieces within `tol` of the nearest distance all count: their normals are summed."""
    n = x.shape[0]
    reach = np.empty(n)
    distance = np.empty(n)
    out_x = np.zeros(n)
    out_z = np.zeros(n)
    for a in range(n):
        best = np.inf
        best_reach = np.inf
        for s in range(segments.shape[0]):
            x0, z0 = segments[s, 0], segments[s, 1]
            ex, ez = segments[s, 2] - x0, segments[s, 3] - z0
            t = min(max(((x[a] - x0) * ex + (z[a] - z0) * ez) / (ex * ex + ez * ez), 0.0), 1.0)
            qx, qz = x0 + t * ex - x[a], z0 + t * ez - z[a]
            d = math.sqrt(qx * qx + qz * qz)
            if d < best - tol:
                best = d
                best_reach = max(abs(qx), abs(qz))
                out_x[a] = normals[s, 0]
                out_z[a] = normals[s, 1]
            elif d <= best + tol:
                out_x[a] += normals[s, 0]
                out_z[a] += normals[s, 1]
        reach[a] = best_reach
        distance[a] = best
        norm = math.sqrt(out_x[a] ** 2 + out_z[a] ** 2)  # adjacent pieces of one face count twice
        if norm > 0.0:
            out_x[a] /= norm
            out_z[a] /= norm
    return reach, distance, out_x, out_z


def regions_containing(regions: tuple[Region, ...], x: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Index (0, 1, ...) of the region each point lies in, -1 outside all (the first one where they overlap)."""
    index = np.full(np.asarray(x).shape, -1, np.int64)
    for k, region in reversed(list(enumerate(regions))):
        index[region.contains(x, z)] = k
    return index
