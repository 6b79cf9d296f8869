"""Porous zones of a scene and their material (METHOD section 1).

A zone is a region (rectangle or polygon) of porous material through which the water flows; inside it the
momentum equation carries the Darcy-Forchheimer drag of Eq. (4),

    a u = (nu n_w / K_p) u + (C_f n_w^2 / sqrt(K_p)) |u| u,

u the discharge velocity. The material is given by its porosity n_w and either the stone size d50 (K_p and
C_f then from Huang et al.'s fits, Eq. 5-6) or K_p and C_f themselves. How the step applies the drag is
`porous_drag.py`; the pressure treatment at the zone's edge is `porous_interface.py`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import SceneError
from .regions import Region

D50_REFERENCE = 0.01  # m, the stone size of Eq. (5)'s fit
# Largest 1 + dt nu n_w / K_p (the drop of the PPE's coefficient across a zone's edge) at which still water
# beside a porous block stays at rest: 8 held (4 mm/s at most), 13 drifted, 15-24 blew up, for K_p from
# 1e-10 to 1e-5 m^2 and n_w from 0.2 to 0.95 (docs/validation.md#porous). The ratio falls with dt.
MAX_DRAG_RATIO = 8.0


def permeability_from_d50(d50: float, porosity: float) -> float:
    """K_p = 1.643e-7 (d50 / 0.01 m)^1.57 n_w^3 / (1 - n_w)^2 [m^2] (Eq. 5)."""
    return 1.643e-7 * (d50 / D50_REFERENCE) ** 1.57 * porosity ** 3 / (1.0 - porosity) ** 2


def forchheimer_from_d50(d50: float, porosity: float) -> float:
    """C_f = 100 [d50 sqrt(n_w / K_p)]^-1.5 (Eq. 6), K_p from Eq. (5)."""
    return 100.0 * (d50 * math.sqrt(porosity / permeability_from_d50(d50, porosity))) ** -1.5


def _positive(value, key: str) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise SceneError(f"{key}: must be a positive number, got {value!r}")


@dataclass(frozen=True)
class PorousZone(Region):
    """A zone of porous material: its region, its porosity and either d50 or (permeability, forchheimer)."""

    porosity: float | None = None  # n_w, the void fraction, in (0, 1)
    d50: float | None = None  # median stone size [m]
    permeability: float | None = None  # K_p [m^2]
    forchheimer: float | None = None  # C_f [-]

    def __post_init__(self) -> None:
        super().__post_init__()
        what = f"porous zone {self.name}" if self.name else "porous zone"
        n = self.porosity
        if n is None or not (math.isfinite(n) and 0.0 < n < 1.0):
            raise SceneError(f"{what}: porosity must be in (0, 1), got {n!r}")
        given = (self.permeability is not None, self.forchheimer is not None)
        if self.d50 is not None:
            if any(given):
                raise SceneError(f"{what}: give d50, or permeability and forchheimer, not both")
            _positive(self.d50, f"{what}: d50")
        elif all(given):
            _positive(self.permeability, f"{what}: permeability")
            _positive(self.forchheimer, f"{what}: forchheimer")
        else:
            raise SceneError(f"{what}: needs d50, or both permeability and forchheimer")

    @property
    def K_p(self) -> float:
        """Permeability [m^2]."""
        return self.permeability if self.d50 is None else permeability_from_d50(self.d50, self.porosity)

    @property
    def C_f(self) -> float:
        """Forchheimer (turbulent) drag coefficient [-]."""
        return self.forchheimer if self.d50 is None else forchheimer_from_d50(self.d50, self.porosity)

    def linear_drag(self, nu: float) -> float:
        """nu n_w / K_p [1/s], the Darcy (laminar) part of a."""
        return nu * self.porosity / self.K_p

    @property
    def quadratic_drag(self) -> float:
        """C_f n_w^2 / sqrt(K_p) [1/m], the Forchheimer part of a per unit speed."""
        return self.C_f * self.porosity ** 2 / math.sqrt(self.K_p)


@dataclass(frozen=True)
class Porous:
    """The scene's porous zones; `interface_treatment = false` turns off the interface pressure treatment
    (METHOD section 4; the paper's control runs)."""

    zones: tuple[PorousZone, ...] = ()
    interface_treatment: bool = True

    def __bool__(self) -> bool:
        return bool(self.zones)

    def check_stiffness(self, dt_bound: float, nu: float) -> None:
        """Refuse a material whose drag the step cannot carry at the largest dt the run may take."""
        for k, zone in enumerate(self.zones):
            ratio = 1.0 + dt_bound * zone.linear_drag(nu)
            if ratio > MAX_DRAG_RATIO:
                need = (MAX_DRAG_RATIO - 1.0) / zone.linear_drag(nu)
                raise SceneError(f"porous.zones[{k}]: K_p = {zone.K_p:.3g} m^2 with porosity {zone.porosity} makes "
                                 f"1 + dt nu n/K_p = {ratio:.3g} at the run's largest step dt = {dt_bound:.3g} s, "
                                 f"above the {MAX_DRAG_RATIO:g} the interface holds; set dt_max <= {need:.3g} s")

    def check_overlaps(self, spacing: float) -> None:
        """Refuse zones that share area, sampled at cell centres of `spacing` (a particle can be in one
        zone only). Zones that only touch along an edge are allowed."""
        for i, a in enumerate(self.zones):
            for j in range(i + 1, len(self.zones)):
                b = self.zones[j]
                ax0, ax1, az0, az1 = a.bounds()
                bx0, bx1, bz0, bz1 = b.bounds()
                x0, x1, z0, z1 = max(ax0, bx0), min(ax1, bx1), max(az0, bz0), min(az1, bz1)
                if x1 <= x0 or z1 <= z0:
                    continue
                # an irrational offset keeps sample points off the edges a lattice would put them on
                xs = np.arange(x0 + 0.3819 * spacing, x1, spacing)
                zs = np.arange(z0 + 0.3819 * spacing, z1, spacing)
                gx, gz = np.meshgrid(xs, zs)
                gx, gz = gx.ravel(), gz.ravel()
                if np.any(a.contains(gx, gz) & b.contains(gx, gz)):
                    raise SceneError(f"porous.zones[{j}]: overlaps porous.zones[{i}] (a particle lies in one zone only)")
