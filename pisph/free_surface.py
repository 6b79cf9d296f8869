"""Free-surface detection (METHOD section 4, paper section 5.1).

A fluid particle whose summation density falls below `ratio * rho0` is a
surface particle and gets P = 0 as a Dirichlet row of the PPE.

`solver.free_surface_detection = "density_or_umbrella"` also flags a fluid particle
with no neighbour in the umbrella-shaped region over it, along the outward normal
(Marrone et al. 2010, Comput. Phys. Commun. 181: the scan region of their second
step). The density test depends on the arrangement: under the crest of a large
wave the particles are squeezed horizontally and stretched vertically (A/d = 0.45:
by 1/1.45 and 1.45), the top row's close neighbours fill its kernel sum, and it
reads 0.97-1.02 rho0 with nothing above it (`solitary_flat`, docs/validation.md): the crest
then has no P = 0 row and stands too high and too narrow. The scan region sees
only where the neighbours are, not how many.

Wall and dummy particles are never surface particles: their pressure follows the
fluid through the wall condition (`wall_pressure.py`). A droplet whose
particles reach no surface particle (it sits against walls, which fill its
density) is spray and gets P = 0 too (`unanchored_clusters`).
"""
from __future__ import annotations

import math

import numpy as np

from .jit import njit
from .kernels import SUPPORT_RADIUS, kernel_value
from .operators import symmetric_eigenvalues
from .particles import FLUID

# Marrone et al. (2010)'s bound on the first-moment eigenvalue for a particle near the surface: a lattice's
# top row reads 0.50, its second row 0.90 (h = 1.3 dx); the bunched top row of a large crest 0.40 (tests).
UMBRELLA_EIGENVALUE = 0.75
# At most this, a support by a wall is cut to a filament one particle thick (a lattice's top row reads 0.50; a
# column of particles along a wall 0.11-0.32): a surface particle whatever its density (`open_umbrella`).
FILM_EIGENVALUE = 0.3


def detect_free_surface(rho: np.ndarray, kind: np.ndarray, rho0: float, ratio: float) -> np.ndarray:
    return (kind == FLUID) & (rho < ratio * rho0)


def open_umbrella(offsets, indices, x, z, mass, rho0, kind, h, kernel, n_out):
    """Fluid particles a < n_out whose support is truncated and that have no neighbour (of any kind)
    in the scan region over them (Marrone et al. 2010).

    Truncated: the smallest eigenvalue of M = -sum_b V_b r_ab r_ab^T W'(r)/r (the first-moment matrix
    of the corrected gradient, the identity for a full support whatever the arrangement) is at most
    UMBRELLA_EIGENVALUE; only those particles are scanned. Particles with a wall or dummy particle in
    their support are left to the density test: scanned, the surface next to a stopped piston
    flickered and its noise grew until tests/test_flume.py's 8 m flume lost a particle through the
    piston (docs/validation.md#solitary_flat). n = -grad C / |grad C|, C = sum_b V_b W_ab,
    is the outward normal, T = r_a + h n. A neighbour b is in the region if |r_ab| >= sqrt(2) h and
    |r_b - T| < h, or |r_ab| < sqrt(2) h and |tau . (r_b - T)| + |n . (r_b - T)| < h (tau normal
    to n): a cone of 90 degrees over a, reaching 2 h (the kernel support).

    A particle by a wall whose smallest eigenvalue is at most FILM_EIGENVALUE is flagged outright: a filament
    along a wall, its particles bunched along it, reads more than 0.95 rho0 (the wall's dummies and its own
    neighbours fill the kernel sum), and its PPE rows, left to the density test, blew the 40-across dam break up
    (docs/validation.md#dam_break; tests/test_free_surface.py::test_a_filament_along_a_wall_is_a_surface_particle).
    Away from walls the scan decides (a large crest's top row reads 0.2-0.3 there and is flagged by it).

    Simpler than the paper in two ways: the normal is not renormalised (Marrone's -B grad C), and
    V_b = m_b / rho0."""
    from .predicted_pass import predicted_pass  # which makes the umbrella's sums in the step's density pass

    still = np.zeros(x.shape[0])
    return predicted_pass(offsets, indices, x, z, still, still, mass, rho0, kind, h, kernel, n_out, 0.0, True,
                          False)[2]


@njit(cache=True, inline="always")
def umbrella_open(a, offsets, indices, x, z, h, gx, gz, mxx, mxz, mzz, by_a_solid):
    """`open_umbrella`'s verdict on fluid particle a from its sums over the pairs: grad C = (gx, gz) and
    M = [[mxx, mxz], [mxz, mzz]] (both with V_b = m_b / rho0), and whether a solid is in its support; the scan of
    the region over it when its support is truncated (`predicted_pass` makes the sums in its own pass)."""
    smallest = symmetric_eigenvalues(mxx, mxz, mzz)[1]
    if by_a_solid and smallest <= FILM_EIGENVALUE:
        return True  # a filament along a wall
    if by_a_solid or smallest > UMBRELLA_EIGENVALUE:
        return False
    norm = math.sqrt(gx * gx + gz * gz)
    if norm == 0.0:
        return True  # no neighbour in reach: nothing over it either
    nx = -gx / norm
    nz = -gz / norm
    tx = x[a] + h * nx
    tz = z[a] + h * nz
    reach = math.sqrt(2.0) * h
    for k in range(offsets[a], offsets[a + 1]):
        b = indices[k]
        if b == a:
            continue
        rx = x[b] - x[a]
        rz = z[b] - z[a]
        qx = x[b] - tx
        qz = z[b] - tz
        if rx * rx + rz * rz >= reach * reach:
            covered = qx * qx + qz * qz < h * h
        else:
            covered = abs(-nz * qx + nx * qz) + abs(nx * qx + nz * qz) < h
        if covered:
            return False
    return True


