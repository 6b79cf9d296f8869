"""Particle storage: one numpy array per field, owned particles first.

Every field a particle carries is declared in `FIELDS`; migration, halo
exchange, output and restart iterate over that table, so a new per-particle
quantity (a porous-zone id, a material property) is one line here.
"""
from __future__ import annotations

import numpy as np

FLUID = 0
WALL = 1  # the wall layer next to the fluid
DUMMY = 2  # layers behind the wall that fill the kernel support
KIND_NAMES = {FLUID: "fluid", WALL: "wall", DUMMY: "dummy"}
FIXED = 0  # body of fluid particles and of walls that do not move
PADDLE = 1  # body of the wave maker's wall and dummy particles
ABSORBER = 2  # body of the absorbing end wall's particles

# name -> (dtype, meaning)
FIELDS: dict[str, tuple[type, str]] = {
    "x": (np.float64, "position x [m]"),
    "z": (np.float64, "position z [m]"),
    "u": (np.float64, "velocity x [m/s]"),
    "w": (np.float64, "velocity z [m/s]"),
    "p": (np.float64, "pressure [Pa]"),
    "rho": (np.float64, "summation density [kg/m^3]"),
    "mass": (np.float64, "mass [kg/m] (2-D)"),
    "kind": (np.int8, "FLUID, WALL or DUMMY"),
    "gid": (np.int64, "global particle id"),
    "normal_x": (np.float64, "for WALL and DUMMY: unit wall normal into the fluid, x; else 0"),
    "normal_z": (np.float64, "for WALL and DUMMY: unit wall normal into the fluid, z; else 0"),
    "free_surface": (np.bool_, "free-surface flag of the last step"),
    "body": (np.int8, "FIXED, or PADDLE / ABSORBER for the solid particles of the wave maker / absorbing wall"),
    "q": (np.float64, "pressure of the last density correction [Pa], the next one's initial guess"),
    "zone": (np.int16, "index of the porous zone a fluid particle is in (scene.porous.zones), -1 in clear water"),
}


class Particles:
    """A set of particles, each field a 1-D array of equal length."""

    def __init__(self, **arrays: np.ndarray) -> None:
        missing = set(FIELDS) - set(arrays)
        unknown = set(arrays) - set(FIELDS)
        if missing or unknown:
            raise ValueError(f"particle fields: missing {sorted(missing)}, unknown {sorted(unknown)}")
        sizes = {len(a) for a in arrays.values()}
        if len(sizes) > 1:
            raise ValueError(f"particle fields have different lengths {sorted(sizes)}")
        for name, (dtype, _) in FIELDS.items():
            setattr(self, name, np.ascontiguousarray(arrays[name], dtype=dtype))

    @classmethod
    def empty(cls, n: int = 0) -> "Particles":
        return cls(**{name: np.zeros(n, dtype) for name, (dtype, _) in FIELDS.items()})

    def __len__(self) -> int:
        return self.x.shape[0]

    def arrays(self) -> dict[str, np.ndarray]:
        return {name: getattr(self, name) for name in FIELDS}

    def take(self, index: np.ndarray) -> "Particles":
        """The particles at `index`: copies for an index or boolean array, views for a slice."""
        return Particles(**{name: a[index] for name, a in self.arrays().items()})

    @classmethod
    def concatenate(cls, parts: list["Particles"]) -> "Particles":
        return cls(**{name: np.concatenate([getattr(p, name) for p in parts]) for name in FIELDS})


def spatial_order(x: np.ndarray, z: np.ndarray, cell: float) -> np.ndarray:
    """A permutation that puts particles in column-major cell order (cells of size `cell`), so that
    neighbours sit close in memory and the PPE matrix has a narrow band."""
    i = np.floor((x - x.min()) / cell).astype(np.int64)
    j = np.floor((z - z.min()) / cell).astype(np.int64)
    return np.lexsort((j, i))
