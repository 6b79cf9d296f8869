"""Cell-linked-list neighbour search (numba), built once per step.

The result is a compressed-sparse-row list: the neighbours of particle a are
`indices[offsets[a]:offsets[a+1]]`, every particle b != a with
|r_a - r_b| < radius, or, for a list with a per-particle skin s (`build_neighbour_list`),
|r_a - r_b| < core + s_a + s_b. One list is searched per step with a skin that covers the
step's displacements (`projection.Projection.skins`); `within` cuts it to
the pairs inside the kernel support at each set of positions the step
evaluates at, so that the particle loops do not pass over the skin's pairs.
A skin of each particle's own reach, not the fastest particle's, leaves a third fewer pairs in a wave
(docs/validation.md#the-cost-of-a-step); the cells, and so the order of the pairs, are those of `radius`.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .jit import njit


class NeighbourList(NamedTuple):
    offsets: np.ndarray  # int64, length n + 1
    indices: np.ndarray  # int32, neighbour indices, CSR order
    radius: float  # the cell size: no pair is farther apart
    skin: np.ndarray | None = None  # per-particle skin s (pairs closer than core + s_a + s_b), None: radius
    core: float = 0.0  # with `skin`


@njit(cache=True)
def _bin(x, z, radius):
    n = x.shape[0]
    xmin = x.min()
    zmin = z.min()
    nx = int((x.max() - xmin) / radius) + 1
    nz = int((z.max() - zmin) / radius) + 1
    cell = np.empty(n, dtype=np.int64)
    for a in range(n):
        i = int((x[a] - xmin) / radius)
        j = int((z[a] - zmin) / radius)
        cell[a] = i * nz + j
    counts = np.zeros(nx * nz + 1, dtype=np.int64)
    for a in range(n):
        counts[cell[a] + 1] += 1
    for c in range(nx * nz):
        counts[c + 1] += counts[c]
    order = np.empty(n, dtype=np.int64)
    fill = counts[:-1].copy()
    for a in range(n):
        c = cell[a]
        order[fill[c]] = a
        fill[c] += 1
    return cell, counts, order, nx, nz


@njit(cache=True, inline="always")
def _block(c, nx, nz):
    """The columns i0 <= i < i1 and rows j0 <= j < j1 of the 3 x 3 cells around cell c = i nz + j, cut at the
    grid's edges (scalars only: numba reference-counts array arguments)."""
    i = c // nz
    j = c - i * nz
    return max(i - 1, 0), min(i + 2, nx), max(j - 1, 0), min(j + 2, nz)


@njit(cache=True)
def _search(x, z, radius, core, skin):
    """One pass over the particles: the candidates of a are the three columns of cells around its own, each
    three cells high and contiguous in the binned order (cell = i nz + j), read from copies of x, z and the skin
    in that order; a pair is kept closer than core + s_a + s_b (<= radius); the list is written into a buffer
    sized for every candidate, then cut to length."""
    n = x.shape[0]
    cell, start, order, nx, nz = _bin(x, z, radius)
    xs = x[order]
    zs = z[order]
    ss = skin[order]
    bound = 0
    for a in range(n):
        i0, i1, j0, j1 = _block(cell[a], nx, nz)
        for i in range(i0, i1):
            bound += start[i * nz + j1] - start[i * nz + j0]
    buffer = np.empty(bound, dtype=np.int32)
    offsets = np.zeros(n + 1, dtype=np.int64)
    cursor = 0
    for a in range(n):
        i0, i1, j0, j1 = _block(cell[a], nx, nz)
        xa = x[a]
        za = z[a]
        reach = core + skin[a]
        for i in range(i0, i1):
            for k in range(start[i * nz + j0], start[i * nz + j1]):
                dx = xa - xs[k]
                dz = za - zs[k]
                b = order[k]
                limit = reach + ss[k]
                buffer[cursor] = b  # written always, kept if a neighbour: no branch to mispredict
                cursor += (dx * dx + dz * dz < limit * limit) & (b != a)
        offsets[a + 1] = cursor
    return offsets, buffer[:cursor].copy()


