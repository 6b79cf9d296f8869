"""SPH operators of METHOD section 3, as numba loops over a neighbour list.

Each loop takes the particle arrays and a CSR neighbour list (`offsets`,
`indices`) whose radius may exceed the kernel support (a skin); pairs beyond
2h contribute nothing. `eta2` is (0.1 h)^2, the regularisation of Eq. (19)-(20).
Loops write results only for particles a < n_out (the owned ones), so halo
particles are read, never written. The PPE Laplacian (Eq. 20) lives in
`ppe_assembly.py`, where it becomes matrix rows.
"""
from __future__ import annotations

import math

import numpy as np

from .jit import njit
from .kernels import kernel_derivative, kernel_value
from .particles import FLUID


@njit(cache=True)
def predicted_density(offsets, indices, x, z, mass, kind, h, kernel, n_out, lift):
    """Eq. (16): rho_a = sum_b m_b W_ab, self term included, for a < n_out.

    For a fluid particle a and a solid (wall or dummy) particle b the distance is
    taken `lift` further apart in z. With lift = g dt^2 at the predicted positions,
    the fall of one step under gravity towards the floor, which the wall condition
    dP/dn = rho0 g.n already answers (`wall_pressure.py`), is not counted again as
    compression. lift = 0 is the plain summation density.
    """
    rho = np.empty(n_out)
    w0 = kernel_value(0.0, h, kernel)
    for a in range(n_out):
        total = mass[a] * w0
        for k in range(offsets[a], offsets[a + 1]):
            b = indices[k]
            dz = z[a] - z[b]
            if kind[a] == FLUID and kind[b] != FLUID:
                dz += lift
            r = math.sqrt((x[a] - x[b]) ** 2 + dz * dz)
            total += mass[b] * kernel_value(r, h, kernel)
        rho[a] = total
    return rho


@njit(cache=True)
def viscous_acceleration(offsets, indices, x, z, u, w, mass, rho, kind, nu, h, kernel, n_out):
    """Eq. (19), laminar (nu_a = nu_b = nu), for fluid particles a < n_out:

    (nu lap u)_a = sum_b m_b 2(nu_a + nu_b)/(rho_a + rho_b) u_ab (r_ab . grad_a W_ab)/(r_ab^2 + eta^2).

    Wall and dummy particles carry the wall velocity, which gives no-slip.
    """
    ax = np.zeros(n_out)
    az = np.zeros(n_out)
    eta2 = (0.1 * h) ** 2
    for a in range(n_out):
        if kind[a] != FLUID:
            continue
        sx = 0.0
        sz = 0.0
        for k in range(offsets[a], offsets[a + 1]):
            b = indices[k]
            rx = x[a] - x[b]
            rz = z[a] - z[b]
            r = math.sqrt(rx * rx + rz * rz)
            dw = kernel_derivative(r, h, kernel)
            if dw == 0.0:
                continue
            coef = mass[b] * 4.0 * nu / (rho[a] + rho[b]) * (r * dw) / (r * r + eta2)
            sx += coef * (u[a] - u[b])
            sz += coef * (w[a] - w[b])
        ax[a] = sx
        az[a] = sz
    return ax, az


@njit(cache=True)
def pressure_gradient(offsets, indices, x, z, p, mass, rho, kind, h, kernel, n_out):
    """Eq. (17), symmetric form, for fluid particles a < n_out:

    ((1/rho) grad P)_a = sum_b m_b (P_a/rho_a^2 + P_b/rho_b^2) grad_a W_ab.
    """
    gx = np.zeros(n_out)
    gz = np.zeros(n_out)
    for a in range(n_out):
        if kind[a] != FLUID:
            continue
        pa = p[a] / (rho[a] * rho[a])
        sx = 0.0
        sz = 0.0
        for k in range(offsets[a], offsets[a + 1]):
            b = indices[k]
            rx = x[a] - x[b]
            rz = z[a] - z[b]
            r = math.sqrt(rx * rx + rz * rz)
            dw = kernel_derivative(r, h, kernel)
            if dw == 0.0:
                continue
            coef = mass[b] * (pa + p[b] / (rho[b] * rho[b])) * dw / r
            sx += coef * rx
            sz += coef * rz
        gx[a] = sx
        gz[a] = sz
    return gx, gz


@njit(cache=True, inline="always")
def symmetric_eigenvalues(m11, m12, m22):
    """The eigenvalues (larger, smaller) of the symmetric 2x2 matrix [[m11, m12], [m12, m22]]."""
    mean = 0.5 * (m11 + m22)
    half_gap = math.sqrt(0.25 * (m11 - m22) ** 2 + m12 * m12)
    return mean + half_gap, mean - half_gap


