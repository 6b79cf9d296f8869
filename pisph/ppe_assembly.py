"""Assembly of the pressure Poisson equation into PETSc's CSR blocks (numba).

Unknowns are the owned fluid particles, one row each, with global column
indices. Row a of an interior particle is Eq. (20), negated so that the
diagonal is positive:

    sum_b k_ab (P_a - P_b) = -S_a,   k_ab = -m_b 8/(rho_a+rho_b)^2 (r_ab . grad W)/(r^2+eta^2) >= 0,

with S_a the source of Eq. (10). What is known of a neighbour is substituted:

- a neighbour of known pressure (a surface particle under the "dirichlet" surface condition; a film or spray
  particle) has P = 0, so its column drops out;
- a wall or dummy neighbour s carries the pressure the wall condition gives it
  (`wall_pressure.py`): P_s = sum_f omega_sf P_f + c_s over its fluid
  neighbours f, so its coefficient spreads over those fluid columns and
  k_as c_s moves to the right-hand side. This is the Neumann condition
  dP/dn = rho0 g.n imposed inside the matrix.

With `solver.laplacian = "corrected"` (moment_floor >= 0) every pair coefficient becomes

    k_ab + V_b m_a . L_a grad_a W_ab,   m_a = sum_b k_ab r_ab,

L_a the renormalisation of the corrected pressure gradient (`operators.pressure_gradient_corrected`,
its eigenvalues floored at moment_floor). The row is then sum_b k_ab (P_a - P_b) - rho_a m_a . G_a(P),
G_a the corrected gradient, which vanishes for a linear pressure on any particle arrangement where
L_a is the plain inverse (no eigenvalue below the floor: 0.4 keeps a 0.2 dx-jittered interior exact, a
floor of 1.0 does not; docs/validation.md#schemes-pisphschemespy). Eq. (20) does not vanish: its error is
k_ab r_ab . grad P, first order in the disorder. Under gravity that error is what makes disordered
still water unstable: a particle displaced upwards is given its neighbours' mean pressure,
higher than the hydrostatic one at its new height, and the gradient pushes it further
(tests/test_disorder.py, tests/test_stability.py; docs/validation.md). The correction
uses the neighbours of a only, so the row keeps its pattern; it is not symmetric and may have
positive off-diagonals (GMRES, not CG).

A surface particle's own row is P_a = 0 under the "dirichlet" surface condition (the paper's). Under the
"robin" one it puts P = 0 where the water ends, half a spacing beyond the particle along its outward normal:
P_a + (dx/2) n_a . G_a(P) = 0, G_a the corrected gradient (`_surface_row`; hydrostatic still water then reads
rho0 g dx/2 on its top row, tests/test_free_surface.py). A known particle's row is P_a = 0, and so is the row of a
particle that sees only walls (its diagonal vanishes once the wall pressure, which
then follows its own, is substituted). Duplicate columns are merged and every
row is sorted by column.
"""
from __future__ import annotations

import math

import numpy as np

from .jit import njit
from .kernels import kernel_derivative, kernel_value
from .operators import floored_inverse
from .particles import FLUID


@njit(cache=True, inline="always")
def _pair(rx, rz, vb, ca, cb, h, kernel, eta2):
    """(r, dW/dr, k_ab, k_ab c_a / c_ab) of the pair (a, b) at separation (rx, rz) = r_a - r_b; k_ab of Eq. (20),
    0 outside the support.

    k_ab = -V_b 2 c_ab (r . grad W)/(r^2 + eta^2), c_ab = 2 c_a c_b / (c_a + c_b) the harmonic mean of the
    coefficients (the flux form of a jump in c); with c = 1/rho this is Eq. (20)'s m_b 8/(rho_a + rho_b)^2.
    A solid neighbour carries the fluid particle's coefficient (the caller passes c_b = c_a): it stands for the
    fluid's pressure field beyond the wall (`wall_pressure.py`), not for a material of its own. The last value,
    the pair at a's own coefficient, is what the first-moment correction removes (`assemble_ppe_blocks`). Scalars only:
    array arguments cost numba a reference count a call, three times the pair's arithmetic."""
    dist = math.sqrt(rx * rx + rz * rz)
    dw = kernel_derivative(dist, h, kernel)
    own = -vb * 2.0 * ca * dist * dw / (dist * dist + eta2)
    return dist, dw, own * 2.0 * cb / (ca + cb), own


