"""Shared helpers: small scenes and lattices for the tests."""
from __future__ import annotations

import numpy as np
import pytest

from pisph.ppe_assembly import assemble_ppe_blocks
from pisph.scene import FluidBlock, Scene, Tank
from pisph.schemes import scheme_variant  # noqa: F401 - the tests import it from here


# The default scheme with the paper's PPE pair, the density-invariant source (Eq. 10) with the Laplacian of
# Eq. (20) and the density surface test, no noise filter: what solitary_flat ran before it took the
# divergence-free pair.
DENSITY_INVARIANT = scheme_variant("pisph", ppe_source="density_invariant", laplacian="standard",
                                   surface_detection="density", density_relaxation=1.0, correction_rtol=None,
                                   correction_max_it=None, skin_correction=None, noise_filter=None)


def lattice(n: int, dx: float, jitter: float = 0.0, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Points of an n x n lattice of spacing dx, cell-centred, optionally jittered by jitter*dx."""
    i, j = np.meshgrid(np.arange(n), np.arange(n))
    x = (i.ravel() + 0.5) * dx
    z = (j.ravel() + 0.5) * dx
    if jitter:
        rng = np.random.default_rng(seed)
        x = x + rng.uniform(-jitter, jitter, x.size) * dx
        z = z + rng.uniform(-jitter, jitter, z.size) * dx
    return x, z


def ppe_rows(*args, moment_floor: float = -1.0, surface_depth: float = 0.0, gradient_floor: float = 0.4,
             outward=None):
    """(indptr, columns, values, rhs): the PPE rows of `assemble_ppe_blocks` (args: its arguments up to the kernel;
    outward: the surface rows' (x, z) directions, none given by default) when one rank holds every unknown
    (first_row 0), so the diagonal block is the whole matrix with global columns."""
    n = args[2].size
    outward = (np.zeros(n), np.zeros(n)) if outward is None else outward
    diagonal, off, rhs, *_ = assemble_ppe_blocks(*args, moment_floor, surface_depth, gradient_floor, *outward, 0,
                                                 np.zeros(0, np.int64))
    assert off[1].size == 0
    return (*diagonal, rhs)


def csr_matvec(indptr: np.ndarray, cols: np.ndarray, vals: np.ndarray, vector: np.ndarray) -> np.ndarray:
    """y = A x for a CSR matrix given as arrays (rows with no entries give 0)."""
    products = vals * vector[cols]
    out = np.zeros(indptr.size - 1)
    nonempty = np.diff(indptr) > 0
    out[nonempty] = np.add.reduceat(products, indptr[:-1][nonempty])
    return out


@pytest.fixture
def tank_scene():
    def make(**overrides) -> Scene:
        base = dict(name="tank", dx=0.02, t_end=0.1, tank=Tank(1.0, 0.6), fluid=(FluidBlock(0.0, 1.0, 0.0, 0.5),))
        base.update(overrides)
        return Scene(**base)
    return make