@njit(cache=True, inline="always")
def floored_inverse(m11, m12, m22, floor):
    """L = f(M) for the symmetric 2x2 matrix M, f(l) = 1 / max(l, floor), without eigenvectors.

    A 2x2 matrix function is f(M) = alpha I + beta M with beta = (f(l1) - f(l2)) / (l1 - l2) and
    alpha = f(l1) - beta l1. Eigenvectors of a nearly diagonal M are round-off (the formula
    (m12, l1 - m11) cancels): computing L from them kicked single surface particles of still water, differently
    from rank count to rank count (docs/validation.md#still_water).
    """
    l1, l2 = symmetric_eigenvalues(m11, m12, m22)
    if l2 >= floor:  # plain inverse
        det = m11 * m22 - m12 * m12
        return m22 / det, -m12 / det, m11 / det
    if l1 <= floor:
        return 1.0 / floor, 0.0, 1.0 / floor
    # l1 > floor > l2: f(l1) = 1/l1, f(l2) = 1/floor; l1 - l2 > l1 - floor > 0
    beta = -(l1 - floor) / (l1 * floor * (l1 - l2))
    alpha = 1.0 / l1 - beta * l1
    return alpha + beta * m11, beta * m12, alpha + beta * m22


@njit(cache=True, inline="always")
def _corrected_gradient(a, offsets, indices, x, z, p, volume, h, kernel, min_eigenvalue):
    """L_a sum_b V_b (P_b - P_a) grad_a W_ab of one particle (`pressure_gradient_corrected`)."""
    sx = sz = 0.0
    m11 = m12 = m22 = 0.0
    for k in range(offsets[a], offsets[a + 1]):
        b = indices[k]
        rx = x[a] - x[b]
        rz = z[a] - z[b]
        r = math.sqrt(rx * rx + rz * rz)
        dw = kernel_derivative(r, h, kernel)
        if dw == 0.0:
            continue
        f = volume[b] * dw / r
        sx += f * (p[b] - p[a]) * rx
        sz += f * (p[b] - p[a]) * rz
        m11 -= f * rx * rx
        m12 -= f * rx * rz
        m22 -= f * rz * rz
    l11, l12, l22 = floored_inverse(m11, m12, m22, min_eigenvalue)
    return l11 * sx + l12 * sz, l12 * sx + l22 * sz


@njit(cache=True)
def pressure_gradient_corrected(offsets, indices, x, z, p, volume, coefficient, kind, h, kernel, n_out,
                                min_eigenvalue):
    """c_a L_a sum_b V_b (P_b - P_a) grad_a W_ab, for fluid particles a < n_out: (1/rho) grad P with the
    coefficient c = 1/rho (or the PPE's variable coefficient), V_b = m_b / rho_b the volume.

    L_a = M_a^-1, M_a = sum_b V_b (r_b - r_a) (x) grad_a W_ab (Bonet & Lok 1999): exact for
    a linear pressure, also where the support is truncated (free surface, walls), which is
    what lets the surface particles carry the hydrostatic gradient. M is symmetric for a
    radial kernel; its eigenvalues are floored at `min_eigenvalue` so that a spray particle
    with a handful of neighbours is not amplified without bound (`floored_inverse`).
    """
    gx = np.zeros(n_out)
    gz = np.zeros(n_out)
    for a in range(n_out):
        if kind[a] != FLUID:
            continue
        sx, sz = _corrected_gradient(a, offsets, indices, x, z, p, volume, h, kernel, min_eigenvalue)
        gx[a] = sx * coefficient[a]
        gz[a] = sz * coefficient[a]
    return gx, gz


@njit(cache=True)
def corrected_gradient_where(offsets, indices, x, z, p, volume, mask, h, kernel, n_out, min_eigenvalue):
    """grad P of `pressure_gradient_corrected` (no coefficient) for the particles a < n_out with mask[a]; 0
    elsewhere."""
    gx = np.zeros(n_out)
    gz = np.zeros(n_out)
    for a in range(n_out):
        if mask[a]:
            gx[a], gz[a] = _corrected_gradient(a, offsets, indices, x, z, p, volume, h, kernel, min_eigenvalue)
    return gx, gz