@njit(cache=True)
def _wall_spread(offsets, indices, x, z, kind, known, weight_sum, h, kernel):
    """spread[q], aligned with the neighbour list: W(r_sf) of solid s's neighbour f = indices[q] when f is a fluid
    particle of unknown pressure (not known[f]) and s has fluid in reach (weight_sum[s] > 0), else 0. The wall pressure
    P_s = sum_f W_sf P_f / weight_sum[s] + c_s spreads a row's solid coefficient over these columns; each
    solid is a neighbour of some fifteen rows, so its weights are evaluated once here, not once a row."""
    spread = np.zeros(indices.shape[0])
    for s in range(offsets.shape[0] - 1):
        if kind[s] == FLUID or weight_sum[s] == 0.0:
            continue
        for q in range(offsets[s], offsets[s + 1]):
            f = indices[q]
            if kind[f] != FLUID or known[f]:
                continue
            d = math.sqrt((x[s] - x[f]) ** 2 + (z[s] - z[f]) ** 2)
            spread[q] = kernel_value(d, h, kernel)
    return spread


@njit(cache=True, inline="always")
def _add_entry(cols, vals, members, slot, end, f, column, value):
    """Add value to the row's column of particle f (appended when absent); the row's new length."""
    at = slot[f]
    if at >= 0:
        vals[at] += value
        return end
    cols[end] = column
    vals[end] = value
    members[end] = f
    slot[f] = end
    return end + 1


@njit(cache=True, inline="always")
def _add_wall(cols, vals, members, slot, end, s, value, offsets, indices, spread, weight_sum, row_of):
    """Add value P_s to the row, P_s = sum_f W_sf P_f / weight_sum[s] + c_s the wall pressure of solid s: value
    W_sf / weight_sum[s] on the column of each fluid neighbour f of unknown pressure (`_wall_spread`); the row's
    new length (c_s goes to the right-hand side, in the caller)."""
    for q in range(offsets[s], offsets[s + 1]):
        wv = spread[q]
        if wv > 0.0:
            f = indices[q]
            end = _add_entry(cols, vals, members, slot, end, f, row_of[f], value * wv / weight_sum[s])
    return end


@njit(cache=True, inline="always")
def _sort_row(cols, vals, end):
    """Insertion sort of the row's first `end` entries by column."""
    for q in range(1, end):
        c = cols[q]
        v = vals[q]
        s = q - 1
        while s >= 0 and cols[s] > c:
            cols[s + 1] = cols[s]
            vals[s + 1] = vals[s]
            s -= 1
        cols[s + 1] = c
        vals[s + 1] = v


