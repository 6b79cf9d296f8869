"""One ISPH time step: the projection method of METHOD section 2 (Shao & Lo 2003).

  1. prediction    u* = u_n + (g + nu lap u_n) dt,  r* = r_n + u* dt              (Eq. 7-9)
  2. density       rho* = sum_b m_b W(r*_ab)                                       (Eq. 16)
  3. free surface  rho* < ratio rho0  ->  P = 0                                   (section 5.1)
  4. PPE           lap(P)/rho0 = S, S from `solver.ppe_source`                     (Eq. 10, 20)
  5. correction    u_{n+1} = u* - grad(P) dt / rho0                                (Eq. 11-12)
  6. positions     r_{n+1} = r_n + (u_{n+1} + u_n) dt / 2                           (Eq. 13)

Sources of the PPE (`solver.ppe_source`):

- "density_invariant" (the paper): S = (rho0 - rho*)/(rho0 dt^2).
- "divergence_free": S = div u* / dt (Cummins & Rudman 1999), followed, when
  `solver.density_correction` is on, by a second solve with the same operator that
  moves the particles (not their velocities) back to rho0:
  lap(Q)/rho0 = (rho0 - rho_{n+1})/(rho0 dt^2), r_{n+1} -= grad(Q) dt^2 / rho0
  (the two-step projection of Hu & Adams 2007). The density error then costs no
  kinetic energy, which the density-invariant source pays at every step.

Departures from the paper, each measured (see the issue notes):
- the wall condition is the Adami et al. (2012) extrapolation with an impact term
  (`wall_pressure.py`) instead of wall rows copied into dummies;
- fluid-solid pairs in rho* are taken g dt^2 apart (`operators.predicted_density`),
  so the one-step fall towards the floor is not counted twice;
- the PPE operators and the pressure gradient can be taken at the start-of-step positions
  instead of r* (`solver.ppe_positions`, `_operator_positions`): at r* the scheme damps
  waves at a rate that grows with dt (a solitary wave, A/d = 0.2, lost 12 % of its height over
  20 depths at dx = d/10 and 9.5 % at d/20, courant 0.2);
- the pressure gradient is the renormalised difference form by default
  ("corrected"); the paper's symmetric Eq. (17) is `solver.pressure_gradient =
  "symmetric"`. With our walls, the symmetric form lets the top layer of still
  water fall (it carries only about half of g) and blew up within 0.1 s.

Operators use rho0 for the densities of Eq. (17)-(20): the flow is incompressible,
and the summation density of a surface particle (about 0.76 rho0) is a kernel
truncation, not a density.
"""
from __future__ import annotations

import logging

import numpy as np

from . import operators
from .free_surface import detect_free_surface, open_umbrella, unanchored_clusters
from .kernels import SUPPORT_RADIUS, kernel_id
from .neighbours import NeighbourList, build_neighbour_list
from .particles import FIXED, FLUID, PADDLE, Particles
from .ppe_assembly import assemble_ppe_blocks
from .pressure_solve import INDEX_SAMPLE, PressureSolver
from .profiling import StageTimers
from .scene import Scene
from .wall_pressure import extrapolate_wall_pressure, wall_velocity, wall_weights

log = logging.getLogger(__name__)



