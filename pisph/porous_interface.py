"""The porous interface treatment (METHOD section 4, the paper's section 5.5).

The interface is the part of the porous zones' edges with open water on its other side (clear water, or
another zone's material): a zone's face on the floor or against a wall is none. The band is every fluid
particle within 2 dx of it, on either side (4 dx in all). After the PPE, the pressure of each band particle
is replaced by the Shepard average of the pressures over its band neighbours, itself included,

    P_a <- sum_b P_b W_ab / sum_b W_ab   (b in the band),

and that pressure drives its correction. Surface particles keep P = 0 (they are the Dirichlet condition)
but lend their 0 to their neighbours' averages. `porous.interface_treatment = false` leaves the PPE's
pressure alone (the paper's control runs).
"""
from __future__ import annotations

import math

import numpy as np

from .jit import njit
from .kernels import kernel_value
from .particles import FLUID
from .scene import Scene

BAND_HALF_WIDTH = 2.0  # in dx, on each side of the interface line (METHOD section 4)


def interface_segments(scene: Scene, is_open) -> np.ndarray:
    """(k, 4) segments x0 z0 x1 z1 of the zones' edges that face open water outside the zone: each edge cut
    into pieces of dx/2, a piece kept where the point just beyond its midpoint (wrapped round a periodic
    tank) is open and not in the zone, then consecutive kept pieces joined."""
    tank, dx = scene.tank, scene.dx
    joined = []
    for zone in scene.porous.zones:
        v = zone.vertices  # counter-clockwise: the outward normal is on the right of each edge
        for (x0, z0), (x1, z1) in zip(v, np.roll(v, -1, axis=0)):
            length = math.hypot(x1 - x0, z1 - z0)
            if length == 0.0:
                continue
            nx, nz = (z1 - z0) / length, -(x1 - x0) / length
            count = max(int(math.ceil(length / (0.5 * dx) - 1e-9)), 1)
            t = np.linspace(0.0, 1.0, count + 1)
            mid = 0.5 * (t[1:] + t[:-1])
            px = x0 + (x1 - x0) * mid + 1e-3 * dx * nx
            pz = z0 + (z1 - z0) * mid + 1e-3 * dx * nz
            if tank.periodic:
                px = tank.x_min + np.mod(px - tank.x_min, tank.length)
            keep = is_open(px, pz) & ~zone.contains(px, pz)
            # runs of kept pieces: [start, end) in piece indices
            edges = np.flatnonzero(np.diff(np.concatenate([[0], keep.astype(np.int8), [0]])))
            for start, end in zip(edges[::2], edges[1::2]):
                joined.append((x0 + (x1 - x0) * t[start], z0 + (z1 - z0) * t[start],
                               x0 + (x1 - x0) * t[end], z0 + (z1 - z0) * t[end]))
    segments = np.array(joined, dtype=np.float64).reshape(-1, 4)
    if tank.periodic and segments.size:  # the halo holds images one period away
        shifted = [segments + np.array([s, 0.0, s, 0.0]) for s in (-tank.length, tank.length)]
        segments = np.concatenate([segments] + shifted)
    return segments


@njit(cache=True)
def in_band(x, z, kind, segments, distance):
    """Fluid particles closer than `distance` to any segment."""
    n = x.shape[0]
    out = np.zeros(n, np.bool_)
    limit = distance * distance
    for a in range(n):
        if kind[a] != FLUID:
            continue
        for s in range(segments.shape[0]):
            x0, z0 = segments[s, 0], segments[s, 1]
            ex, ez = segments[s, 2] - x0, segments[s, 3] - z0
            t = min(max(((x[a] - x0) * ex + (z[a] - z0) * ez) / (ex * ex + ez * ez), 0.0), 1.0)
            qx, qz = x0 + t * ex - x[a], z0 + t * ez - z[a]
            if qx * qx + qz * qz < limit:
                out[a] = True
                break
    return out


@njit(cache=True)
def shepard_pressure(offsets, indices, x, z, pressure, gx, gz, band, surface, h, kernel, n_out):
    """The band's pressures averaged over their band neighbours (self included), each neighbour's pressure
    carried to a's position by a's gradient (gx, gz): P_a <- sum_b W_ab (P_b + G_a . r_ab) / sum_b W_ab.
    For owned particles; others, and surface particles, keep theirs. G = 0 is the plain Shepard average."""
    out = pressure[:n_out].copy()
    w0 = kernel_value(0.0, h, kernel)
    for a in range(n_out):
        if not band[a] or surface[a]:
            continue
        num = w0 * pressure[a]
        den = w0
        for k in range(offsets[a], offsets[a + 1]):
            b = indices[k]
            if not band[b]:
                continue
            rx = x[a] - x[b]
            rz = z[a] - z[b]
            w = kernel_value(math.sqrt(rx * rx + rz * rz), h, kernel)
            num += w * (pressure[b] + gx[a] * rx + gz[a] * rz)
            den += w
        out[a] = num / den
    return out


class InterfaceTreatment:
    """The band and its pressure average for one scene (only when it has zones and the treatment is on)."""

    def __init__(self, scene: Scene, is_open) -> None:
        self.segments = interface_segments(scene, is_open)
        self.width = BAND_HALF_WIDTH * scene.dx

    def band(self, x: np.ndarray, z: np.ndarray, kind: np.ndarray) -> np.ndarray:
        if self.segments.shape[0] == 0:
            return np.zeros(x.shape[0], np.bool_)
        return in_band(x, z, kind, self.segments, self.width)

    def smooth(self, nl, x, z, pressure, gx, gz, band, surface, h, kernel, n) -> np.ndarray:
        """The owned particles' pressures with the band's averaged."""
        return shepard_pressure(nl.offsets, nl.indices, x, z, pressure, gx, gz, band, surface, h, kernel, n)