@njit(cache=True)
def unanchored_clusters(offsets, indices, x, z, kind, surface, radius, n_owned):
    """Owned fluid particles whose cluster holds neither a surface particle nor a halo particle.

    A cluster is a set of fluid particles linked by pairs closer than `radius` (the kernel support).
    A PPE block of such a cluster sees only walls, whose pressure follows the fluid's (Neumann all
    round): it is singular up to the small gravity and impact terms, and its pressure can take any
    size (a 4-particle droplet in the 40-across dam break got 5e18 Pa; docs/validation.md). Such droplets
    are spray: P = 0. Clusters that reach the halo are assumed anchored (the rest of them lies on another rank).

    A breadth-first search from the anchors (fluid surface particles, fluid halo particles) over the links to owned
    fluid particles: each reached particle's pairs are read once (the list is symmetric and holds the halo's
    pairs too), and what is not reached is spray."""
    n = x.shape[0]
    reached = np.zeros(n, np.bool_)
    queue = np.empty(n, np.int64)
    tail = 0
    for a in range(n):
        if kind[a] == FLUID and (surface[a] or a >= n_owned):
            reached[a] = True
            queue[tail] = a
            tail += 1
    r2 = radius * radius
    head = 0
    while head < tail:
        a = queue[head]
        head += 1
        xa = x[a]
        za = z[a]
        for k in range(offsets[a], offsets[a + 1]):
            b = indices[k]
            if b >= n_owned or reached[b] or kind[b] != FLUID:
                continue
            if (xa - x[b]) ** 2 + (za - z[b]) ** 2 >= r2:
                continue
            reached[b] = True
            queue[tail] = b
            tail += 1
    out = np.zeros(n_owned, np.bool_)
    for a in range(n_owned):
        out[a] = kind[a] == FLUID and not reached[a]
    return out


@njit(cache=True)
def unsupported(offsets, indices, x, z, kind, surface, radius, n_out):
    """Fluid particles a < n_out with no fluid neighbour of unknown pressure (not a surface particle) within
    `radius`: a film on a wall, or a droplet.

    Such a particle that is not a surface particle already (walls fill its density, and the umbrella scan leaves
    particles by a wall to the density test) becomes one (`Projection.advance`): its PPE row sees only P = 0
    neighbours and walls whose pressure follows its own, and in a dam break such rows pushed particles of a film
    up a wall at 50-100 g. A surface particle of this kind is in free fall, P = 0 throughout, and the wall
    condition does not continue a hydrostatic gradient from it (`wall_pressure.wall_weights`)."""
    out = np.zeros(n_out, np.bool_)
    for a in range(n_out):
        if kind[a] != FLUID:
            continue
        supported = False
        for k in range(offsets[a], offsets[a + 1]):
            b = indices[k]
            if b == a or kind[b] != FLUID or surface[b]:
                continue
            if (x[a] - x[b]) ** 2 + (z[a] - z[b]) ** 2 < radius * radius:
                supported = True
                break
        out[a] = not supported
    return out


def truncated_lattice_density(h: float, dx: float, kernel: int) -> np.ndarray:
    """The summation density of a square lattice of spacing dx cut by a free surface, over that of the whole
    lattice: entry k for a particle k rows below the top row (entry 0 the top row), up to the first row the cut
    leaves whole (entry 1.0)."""
    reach = int(math.ceil(SUPPORT_RADIUS * h / dx))
    i, j = np.meshgrid(np.arange(-reach, reach + 1), np.arange(-reach, reach + 1), indexing="ij")
    w = np.array([kernel_value(dx * math.hypot(a, b), h, kernel) for a, b in zip(i.ravel(), j.ravel())])
    w = w.reshape(i.shape)
    whole = w.sum()
    return np.array([w[:, :reach + 1 + k].sum() / whole for k in range(reach + 1)])


@njit(cache=True)
def skin_density(offsets, indices, x, z, kind, surface, table, dx, n_out):
    """rho_ref / rho0 of the fluid particles a < n_out: the truncated lattice's density (`truncated_lattice_density`)
    at the particle's distance from the nearest surface particle (itself: 0), linear between the lattice's rows; 1
    with no surface particle in the list."""
    out = np.ones(n_out)
    last = table.shape[0] - 1
    for a in range(n_out):
        if kind[a] != FLUID:
            continue
        nearest = 0.0 if surface[a] else math.inf
        for k in range(offsets[a], offsets[a + 1]):
            b = indices[k]
            if surface[b]:
                nearest = min(nearest, (x[a] - x[b]) ** 2 + (z[a] - z[b]) ** 2)
        rows = math.sqrt(nearest) / dx
        if rows < last:
            below = int(rows)
            share = rows - below
            out[a] = (1.0 - share) * table[below] + share * table[below + 1]
    return out
