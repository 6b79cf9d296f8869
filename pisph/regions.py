"""Regions of a scene: rectangles and polygons (solid blocks, porous zones)."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import SceneError
from .jit import njit


@dataclass(frozen=True)
class Region:
    """A rectangle (x_min, x_max, z_min, z_max) or a polygon (`points`, [[x, z], ...], either orientation)."""

    x_min: float | None = None
    x_max: float | None = None
    z_min: float | None = None
    z_max: float | None = None
    points: tuple[tuple[float, ...], ...] = ()
    name: str = ""

    def __post_init__(self) -> None:
        box = (self.x_min, self.x_max, self.z_min, self.z_max)
        what = f"region {self.name}" if self.name else "region"
        if self.points:
            if any(v is not None for v in box):
                raise SceneError(f"{what}: give either x_min/x_max/z_min/z_max or points, not both")
            if len(self.points) < 3 or any(len(p) != 2 or not all(math.isfinite(c) for c in p) for p in self.points):
                raise SceneError(f"{what}: points must be three or more [x, z] pairs of finite numbers")
            if abs(self.signed_area) <= 0.0:
                raise SceneError(f"{what}: the polygon has no area")
        else:
            if any(v is None or not math.isfinite(v) for v in box):
                raise SceneError(f"{what}: a rectangle needs finite x_min, x_max, z_min and z_max")
            if not (self.x_max > self.x_min and self.z_max > self.z_min):
                raise SceneError(f"{what}: x_max must exceed x_min and z_max z_min, got x[{self.x_min}, {self.x_max}] "
                                 f"z[{self.z_min}, {self.z_max}]")

    @property
    def vertices(self) -> np.ndarray:
        """(k, 2) corners, counter-clockwise."""
        if self.points:
            corners = np.array(self.points, dtype=float)
        else:
            corners = np.array([[self.x_min, self.z_min], [self.x_max, self.z_min], [self.x_max, self.z_max],
                                [self.x_min, self.z_max]])
        if _signed_area(corners) < 0:
            corners = corners[::-1].copy()
        return corners

    @property
    def signed_area(self) -> float:
        return _signed_area(np.array(self.points, dtype=float)) if self.points else \
            (self.x_max - self.x_min) * (self.z_max - self.z_min)

    def bounds(self) -> tuple[float, float, float, float]:
        v = self.vertices
        return float(v[:, 0].min()), float(v[:, 0].max()), float(v[:, 1].min()), float(v[:, 1].max())

    def contains(self, x: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Which points lie inside (even-odd rule; points exactly on an edge may fall either way)."""
        x, z = np.asarray(x, dtype=float), np.asarray(z, dtype=float)
        v = self.vertices
        inside = _even_odd(np.ascontiguousarray(v[:, 0]), np.ascontiguousarray(v[:, 1]), x.ravel(), z.ravel())
        return inside.reshape(x.shape)


@njit(cache=True, fastmath=False)
def _even_odd(vx, vz, x, z):
    """For each point, whether a ray to +x crosses the polygon (vx, vz) an odd number of times; an edge counts
    where it spans the point's z and meets that z right of the point."""
    inside = np.zeros(x.shape[0], np.bool_)
    k = vx.shape[0]
    for a in range(x.shape[0]):
        odd = False
        for e in range(k):
            x0, z0, x1, z1 = vx[e], vz[e], vx[(e + 1) % k], vz[(e + 1) % k]
            if (z0 > z[a]) != (z1 > z[a]) and x[a] < x0 + (z[a] - z0) * (x1 - x0) / (z1 - z0):
                odd = not odd
        inside[a] = odd
    return inside


def _signed_area(corners: np.ndarray) -> float:
    x, z = corners[:, 0], corners[:, 1]
    return 0.5 * float(np.sum(x * np.roll(z, -1) - np.roll(x, -1) * z))