class Projection:
    """The pressure-projection step of one scene; owns the PPE solver."""

    def __init__(self, scene: Scene, decomposition, timers: StageTimers) -> None:
        self.scene = scene
        self.decomposition = decomposition
        self.timers = timers
        self.kernel = kernel_id(scene.kernel)
        self.h = scene.h
        self.support = SUPPORT_RADIUS * self.h
        self.solver = PressureSolver(scene.solver.ksp_rtol, scene.solver.ksp_max_it,
                                     reuse_setup=scene.solver.amg_reuse, comm=decomposition.comm)
        self.solves = 0  # PPE solves so far, and their GMRES iterations together
        self.solve_iterations = 0
        self._closed = False  # no free surface this step: pressure fixed at one particle
        # the corrected Laplacian uses the corrected gradient's renormalisation, with its floor
        self._moment_floor = scene.solver.gradient_eigenvalue_floor if scene.solver.laplacian == "corrected" else -1.0

    def list_radius(self, max_speed: float, dt: float) -> float:
        """Neighbour-list radius: the support plus twice the distance the fastest particle can travel
        this step (both ends of a pair move)."""
        return self.support + 2.2 * (max_speed + self.scene.physics.gravity * dt) * dt + 1e-6 * self.h

    def _local(self, total: int, *owned_values: np.ndarray) -> list[np.ndarray]:
        """Values computed for the owned particles, extended to the halo from the owners (one exchange)."""
        extended = []
        for owned in owned_values:
            values = np.zeros(total, owned.dtype)
            values[:owned.shape[0]] = owned
            extended.append(values)
        self._exchange(*extended)
        return extended

    def _exchange(self, *arrays: np.ndarray) -> None:
        with self.timers.stage("halo_exchange"):
            self.decomposition.update_halo(*arrays)

    def _exchange_positions(self, p: Particles, *others: np.ndarray) -> None:
        with self.timers.stage("halo_exchange"):
            self.decomposition.update_halo_positions(p.x, p.z, *others)

    def advance(self, p: Particles, n: int, dt: float, max_speed: float) -> NeighbourList:
        """Advance the owned particles p[:n] by dt (p[n:] is the halo); returns the step's neighbour
        list, valid at r_{n+1}, with the halo's positions and velocities refreshed."""
        sc = self.scene
        g, rho0 = sc.physics.gravity, sc.physics.rho0
        total = len(p)
        fluid = p.kind == FLUID
        rho_ref = np.full(total, rho0)
        with self.timers.stage("neighbours"):
            nl = build_neighbour_list(p.x, p.z, self.list_radius(max_speed, dt))
        anchor = (p.x.copy(), p.z.copy())

        with self.timers.stage("operators"):
            u_wall, w_wall = wall_velocity(nl.offsets, nl.indices, p.x, p.z, p.u, p.w, p.kind, self.h, self.kernel)
            ax, az = operators.viscous_acceleration(nl.offsets, nl.indices, p.x, p.z, u_wall, w_wall, p.mass, rho_ref,
                                                    p.kind, sc.physics.nu, self.h, self.kernel, n)
            ax += sc.physics.body_force
        ax, az = self._local(total, ax, az)
        u_star = np.where(fluid, p.u + ax * dt, p.u)
        w_star = np.where(fluid, p.w + (az - g) * dt, p.w)
        with self.timers.stage("operators"):
            x_star = p.x + u_star * dt
            z_star = p.z + w_star * dt
            nl = self.cover(nl, anchor, x_star, z_star)
            rho_star = operators.predicted_density(nl.offsets, nl.indices, x_star, z_star, p.mass, p.kind, self.h,
                                                   self.kernel, n, g * dt * dt)
            surface = detect_free_surface(rho_star, p.kind[:n], rho0, sc.solver.free_surface_ratio)
            if sc.solver.free_surface_detection == "density_or_umbrella":
                surface |= open_umbrella(nl.offsets, nl.indices, x_star, z_star, p.mass, rho0, p.kind, self.h,
                                         self.kernel, n)
            if sc.solver.ppe_source == "density_invariant":
                # solver.density_relaxation (alpha): the paper's Eq. (10) is alpha = 1. Under a free surface the
                # step grows a second-layer creep (`pisph.stability`; README, known limits): per step by about
                # alpha |lambda| against gravity's ~g dt^2 / dx, so alpha < 1 slows it (h = 1.3 dx, flume scheme,
                # courant 0.2: 1.28 % per step at 1, 0.91 % at 0.75, 0.36 % at 0.5) but does not remove it
                # (courant 0.1, alpha 0.5: 1.1 %); h = 1.25 dx does. Kicked periodic 1 m tank, largest speed at
                # 5 s, courant 0.2: alpha 1: 0.054 m/s, 0.5: 4.4e-4. In the flume (0.5, d/20): A/d = 0.2
                # unchanged (crest 1.012 A, 2.0 % over 20 d), A/d = 0.45 1.13 A at 5 d, ~1.0 A from 10 d on; a
                # 9 s run at d/10 sent a particle through the floor at the stopped piston's foot (8.5 s).
                source = sc.solver.density_relaxation * (rho0 - rho_star) / (rho0 * dt * dt)
            else:
                source = operators.velocity_divergence(nl.offsets, nl.indices, x_star, z_star, u_star, w_star, p.mass,
                                                       rho_ref, p.kind, self.h, self.kernel, n) / dt
            source = self._closed_domain(surface, source, p, n)
        rho_star, surface = self._local(total, rho_star, surface)
        xg, zg = self._operator_positions(p, nl, anchor, x_star, z_star, u_star, w_star, dt, n)
        nl = self.cover(nl, anchor, xg, zg)
        with self.timers.stage("operators"):
            spray = unanchored_clusters(nl.offsets, nl.indices, xg, zg, p.kind, surface, self.support, n)
        [surface] = self._local(total, surface[:n] | spray)
        with self.timers.stage("operators"):
            wall_u, normal_x, normal_z, impact = self._piston_foot(p, self._impact_weights(p, surface))
            weight_sum, wall_constant = wall_weights(nl.offsets, nl.indices, xg, zg, wall_u, p.w, p.kind,
                                                     normal_x, normal_z, rho0, g, dt, self.h, self.kernel, impact)

        pressure = self._solve(p, nl, xg, zg, rho_ref, surface, source, weight_sum, wall_constant, p.p, n)

        with self.timers.stage("operators"):
            extrapolate_wall_pressure(nl.offsets, nl.indices, xg, zg, p.kind, pressure, weight_sum,
                                      wall_constant, self.h, self.kernel)
            gx, gz = self._gradient(p, nl, xg, zg, pressure, rho_star, rho_ref, n)
            u_new = np.where(fluid[:n], u_star[:n] - gx * dt, p.u[:n])
            w_new = np.where(fluid[:n], w_star[:n] - gz * dt, p.w[:n])
            if sc.solver.position_update == "trapezoid":  # Eq. (13)
                step_u, step_w = 0.5 * (u_new + p.u[:n]), 0.5 * (w_new + p.w[:n])
            else:  # r_{n+1} = r_n + u_{n+1} dt = r* - grad(P) dt^2 / rho0: where the PPE put the particles
                step_u, step_w = u_new, w_new
            p.x[:n] = np.where(fluid[:n], p.x[:n] + step_u * dt, p.x[:n])
            p.z[:n] = np.where(fluid[:n], p.z[:n] + step_w * dt, p.z[:n])
            p.u[:n], p.w[:n] = u_new, w_new
            p.p, p.rho, p.free_surface = pressure, rho_star, surface
        self._exchange_positions(p, p.u, p.w)
        nl = self.cover(nl, anchor, p.x, p.z)
        if sc.solver.ppe_source == "divergence_free" and sc.solver.density_correction:
            self._correct_density(p, nl, n, dt, surface, rho_ref)
            nl = self.cover(nl, anchor, p.x, p.z)
        return nl

    def _operator_positions(self, p, nl, anchor, x_star, z_star, u_star, w_star, dt, n):
        """Positions of the PPE matrix, the wall pressure and the pressure gradient (`solver.ppe_positions`).

        The source always reads rho* at r* = r_n + u* dt. With the operators at r* too ("predicted",
        the paper), the free surface the PPE sees has already moved by the step's own velocity: the
        pressure under a wave answers the elevation eta_n + w_n dt, so u_{n+1} = u_n - g dt d_x eta_n
        + g d dt^2 d_xx u_n in shallow water, a damping of rate omega^2 dt / 2 for a wave of frequency
        omega (backward-Euler-like: |amplification| = sqrt(1 - (omega dt)^2) per step). Measured:
        a solitary wave (A/d = 0.2, dx = d/10) lost 7.5 / 12 / 15 % of its height over 20 d at
        courant 0.1 / 0.2 / 0.4 (dt 3.6 / 7.3 / 14.6 ms; more than linear in dt at small dt, less
        at large), and 9.5 % at d/20 with dt 5.1 ms. At r_n ("start") the step is symplectic
        Euler with the projected update (no damping: 2.0 % over 20 d, and 1.6 % at d/20), but
        nothing damps particle-scale noise either (with the trapezoid update, which then amplifies
        every wave and is refused, still water 5 m x 0.1 m at dx = 0.01 failed at 4.7 s; with the
        projected update its largest speed at 3 s is 4.2e-4 m/s in a 1 m tank against 2e-4 with
        the paper's scheme). "filtered" evaluates at r_n + beta (u* - <u*>) dt, <u*> the Shepard
        (1968) kernel average of u*: the smooth (wave) part of the motion is taken at r_n,
        the particle-scale rest beta times as implicitly as the paper does. Measured with beta = 2
        (`solver.noise_damping`): 2.9 % decay over 20 d at d/10, 1.8 % at d/20, and still water
        quieter than with "predicted" over 3 s (9.3e-5 m/s); beta = 4 made A/d = 0.45 worse.
        Solid particles stay at r_n."""
        choice = self.scene.solver.ppe_positions
        if choice == "predicted":
            return x_star, z_star
        if choice == "start":
            return anchor
        fluid = p.kind == FLUID
        with self.timers.stage("operators"):
            mean_u, mean_w = operators.shepard_velocity(nl.offsets, nl.indices, anchor[0], anchor[1], u_star, w_star,
                                                        p.kind, self.h, self.kernel, n)
        total = len(p)
        mean_u, mean_w = self._local(total, mean_u, mean_w)
        beta_dt = self.scene.solver.noise_damping * dt
        return (np.where(fluid, anchor[0] + beta_dt * (u_star - mean_u), anchor[0]),
                np.where(fluid, anchor[1] + beta_dt * (w_star - mean_w), anchor[1]))

    def _piston_foot(self, p: Particles, impact: np.ndarray):
        """Velocity, normal and impact weight of the solid particles for the wall pressure, with the floor
        under the piston taken as part of the piston (`wall_pressure.wall_weights`).

        The piston slides over the floor, so the solid next to the fluid in its foot corner is the
        piston face above the floor line and the floor particles behind that face below it. Those
        floor particles carried the fixed floor's condition (normal +z, at rest, no impact term), so
        the pressure they extrapolated knew nothing of the horizontal pressure gradient with which
        the piston accelerates the fluid (rho0 (U - u_f)/dt per unit distance): the corner particle
        saw the piston's pressure above-left and a lower one below-left, was pushed down and forward,
        and the first columns curled at the foot (A/d = 0.45: from t = 0.45 s). Here every solid
        particle that is not a piston particle but lies below the piston's lowest particle and
        behind its face takes the piston's condition: its velocity, normal +x and impact weight 1,
        so the pressure field of the piston is continued into the solid under its foot.
        Arrays are new (the particles' own fields are not changed)."""
        paddle = p.body == PADDLE
        if not paddle.any():
            return p.u, p.normal_x, p.normal_z, impact
        half = 0.5 * self.scene.dx
        face = float(p.x[paddle].max()) + half
        foot = float(p.z[paddle].min()) - half
        under = (p.kind != FLUID) & ~paddle & (p.x < face) & (p.z < foot)
        if not under.any():
            return p.u, p.normal_x, p.normal_z, impact
        piston_u = float(p.u[paddle][0])
        return (np.where(under, piston_u, p.u), np.where(under, 1.0, p.normal_x), np.where(under, 0.0, p.normal_z),
                np.where(under, 1.0, impact))

    def _impact_weights(self, p: Particles, surface: np.ndarray) -> np.ndarray:
        """Weights of the impact term in the wall pressure, per wall and per fluid particle: a pair counts
        the larger of its two (`wall_pressure.wall_weights`; `solver.wall_impact` overrides them all).

        The divergence-free source needs the term for every pair: nothing else keeps fluid out of a
        wall. The density-invariant source answers an interior particle's approach to a fixed wall
        through rho* already, and counting it twice made still water in a shallow flume grow a long
        wave from the side wall (kinetic energy x300 in 2.3 s, dx = d/10). There the weight is 1
        - for surface particles: they have P = 0 and no density condition, so nothing else keeps
          them out of a wall (without it they were thrown off a piston at 2-3 times its speed);
        - for the particles of a moving body (the piston), over the whole run: with rho* alone, or
          with the term faded out as the piston stops, fluid walked into it or through the floor
          at its foot (t = 1.2-2.4 s in `solitary_flat`, A/d = 0.2, dx = d/20); and 0 for the others.
        """
        sc = self.scene.solver
        if sc.wall_impact >= 0:
            return np.full(len(p), sc.wall_impact)
        if sc.ppe_source == "divergence_free":
            return np.ones(len(p))
        weights = surface.astype(np.float64)
        weights[p.body != FIXED] = 1.0  # moving walls: the piston, an absorbing end wall
        return weights

    def _closed_domain(self, surface: np.ndarray, source: np.ndarray, p: Particles, n: int) -> np.ndarray:
        """A closed domain (no free surface) fixes the pressure only up to a constant, and its PPE has
        a solution only if the sources add up to nothing. Then the mean source is removed and the
        fluid particle with the smallest gid is given P = 0 (`surface` is set there, in place)."""
        self._closed = self.decomposition.sum(int(surface.sum())) == 0
        if not self._closed:
            return source
        return self._compatible(source, p, n, surface)

    def _compatible(self, source: np.ndarray, p: Particles, n: int, surface: np.ndarray) -> np.ndarray:
        fluid = np.flatnonzero(p.kind[:n] == FLUID)
        total = self.decomposition.sum(float(source[fluid].sum()))
        count = self.decomposition.sum(int(fluid.size))
        source = source.copy()
        source[fluid] -= total / max(count, 1)
        mine = int(p.gid[fluid].min()) if fluid.size else np.iinfo(np.int64).max
        if mine == self.decomposition.min(mine):
            surface[fluid[np.argmin(p.gid[fluid])]] = True
        return source

    def _correct_density(self, p: Particles, nl: NeighbourList, n: int, dt: float, surface, rho_ref) -> None:
        """Second solve of the two-step projection: move fluid particles towards rho = rho0."""
        rho0 = self.scene.physics.rho0
        with self.timers.stage("operators"):
            rho_new = operators.predicted_density(nl.offsets, nl.indices, p.x, p.z, p.mass, p.kind, self.h,
                                                  self.kernel, n, 0.0)
            source = (rho0 - rho_new) / (rho0 * dt * dt)
            if self._closed:
                source = self._compatible(source, p, n, surface)
            # Zero-gradient walls: the correction moves particles, it carries no gravity or impact.
            weight_sum, wall_constant = wall_weights(nl.offsets, nl.indices, p.x, p.z, p.u, p.w, p.kind, p.normal_x,
                                                     p.normal_z, rho0, 0.0, dt, self.h, self.kernel,
                                                     np.zeros(len(p)))
        q = self._solve(p, nl, p.x, p.z, rho_ref, surface, source, weight_sum, wall_constant, None, n)
        with self.timers.stage("operators"):
            extrapolate_wall_pressure(nl.offsets, nl.indices, p.x, p.z, p.kind, q, weight_sum, wall_constant, self.h,
                                      self.kernel)
            gx, gz = self._gradient(p, nl, p.x, p.z, q, p.rho, rho_ref, n)
            fluid = p.kind[:n] == FLUID
            p.x[:n] = np.where(fluid, p.x[:n] - gx * dt * dt, p.x[:n])
            p.z[:n] = np.where(fluid, p.z[:n] - gz * dt * dt, p.z[:n])
        self._exchange_positions(p)

    def _gradient(self, p, nl, x, z, pressure, rho_star, rho_ref, n):
        if self.scene.solver.pressure_gradient == "symmetric":
            return operators.pressure_gradient(nl.offsets, nl.indices, x, z, pressure, p.mass,
                                               np.where(p.kind == FLUID, rho_star, self.scene.physics.rho0), p.kind,
                                               self.h, self.kernel, n)
        return operators.pressure_gradient_corrected(nl.offsets, nl.indices, x, z, pressure, p.mass, rho_ref, p.kind,
                                                     self.h, self.kernel, n,
                                                     self.scene.solver.gradient_eigenvalue_floor)

    def _solve(self, p, nl, x, z, rho_ref, surface, source, weight_sum, wall_constant, guess, n) -> np.ndarray:
        """Assemble and solve the PPE for the owned fluid particles; pressure of the owned and halo
        fluid particles (solid pressures are left at 0, for `extrapolate_wall_pressure`)."""
        total = len(p)
        with self.timers.stage("ppe_assembly"):
            unknown = np.flatnonzero(p.kind[:n] == FLUID)
            offset = self.decomposition.row_offset(unknown.size)
            row_of = np.full(total, -1, np.int64)
            row_of[unknown] = offset + np.arange(unknown.size)
        self._exchange(row_of, weight_sum, wall_constant)  # the wall condition of the halo's solids too
        with self.timers.stage("ppe_assembly"):
            diagonal, off, rhs = assemble_ppe_blocks(nl.offsets, nl.indices, x, z, p.mass, rho_ref, p.kind, surface,
                                                     row_of, weight_sum, wall_constant, source, unknown, self.h,
                                                     self.kernel, self._moment_floor, offset, INDEX_SAMPLE)
        initial = guess[unknown] if guess is not None else np.zeros(unknown.size)
        solution, stats = self.solver.solve(diagonal, off, rhs, initial)
        self.timers.add("ppe_assembly", stats.matrix_seconds)
        self.timers.add("amg_setup", stats.setup_seconds)
        self.timers.add("krylov_solve", stats.solve_seconds)
        self.solves += 1
        self.solve_iterations += stats.iterations
        pressure = np.zeros(total)
        pressure[unknown] = np.where(surface[unknown], 0.0, solution)
        self._exchange(pressure)
        return pressure

    def cover(self, nl: NeighbourList, anchor, x, z) -> NeighbourList:
        """`nl` if it still holds every pair within the support at positions (x, z), else a new list.

        Every list of a step is built at the step's start positions `anchor` (its radius covers the
        largest displacement from them), so one test, displacement from `anchor`, holds for all of
        them; a list built at (x, z) would not cover later positions measured from `anchor`."""
        moved = float(np.sqrt(np.max((x - anchor[0]) ** 2 + (z - anchor[1]) ** 2))) if x.size else 0.0
        moved = self.decomposition.max(moved)
        if 2.0 * moved <= nl.radius - self.support:
            return nl
        log.debug("particles moved %.3g, beyond the skin; rebuilding the neighbour list", moved)
        with self.timers.stage("neighbours"):
            return build_neighbour_list(anchor[0], anchor[1], self.support + 2.2 * moved)

    def destroy(self) -> None:
        self.solver.destroy()
