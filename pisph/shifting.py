"""Fickian particle shifting, for the schemes that have it (`schemes.Scheme.shifting_coefficient`).

Lind, Xu, Stansby & Rogers (2012), J. Comput. Phys. 231: particles move down
the gradient of particle concentration C = sum_b V_b W_ab,

    dr_a = -D grad C_a,   D = A h |u_a| dt   (Skillen et al. 2013 local form),

with the tensile term (1 + 0.2 (W_ab / W(dx))^4) inside the gradient sum. At the free
surface (surface particles and their neighbours) the component normal to the
surface is removed, n = grad C / |grad C| without the tensile term. Velocities are
carried along by a first-order Taylor step u_a += (grad u)_a . dr_a.

Near walls and in spray (as Khayyer, Gotoh & Shimizu 2017 keep their optimized shifting off splashed
particles):
- a surface particle with no interior fluid neighbour (a film on a wall, a droplet) is not shifted: its
  concentration gradient is the wall's or its few neighbours', not a disorder of the fluid;
- the part of a shift into a wall, dr . n_s < 0 for the unit normal n_s (into the fluid) of any solid
  particle s within 2h, is removed: a shift never carries a particle towards a wall;
- grad u is taken over the fluid neighbours only, renormalised (L sum_b V_b (u_b - u_a) grad_a W_ab with the
  fluid neighbours' M of `operators.pressure_gradient_corrected`, its eigenvalues floored at `min_eigenvalue`).
  With the walls' no-slip value in it, grad u next to a wall is |u| / dx (a boundary layer the particles do
  not resolve), and a shift of 0.2 dx changed the velocity of fluid sliding along a wall by a fifth in one
  step; without the renormalisation the fluid-only sum is one-sided at a wall and under the surface.
"""
from __future__ import annotations

import math

import numpy as np

from .jit import njit
from .kernels import kernel_derivative, kernel_value
from .operators import floored_inverse
from .particles import FLUID


@njit(cache=True)
def shift_particles(offsets, indices, x, z, u, w, mass, rho, kind, free_surface, h, kernel, dx,
                    coefficient, dt, max_shift, n_out, normal_x, normal_z, min_eigenvalue):
    """Shifted positions and velocities (new arrays) of fluid particles a < n_out."""
    w_dx = kernel_value(dx, h, kernel)
    volume = mass / rho  # once a particle, not once a pair
    new_x = x[:n_out].copy()
    new_z = z[:n_out].copy()
    new_u = u[:n_out].copy()
    new_w = w[:n_out].copy()
    for a in range(n_out):
        if kind[a] != FLUID:
            continue
        cx = cz = nx = nz = 0.0
        dudx = dudz = dwdx = dwdz = 0.0
        m11 = m12 = m22 = 0.0
        near_surface = free_surface[a]
        supported = False  # a fluid neighbour of unknown pressure (not a surface particle) in the support
        by_wall = False  # a solid within 2h
        for k in range(offsets[a], offsets[a + 1]):
            b = indices[k]
            rx = x[a] - x[b]
            rz = z[a] - z[b]
            r = math.sqrt(rx * rx + rz * rz)
            dw = kernel_derivative(r, h, kernel)
            if dw == 0.0:
                continue
            if free_surface[b]:
                near_surface = True
            vb = volume[b]
            gx = dw * rx / r
            gz = dw * rz / r
            tensile = 1.0 + 0.2 * (kernel_value(r, h, kernel) / w_dx) ** 4
            cx += vb * tensile * gx
            cz += vb * tensile * gz
            nx += vb * gx
            nz += vb * gz
            if kind[b] != FLUID:
                by_wall = by_wall or r < 2.0 * h
                continue
            if b != a and not free_surface[b]:
                supported = True
            dudx += vb * (u[b] - u[a]) * gx
            dudz += vb * (u[b] - u[a]) * gz
            dwdx += vb * (w[b] - w[a]) * gx
            dwdz += vb * (w[b] - w[a]) * gz
            f = vb * dw / r
            m11 -= f * rx * rx
            m12 -= f * rx * rz
            m22 -= f * rz * rz
        if free_surface[a] and not supported:
            continue
        diffusion = coefficient * h * math.sqrt(u[a] ** 2 + w[a] ** 2) * dt
        sx = -diffusion * cx
        sz = -diffusion * cz
        if near_surface:
            norm = math.sqrt(nx * nx + nz * nz)
            if norm > 0.0:
                nx /= norm
                nz /= norm
                normal = sx * nx + sz * nz
                sx -= normal * nx
                sz -= normal * nz
        if by_wall:
            for k in range(offsets[a], offsets[a + 1]):
                b = indices[k]
                if kind[b] == FLUID or (x[a] - x[b]) ** 2 + (z[a] - z[b]) ** 2 >= 4.0 * h * h:
                    continue
                into = sx * normal_x[b] + sz * normal_z[b]
                if into < 0.0:
                    sx -= into * normal_x[b]
                    sz -= into * normal_z[b]
        length = math.sqrt(sx * sx + sz * sz)
        if length > max_shift:
            sx *= max_shift / length
            sz *= max_shift / length
        new_x[a] += sx
        new_z[a] += sz
        l11, l12, l22 = floored_inverse(m11, m12, m22, min_eigenvalue)
        # (grad u) dr with grad u = G L: G L dr
        lx = l11 * sx + l12 * sz
        lz = l12 * sx + l22 * sz
        new_u[a] += dudx * lx + dudz * lz
        new_w[a] += dwdx * lx + dwdz * lz
    return new_x, new_z, new_u, new_w