@njit(cache=True, inline="always")
def _surface_row(a, offsets, indices, x, z, volume, coefficient, kind, known, row_of, weight_sum, wall_constant,
                 spread, h, kernel, depth, floor, ox, oz, cols, vals, members, slot, pair_dw):
    """(length, rhs, made) of surface particle a's row P_a + depth n_a . G_a(P) = 0: P = 0 at depth beyond the
    particle along its outward direction n_a, (ox, oz) normalised where given, else the kernel's -s_a/|s_a|,
    s_a = sum_b V_b grad_a W_ab (solids included; tilted where a wall stands above the water), G_a the
    corrected gradient L_a sum_b V_b (P_b - P_a) grad_a W_ab (eigenvalues floored at `floor`), a wall's pressure
    spread over fluid columns as in an interior row. Multiplied by c_a / (depth h), so that its diagonal is of the
    interior rows' size. made is False (the row is left P_a = 0) where no direction is given and s_a vanishes.
    pair_dw: work array, the pairs' dW/dr (0 for a itself), evaluated once for both passes."""
    first = offsets[a]
    sx = sz = 0.0
    m11 = m12 = m22 = 0.0
    for k in range(first, offsets[a + 1]):
        b = indices[k]
        rx = x[a] - x[b]
        rz = z[a] - z[b]
        dist = math.sqrt(rx * rx + rz * rz)
        dw = kernel_derivative(dist, h, kernel) if dist > 0.0 else 0.0
        pair_dw[k - first] = dw
        if dw == 0.0:
            continue
        f = volume[b] * dw / dist
        sx += f * rx
        sz += f * rz
        m11 -= f * rx * rx
        m12 -= f * rx * rz
        m22 -= f * rz * rz
    if ox != 0.0 or oz != 0.0:  # the outward direction given
        sx, sz = -ox, -oz
    norm = math.sqrt(sx * sx + sz * sz)
    if norm == 0.0:
        return 1, 0.0, False
    nx = -sx / norm
    nz = -sz / norm
    l11, l12, l22 = floored_inverse(m11, m12, m22, floor)
    qx = l11 * nx + l12 * nz  # L_a n_a: n . L grad W = grad W . (L n), L symmetric
    qz = l12 * nx + l22 * nz
    scale = coefficient[a] / (depth * h)
    vals[0] = scale
    members[0] = a
    slot[a] = 0
    end = 1
    rhs = 0.0
    for k in range(first, offsets[a + 1]):
        dw = pair_dw[k - first]
        if dw == 0.0:
            continue
        b = indices[k]
        rx = x[a] - x[b]
        rz = z[a] - z[b]
        dist = math.sqrt(rx * rx + rz * rz)
        e = scale * depth * volume[b] * dw / dist * (rx * qx + rz * qz)  # the pair's share of depth n . G_a
        vals[0] -= e
        if kind[b] == FLUID:
            if not known[b]:
                end = _add_entry(cols, vals, members, slot, end, b, row_of[b], e)
            continue
        if weight_sum[b] == 0.0:
            continue
        rhs -= e * wall_constant[b]
        end = _add_wall(cols, vals, members, slot, end, b, e, offsets, indices, spread, weight_sum, row_of)
    for q in range(end):
        slot[members[q]] = -1
    return end, rhs, True


@njit(cache=True)
def _row_bound(offsets, indices, kind, unknown_particles):
    """(total, longest): entries of all rows before merging, and of the longest row (the work arrays'
    sizes: a solid neighbour may bring all its own neighbours into the row)."""
    total = 0
    longest = 0
    for r in range(unknown_particles.shape[0]):
        a = unknown_particles[r]
        row = 1
        for k in range(offsets[a], offsets[a + 1]):
            b = indices[k]
            row += 1
            if kind[b] != FLUID:
                row += offsets[b + 1] - offsets[b]
        total += row
        longest = max(longest, row)
    return total, longest


