"""Pressure of wall and dummy particles: the Neumann wall condition (METHOD section 4).

Every solid particle s (wall or dummy) takes the Shepard-weighted pressure
of the fluid around it, carried to its own position by the momentum balance
normal to the wall (Adami, Hu & Adams 2012, J. Comput. Phys. 231, Eq. 27,
for a fixed wall, plus the impact term of the projection's Neumann
condition dP/dn = rho (u* - u_w).n / dt):

    P_s = sum_f W_sf [P_f + rho0 g (z_f - z_s) + rho0 (v_f / dt) n_s.(r_f - r_s)] / sum_f W_sf,

with v_f = -(u_f - u_w).n_s the speed at which fluid particle f approaches
the wall (negative when it moves away). At rest this is Adami's condition:
dP/dn = rho0 g.n (zero normal gradient on a vertical wall), and a hydrostatic
pressure stays linear into the wall. A particle running into the wall meets
the pressure that stops it within the step. The term is signed on purpose:
counting approach only (max(v_f, 0)) rectifies the velocity noise next to a
wall into a push of order noise/dt, which fed energy into a dam break
(docs/validation.md#dam_break, "The wall term"). The same weights enter the PPE rows (`ppe_assembly.py`), so the
condition holds for the solved pressure, not only after it.
A solid particle with no fluid within its support has P = 0.
"""
from __future__ import annotations

import math

import numpy as np

from .jit import njit
from .kernels import kernel_value
from .operators import fluid_velocity_sums
from .particles import FLUID


@njit(cache=True)
def wall_weights(offsets, indices, x, z, u, w, kind, normal_x, normal_z, rho0, gravity, dt, h, kernel, impact,
                 hydrostatic):
    """(weight_sum, wall_constant) of every solid particle; zeros for fluid.

    hydrostatic[f]: weight (0 or 1) of the term rho0 g (z_f - z_s) for fluid particle f. A surface particle with no
    interior fluid neighbour (a film or a droplet on a wall, `free_surface.unsupported`) is in free fall, P = 0
    throughout; continued hydrostatically into the wall, its own P = 0 gives the wall the gradient rho0 g that,
    through the corrected gradient, cancels gravity on it exactly, and such particles slid up the walls of a dam
    break at constant speed. Every fluid particle of a still tank has 1: the hydrostatic field is kept exactly.

    u, w: velocities at the start of the step (the wall's for solid particles); impact: the
    weight of the impact term of the pair (s, f) is max(impact[s], impact[f]), so it can be set per
    wall particle and per fluid particle (0 leaves it out); gravity = 0 leaves out the hydrostatic term."""
    n = x.shape[0]
    weight_sum = np.zeros(n)
    constant = np.zeros(n)
    for s in range(n):
        if kind[s] == FLUID:
            continue
        total = 0.0
        lift = 0.0
        for k in range(offsets[s], offsets[s + 1]):
            f = indices[k]
            if kind[f] != FLUID:
                continue
            wv = kernel_value(math.sqrt((x[s] - x[f]) ** 2 + (z[s] - z[f]) ** 2), h, kernel)
            total += wv
            approach = -((u[f] - u[s]) * normal_x[s] + (w[f] - w[s]) * normal_z[s])
            depth = (x[f] - x[s]) * normal_x[s] + (z[f] - z[s]) * normal_z[s]
            lift += wv * rho0 * (hydrostatic[f] * gravity * (z[f] - z[s])
                                 + max(impact[s], impact[f]) * approach / dt * depth)
        weight_sum[s] = total
        if total > 0.0:
            constant[s] = lift / total
    return weight_sum, constant


@njit(cache=True)
def extrapolate_wall_pressure(offsets, indices, x, z, kind, pressure, weight_sum, constant, h, kernel):
    """Fill in `pressure` of the solid particles from the fluid pressures (in place)."""
    n = x.shape[0]
    for s in range(n):
        if kind[s] == FLUID:
            continue
        if weight_sum[s] == 0.0:
            pressure[s] = 0.0
            continue
        total = 0.0
        for k in range(offsets[s], offsets[s + 1]):
            f = indices[k]
            if kind[f] != FLUID:
                continue
            total += kernel_value(math.sqrt((x[s] - x[f]) ** 2 + (z[s] - z[f]) ** 2), h, kernel) * pressure[f]
        pressure[s] = total / weight_sum[s] + constant[s]


@njit(cache=True)
def wall_velocity(offsets, indices, x, z, u, w, kind, h, kernel):
    """Velocities for the viscous term (Eq. 19): fluid as it is, solids mirrored for no-slip.

    A solid particle takes 2 u_wall - (Shepard average of the fluid around it), so that the
    velocity interpolated across the wall vanishes at the wall line (Adami et al. 2012, Eq. 22-23),
    not at the first row of wall particles half a spacing behind it.
    """
    n = x.shape[0]
    u_out = u.copy()
    w_out = w.copy()
    for s in range(n):
        if kind[s] == FLUID:
            continue
        total, su, sw = fluid_velocity_sums(offsets, indices, x, z, u, w, kind, h, kernel, s)
        if total > 0.0:
            u_out[s] = 2.0 * u[s] - su / total
            w_out[s] = 2.0 * w[s] - sw / total
    return u_out, w_out
