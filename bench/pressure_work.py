"""The pressure's work in a run, by group of particles: where a projection step adds or takes energy.

`PressureWork(sim)` wraps the run's `Projection.correct` (u_{n+1} = u* - c grad(P) dt) and sums, per step, the
kinetic energy the pressure gradient gives the owned fluid, 1/2 m (|u_{n+1}|^2 - |u*|^2), over four groups at the
PPE's positions:
- surface: the Dirichlet rows (P = 0) of the step's PPE;
- truncated: other particles whose first-moment matrix M has its smallest eigenvalue at most
  `free_surface.UMBRELLA_EIGENVALUE` (a support cut by the surface or a void);
- by_wall: the rest with a solid particle within the support;
- interior: the rest.
For an incompressible flow with P = 0 on its free surface the pressure's work over the whole fluid vanishes; what
the groups sum to is what the step's operators add. Used by `dam_break_energy.py --work`; a diagnostic.
"""
from __future__ import annotations

import math

import numpy as np

from pisph.free_surface import UMBRELLA_EIGENVALUE
from pisph.jit import njit
from pisph.kernels import kernel_derivative
from pisph.operators import symmetric_eigenvalues
from pisph.particles import FLUID

GROUPS = ("surface", "truncated", "by_wall", "interior")


@njit(cache=True)
def _moment_and_walls(offsets, indices, x, z, volume, kind, h, kernel, n):
    """(smallest eigenvalue of M, a solid within the support) of particles a < n."""
    smallest = np.ones(n)
    by_wall = np.zeros(n, np.bool_)
    for a in range(n):
        mxx = mxz = mzz = 0.0
        for k in range(offsets[a], offsets[a + 1]):
            b = indices[k]
            rx = x[a] - x[b]
            rz = z[a] - z[b]
            r = math.sqrt(rx * rx + rz * rz)
            if r == 0.0:
                continue
            dw = kernel_derivative(r, h, kernel) * volume[b] / r
            if dw != 0.0 and kind[b] != FLUID:
                by_wall[a] = True
            mxx -= dw * rx * rx
            mxz -= dw * rx * rz
            mzz -= dw * rz * rz
        smallest[a] = symmetric_eigenvalues(mxx, mxz, mzz)[1]
    return smallest, by_wall


class PressureWork:
    """Running sums of the pressure's work by group (J), over the owned particles of this rank."""

    def __init__(self, sim) -> None:
        self.totals = dict.fromkeys(GROUPS, 0.0)
        self.series: list[tuple[float, ...]] = []  # the totals after each step's correction
        proj = sim.projection
        correct, solve = proj.correct, proj._solve
        surface_of_step = [None]

        def solve_and_keep(p, nl, x, z, volume, coefficient, surface, *args):
            surface_of_step[0] = surface.copy()  # `_solve` is the PPE's alone (the correction solves its matrix again)
            return solve(p, nl, x, z, volume, coefficient, surface, *args)

        def correct_and_count(p, nl, x, z, pressure, u_star, w_star, volume, coefficient, dt, n):
            u_new, w_new = correct(p, nl, x, z, pressure, u_star, w_star, volume, coefficient, dt, n)
            gained = 0.5 * p.mass[:n] * (u_new ** 2 + w_new ** 2 - u_star[:n] ** 2 - w_star[:n] ** 2)
            smallest, by_wall = _moment_and_walls(nl.offsets, nl.indices, x, z, volume, p.kind, proj.h, proj.kernel, n)
            fluid = p.kind[:n] == FLUID
            surface = surface_of_step[0][:n]
            truncated = ~surface & (smallest <= UMBRELLA_EIGENVALUE)
            full = ~surface & ~truncated
            for name, group in zip(GROUPS, (surface, truncated, full & by_wall, full & ~by_wall)):
                self.totals[name] += float(gained[fluid & group].sum())
            self.series.append(tuple(self.totals.values()))
            return u_new, w_new

        proj._solve = solve_and_keep
        proj.correct = correct_and_count
        self._decomposition = sim.decomposition

    def series_sums(self) -> np.ndarray:
        """The totals after each step, summed over the ranks: (steps, len(GROUPS)) (collective)."""
        local = np.asarray(self.series, dtype=np.float64).reshape(-1, len(GROUPS))
        return self._decomposition.sum_each(local.ravel()).reshape(local.shape)