@njit(cache=True)
def velocity_divergence(offsets, indices, x, z, u, w, mass, rho, kind, h, kernel, n_out):
    """div u_a = sum_b (m_b/rho_b) (u_b - u_a) . grad_a W_ab over fluid neighbours, fluid a < n_out.

    The difference form of Eq. (18): exactly zero for a uniform velocity, also under the
    free surface, where Eq. (18) as printed reads the kernel truncation as divergence.
    Wall and dummy neighbours are left out: the flux through a wall is imposed by the
    wall pressure condition instead.
    """
    div = np.zeros(n_out)
    for a in range(n_out):
        if kind[a] != FLUID:
            continue
        total = 0.0
        for k in range(offsets[a], offsets[a + 1]):
            b = indices[k]
            if kind[b] != FLUID:
                continue
            rx = x[a] - x[b]
            rz = z[a] - z[b]
            r = math.sqrt(rx * rx + rz * rz)
            dw = kernel_derivative(r, h, kernel)
            if dw == 0.0:
                continue
            total += mass[b] / rho[b] * ((u[b] - u[a]) * rx + (w[b] - w[a]) * rz) * dw / r
        div[a] = total
    return div


@njit(cache=True, inline="always")
def fluid_velocity_sums(offsets, indices, x, z, u, w, kind, h, kernel, a):
    """(sum W_ab, sum W_ab u_b, sum W_ab w_b) over the fluid neighbours b of particle a (a excluded)."""
    total = 0.0
    su = 0.0
    sw = 0.0
    for k in range(offsets[a], offsets[a + 1]):
        b = indices[k]
        if kind[b] != FLUID:
            continue
        wv = kernel_value(math.sqrt((x[a] - x[b]) ** 2 + (z[a] - z[b]) ** 2), h, kernel)
        total += wv
        su += wv * u[b]
        sw += wv * w[b]
    return total, su, sw


# Fewest neighbours for the linear fit of `linear_fit_velocity`: at h = 1.3 dx a lattice particle has 20 within 2h,
# one of the top row 12, a corner 7, a one-particle film 4-6; the fit down to 3 neighbours let the 80-across dam
# break blow up (docs/validation.md#dam_break)
FIT_NEIGHBOURS = 12


@njit(cache=True)
def linear_fit_velocity(offsets, indices, x, z, u, w, kind, group, h, kernel, n_out):
    """The fluid velocity's kernel-weighted least-squares linear fit over a's fluid neighbours of a's own group
    (group[b] == group[a]; a included), evaluated at r_a, for fluid a < n_out; zero elsewhere.

    The fit minimises sum_b W_ab (u_b - c - g . (r_b - r_a))^2 and returns c: exact for a linear velocity on any
    support, a truncated one (free surface, the edge of a group) included, where a Shepard average is biased
    by h grad u. With fewer than FIT_NEIGHBOURS neighbours (a film, spray), or neighbours nearly on a line, the fit
    would follow the particles' own noise (three parameters from a handful of values), and the Shepard average of
    the group is returned."""
    su = np.zeros(n_out)
    sw = np.zeros(n_out)
    w0 = kernel_value(0.0, h, kernel)
    for a in range(n_out):
        if kind[a] != FLUID:
            continue
        # moments of [1, dx, dz] (dx, dz in units of h) and the right-hand sides, a itself included
        a00 = w0
        a01 = a02 = a11 = a12 = a22 = 0.0
        u0 = w0 * u[a]
        w0_ = w0 * w[a]
        u1 = u2 = w1 = w2 = 0.0
        count = 0
        for k in range(offsets[a], offsets[a + 1]):
            b = indices[k]
            if kind[b] != FLUID or group[b] != group[a]:
                continue
            dx = (x[b] - x[a]) / h
            dz = (z[b] - z[a]) / h
            wv = kernel_value(math.sqrt((x[a] - x[b]) ** 2 + (z[a] - z[b]) ** 2), h, kernel)
            if wv > 0.0:
                count += 1
            a00 += wv
            a01 += wv * dx
            a02 += wv * dz
            a11 += wv * dx * dx
            a12 += wv * dx * dz
            a22 += wv * dz * dz
            u0 += wv * u[b]
            u1 += wv * dx * u[b]
            u2 += wv * dz * u[b]
            w0_ += wv * w[b]
            w1 += wv * dx * w[b]
            w2 += wv * dz * w[b]
        # c = first row of the moment matrix's inverse (its cofactors over the determinant) times the sums
        c00 = a11 * a22 - a12 * a12
        c01 = a12 * a02 - a01 * a22
        c02 = a01 * a12 - a11 * a02
        det = a00 * c00 + a01 * c01 + a02 * c02
        spread = 0.5 * (a11 + a22)
        # 4 l1 l2 / (l1 + l2)^2 > 1e-3 of the second moments' eigenvalues: not on a line
        if count >= FIT_NEIGHBOURS and c00 > 1e-3 * spread * spread and det > 1e-12 * a00 * a00 * a00:
            su[a] = (c00 * u0 + c01 * u1 + c02 * u2) / det
            sw[a] = (c00 * w0_ + c01 * w1 + c02 * w2) / det
        else:
            su[a] = u0 / a00
            sw[a] = w0_ / a00
    return su, sw