@njit(cache=True)
def assemble_ppe_blocks(offsets, indices, x, z, volume, coefficient, kind, free_surface, known, row_of, weight_sum,
                        wall_constant, source, unknown_particles, h, kernel, moment_floor, surface_depth, gradient_floor,
                        outward_x, outward_z, first_row, index_sample):
    """The PPE rows of this rank (global rows first_row ... first_row + n_rows - 1), written straight
    into PETSc's two blocks: the diagonal block, columns made local, and the off-diagonal block,
    global columns; each (indptr, columns, values), indices in the dtype of `index_sample`, every row
    sorted by column; the right-hand side; which rows are P = 0 (a known particle, or one that sees only
    walls); and which are surface rows P_a + surface_depth n_a . grad P_a = 0 (`_surface_row`). With first_row = 0
    and every unknown on this rank the diagonal block is the whole matrix in CSR form. (Splitting global CSR rows afterwards cost 5-10 ms
    a solve on 2 ranks at 160 K particles.)

    volume[b]: V_b = m_b / rho_b; coefficient[b]: c_b of the operator div(c grad P) (1/rho, or
    1/(rho (1 + dt a)) with a point-implicit drag a), so a variable-coefficient PPE needs no new kernel.
    free_surface[b]: b is a surface particle; known[b]: its pressure is 0 and its column drops out. With
    surface_depth 0 the two are the same (P = 0 on the surface particles); with surface_depth > 0 a surface
    particle that is not known has the surface row, its corrected gradient's eigenvalues floored at gradient_floor.
    unknown_particles: local indices of the owned fluid particles, in row order.
    row_of[b]: global row of fluid particle b (owned or halo).
    weight_sum[s], wall_constant[s]: of the wall condition of solid particle s
    (P_s = sum_f W_sf P_f / weight_sum[s] + wall_constant[s]); weight_sum 0 means P_s = 0.

    The row is built in place (a helper taking the arrays would pay numba's reference counts once a row):
    members[q] is the local particle of the row's column q and slot[f] the position of particle f's column
    (-1 when absent), so a wall's spread merges into the row in O(1); pair values are evaluated once for
    the moment and the row.
    """
    n_rows = unknown_particles.shape[0]
    itype = index_sample.dtype
    eta2 = (0.1 * h) ** 2
    bound, longest = _row_bound(offsets, indices, kind, unknown_particles)
    cols = np.empty(longest, np.int64)
    vals = np.empty(longest)
    members = np.empty(longest, np.int64)
    slot = np.full(offsets.shape[0] - 1, -1, np.int64)
    widest = 0
    for r in range(n_rows):
        a = unknown_particles[r]
        widest = max(widest, offsets[a + 1] - offsets[a])
    pair_dw = np.empty(widest)
    pair_coef = np.empty(widest)
    pair_gx = np.empty(widest)
    pair_gz = np.empty(widest)
    spread = _wall_spread(offsets, indices, x, z, kind, known, weight_sum, h, kernel)
    d_ptr = np.zeros(n_rows + 1, itype)
    o_ptr = np.zeros(n_rows + 1, itype)
    # Both sized for every entry (np.empty: the part left unwritten is address space, mostly never touched).
    d_col = np.empty(bound, itype)
    d_val = np.empty(bound)
    o_col = np.empty(bound, itype)
    o_val = np.empty(bound)
    rhs = np.zeros(n_rows)
    dirichlet = np.ones(n_rows, np.bool_)
    surface_rows = np.zeros(n_rows, np.bool_)
    last_row = first_row + n_rows
    d = 0
    o = 0
    for r in range(n_rows):
        a = unknown_particles[r]
        cols[0] = row_of[a]
        vals[0] = 1.0
        end = 1
        if free_surface[a] and not known[a]:
            end, rhs[r], made = _surface_row(a, offsets, indices, x, z, volume, coefficient, kind, known, row_of,
                                             weight_sum, wall_constant, spread, h, kernel, surface_depth,
                                             gradient_floor, outward_x[a], outward_z[a], cols, vals, members,
                                             slot, pair_dw)
            surface_rows[r] = made
            dirichlet[r] = not made
            _sort_row(cols, vals, end)
        elif not free_surface[a]:  # (a known particle's row is P_a = 0)
            vals[0] = 0.0
            members[0] = a
            slot[a] = 0
            rhs_a = -source[a]
            scale = 0.0
            first = offsets[a]
            ca = coefficient[a]
            # The first-moment correction (moment_floor >= 0) makes the Laplacian exact for a linear pressure:
            # k_ab -> k_ab + V_b m_a . L_a grad_a W_ab, m_a = sum_b k_ab r_ab, L_a the renormalisation of the
            # corrected gradient (its eigenvalues floored at moment_floor). m_a is taken at a's own coefficient:
            # on a lattice it vanishes then, and across a jump in c the term (grad c) . grad P, which the
            # harmonic pair coefficients carry, is kept rather than corrected away.
            mx = mz = 0.0
            m11 = m12 = m22 = 0.0
            for k in range(first, offsets[a + 1]):
                b = indices[k]
                rx = x[a] - x[b]
                rz = z[a] - z[b]
                dist, dw, coef, own = _pair(rx, rz, volume[b], ca, coefficient[b] if kind[b] == FLUID else ca, h,
                                            kernel, eta2)
                pair_dw[k - first] = dw
                pair_coef[k - first] = coef
                if dw == 0.0:
                    continue
                mx += own * rx
                mz += own * rz
                if moment_floor >= 0.0:  # grad_a W_ab, for the first-moment correction below
                    pair_gx[k - first] = dw * rx / dist
                    pair_gz[k - first] = dw * rz / dist
                f = volume[b] * dw / dist
                m11 -= f * rx * rx
                m12 -= f * rx * rz
                m22 -= f * rz * rz
            l11 = l12 = l22 = 0.0
            if moment_floor >= 0.0:
                l11, l12, l22 = floored_inverse(m11, m12, m22, moment_floor)
            # Fluid neighbours first, each appended once; then the solid ones, whose pressure
            # spreads over fluid columns that may already be in the row, so they are merged.
            for sweep in range(2):
                for k in range(first, offsets[a + 1]):
                    b = indices[k]
                    if (kind[b] == FLUID) != (sweep == 0):
                        continue
                    dw = pair_dw[k - first]
                    if dw == 0.0:
                        continue
                    coef = pair_coef[k - first]
                    scale += coef  # of Eq. (20), > 0: the scale of the walls-only test below
                    if moment_floor >= 0.0:
                        gx = pair_gx[k - first]
                        gz = pair_gz[k - first]
                        coef += volume[b] * (mx * (l11 * gx + l12 * gz) + mz * (l12 * gx + l22 * gz))
                    vals[0] += coef
                    if sweep == 0:
                        if not known[b]:
                            cols[end] = row_of[b]
                            vals[end] = -coef
                            members[end] = b
                            slot[b] = end
                            end += 1
                        continue
                    if weight_sum[b] == 0.0:
                        continue
                    rhs_a += coef * wall_constant[b]
                    end = _add_wall(cols, vals, members, slot, end, b, -coef, offsets, indices, spread, weight_sum,
                                    row_of)
            for q in range(end):
                slot[members[q]] = -1
            if vals[0] <= 1e-6 * scale:
                # Only walls around (a droplet in a corner): the wall pressure follows this particle's
                # own, so its row has lost its diagonal. It is spray: P = 0, like a surface particle.
                vals[0] = 1.0
                end = 1
                rhs_a = 0.0
            else:
                dirichlet[r] = False
            rhs[r] = rhs_a
            _sort_row(cols, vals, end)
        for q in range(end):  # sorted: columns below first_row, then this rank's, then above
            c = cols[q]
            if first_row <= c < last_row:
                d_col[d] = c - first_row
                d_val[d] = vals[q]
                d += 1
            else:
                o_col[o] = c
                o_val[o] = vals[q]
                o += 1
        d_ptr[r + 1] = d
        o_ptr[r + 1] = o
    return (d_ptr, d_col[:d], d_val[:d]), (o_ptr, o_col[:o], o_val[:o]), rhs, dirichlet, surface_rows