@njit(cache=True)
def _block_spread(x, z, radius, u, w):
    n = x.shape[0]
    cell, start, order, nx, nz = _bin(x, z, radius)
    cells = nx * nz
    low_u = np.full(cells, np.inf)
    high_u = np.full(cells, -np.inf)
    low_w = np.full(cells, np.inf)
    high_w = np.full(cells, -np.inf)
    for a in range(n):
        c = cell[a]
        low_u[c] = min(low_u[c], u[a])
        high_u[c] = max(high_u[c], u[a])
        low_w[c] = min(low_w[c], w[a])
        high_w[c] = max(high_w[c], w[a])
    spread = np.empty(cells)
    for c in range(cells):
        if start[c + 1] == start[c]:
            continue
        i0, i1, j0, j1 = _block(c, nx, nz)
        lu = lw = np.inf
        hu = hw = -np.inf
        for i in range(i0, i1):
            for j in range(j0, j1):
                d = i * nz + j
                lu = min(lu, low_u[d])
                hu = max(hu, high_u[d])
                lw = min(lw, low_w[d])
                hw = max(hw, high_w[d])
        spread[c] = (hu - lu) + (hw - lw)
    out = np.empty(n)
    for a in range(n):
        out[a] = spread[cell[a]]
    return out


def block_spread(x: np.ndarray, z: np.ndarray, radius: float, u: np.ndarray, w: np.ndarray) -> np.ndarray:
    """For each particle, (max - min) of u plus that of w over the particles in the 3 x 3 cells of size `radius`
    around its own: a bound on how far a neighbour's velocity, or a local average of it, is from its own."""
    if x.shape[0] == 0:
        return np.zeros(0)
    return _block_spread(x, z, float(radius), u, w)


def build_neighbour_list(x: np.ndarray, z: np.ndarray, radius: float, skin: np.ndarray | None = None,
                         core: float = 0.0) -> NeighbourList:
    """All pairs closer than `radius`, by a cell list of cell size `radius`; with a per-particle `skin`
    (core + 2 max(skin) <= radius), the pairs closer than core + s_a + s_b."""
    if radius <= 0.0:
        raise ValueError(f"neighbour radius must be positive, got {radius}")
    if skin is not None and x.shape[0] and core + 2.0 * float(skin.max()) > radius * (1.0 + 1e-12):
        raise ValueError(f"neighbour skin: core {core} plus twice the largest skin {float(skin.max())} exceeds "
                         f"the cell size {radius}")
    if x.shape[0] == 0:
        return NeighbourList(np.zeros(1, np.int64), np.zeros(0, np.int32), radius, skin, core)
    if skin is None:
        offsets, indices = _search(x, z, float(radius), float(radius), np.zeros(x.shape[0]))
    else:
        offsets, indices = _search(x, z, float(radius), float(core), np.ascontiguousarray(skin, dtype=np.float64))
    return NeighbourList(offsets, indices, float(radius), skin, float(core))


@njit(cache=True)
def _within(offsets, indices, x, z, r2):
    n = offsets.shape[0] - 1
    kept = np.empty(indices.shape[0], dtype=np.int32)
    cut = np.zeros(n + 1, dtype=np.int64)
    cursor = 0
    for a in range(n):
        xa = x[a]
        za = z[a]
        for k in range(offsets[a], offsets[a + 1]):
            b = indices[k]
            dx = xa - x[b]
            dz = za - z[b]
            kept[cursor] = b  # written always, kept if inside: no branch to mispredict on a 60/40 test
            cursor += dx * dx + dz * dz < r2
        cut[a + 1] = cursor
    return cut, kept[:cursor]


def within(nl: NeighbourList, x: np.ndarray, z: np.ndarray, radius: float) -> NeighbourList:
    """The pairs of `nl` closer than `radius` at positions (x, z), in the list's order (the loops' sums then
    add the same terms in the same order: pairs beyond the radius a loop reads contribute exactly 0). `nl`
    must cover (x, z): every pair closer than `radius` there must be in it (`Projection.cover`)."""
    if radius > nl.radius:
        raise ValueError(f"a list of radius {nl.radius} cannot give the pairs within {radius}")
    offsets, indices = _within(nl.offsets, nl.indices, x, z, float(radius) ** 2)
    return NeighbourList(offsets, indices, float(radius))
