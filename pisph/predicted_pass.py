"""One pass over the pairs at the positions of the step's PPE (r*, or the filtered positions: `Projection.density_pass`):
what the step needs there before its PPE.

- the summation density of Eq. (16), with the solid lift at r* (`operators.predicted_density`);
- with `umbrella`, the umbrella test's verdict (`free_surface.open_umbrella`, its sums made here);
- with `divergence`, div u* in difference form (`operators.velocity_divergence`), for the divergence-free source.

The three read the same pairs at the same positions; made in three passes they cost half as much again
(docs/validation.md, "The cost of a step"). tests/test_free_surface.py checks that the pass equals the three.
"""
from __future__ import annotations

import math

import numpy as np

from .free_surface import umbrella_open
from .jit import njit
from .kernels import kernel_derivative, kernel_value
from .particles import FLUID


@njit(cache=True)
def predicted_pass(offsets, indices, x, z, u, w, mass, rho0, kind, h, kernel, n_out, lift, umbrella, divergence):
    """(rho*, div u*, umbrella-open) for a < n_out at positions (x, z) and velocities (u, w): rho* for every
    particle, the other two for the fluid (0 and False elsewhere, and where `divergence` / `umbrella` is off).
    V_b = m_b / rho0 in the divergence and the umbrella's sums, as in the separate kernels."""
    rho = np.empty(n_out)
    div = np.zeros(n_out)
    open_ = np.zeros(n_out, np.bool_)
    w0 = kernel_value(0.0, h, kernel)
    gradients = umbrella or divergence  # the density alone (the paper's scheme) takes no kernel derivative
    for a in range(n_out):
        fluid_a = kind[a] == FLUID
        total = mass[a] * w0
        flux = 0.0
        gx = gz = 0.0
        mxx = mxz = mzz = 0.0
        by_a_solid = False
        for k in range(offsets[a], offsets[a + 1]):
            b = indices[k]
            rx = x[a] - x[b]
            rz = z[a] - z[b]
            r = math.sqrt(rx * rx + rz * rz)
            fluid_b = kind[b] == FLUID
            if fluid_a and not fluid_b:
                lifted = rz + lift
                total += mass[b] * kernel_value(math.sqrt(rx * rx + lifted * lifted), h, kernel)
            else:
                total += mass[b] * kernel_value(r, h, kernel)
            if not (fluid_a and gradients) or r == 0.0:
                continue
            dw = kernel_derivative(r, h, kernel) * mass[b] / (rho0 * r)  # V_b W'(r) / r
            if divergence and fluid_b:
                flux += ((u[b] - u[a]) * rx + (w[b] - w[a]) * rz) * dw
            if umbrella:
                if dw != 0.0 and not fluid_b:
                    by_a_solid = True
                gx += dw * rx
                gz += dw * rz
                mxx -= dw * rx * rx
                mxz -= dw * rx * rz
                mzz -= dw * rz * rz
        rho[a] = total
        if not fluid_a:
            continue
        div[a] = flux
        if umbrella:
            open_[a] = umbrella_open(a, offsets, indices, x, z, h, gx, gz, mxx, mxz, mzz, by_a_solid)
    return rho, div, open_