@njit(cache=True)
def coefficient_jump_flux(offsets, indices, x, z, u, w, volume, coefficient, kind, h, kernel, n_out):
    """J_a = sum_b (k_ab - k~_ab) (u_a + u_b)/2 . r_ab over the fluid neighbours, k~_ab the pair at a's own
    coefficient (`_pair`): the part of the PPE's rows that a jump in the coefficient c makes, applied to the
    velocity field u instead of the pressure. It is zero where c is uniform. A divergence-free source
    S = c_a rho0 div(u*)/dt - rho0 J(u*)/dt is then the flux form of div(c rho0 u*)/dt that the matrix's
    own pair weights make, so that rho0 u*/dt = grad P, a hydrostatic state with any c, is solved exactly."""
    eta2 = (0.1 * h) ** 2
    out = np.zeros(n_out)
    for a in range(n_out):
        if kind[a] != FLUID:
            continue
        uniform = True  # every fluid neighbour at a's coefficient: J_a = 0 (most of clear water)
        for k in range(offsets[a], offsets[a + 1]):
            b = indices[k]
            if kind[b] == FLUID and coefficient[b] != coefficient[a]:
                uniform = False
                break
        if uniform:
            continue
        total = 0.0
        for k in range(offsets[a], offsets[a + 1]):
            b = indices[k]
            if kind[b] != FLUID or coefficient[b] == coefficient[a]:
                continue
            rx = x[a] - x[b]
            rz = z[a] - z[b]
            dist, dw, coef, own = _pair(rx, rz, volume[b], coefficient[a], coefficient[b], h, kernel, eta2)
            if dw == 0.0:
                continue
            total += (coef - own) * (0.5 * (u[a] + u[b]) * rx + 0.5 * (w[a] + w[b]) * rz)
        out[a] = total
    return out
