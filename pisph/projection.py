"""One ISPH time step: the projection method of METHOD section 2 (Shao & Lo 2003), stage by stage.

  predict        u* = u_n + (g + nu lap u_n + f) dt,  r* = r_n + u* dt                  (Eq. 7-9)
  noise filter   u* -= eps (u* - <u*>), <u*> the local linear fit of u*                 (`filter_noise`)
  porous drag    in a porous zone u* -> u*/(1 + dt a), c -> c/(1 + dt a)                 (Eq. 4, `porous_drag.py`)
  free surface   rho < ratio rho0 (or an open umbrella) -> P = 0 on the particle, or dx/2 beyond it (`known_pressure`):
                 at the PPE's positions, at r* for Eq. 10's source
  PPE source     S = alpha (rho0 - rho*)/(rho0 dt^2), or S = div u* / dt                 (Eq. 10)
  wall condition P_s of every solid particle from the fluid around it                    (`wall_pressure.py`)
  solve          div(c grad P) = S, c = 1/rho0                                           (Eq. 20, `pressure_solve.py`)
  interface      P of the band along a porous zone's edge Shepard-averaged        (section 5.5, `porous_interface.py`)
  correct        u_{n+1} = u* - c grad(P) dt                                              (Eq. 11-12)
  move           r_{n+1} = r_n + (u_{n+1} + u_n) dt / 2, or r_n + u_{n+1} dt              (Eq. 13)
  bodies         the piston and the absorbing wall to r_{n+1} with the fluid                (`move_bodies`)
  density        (divergence-free schemes) a second solve moves the particles back to rho0 (Hu & Adams 2007), to
                 the cut lattice's summation density in the skin under a surface (`free_surface.skin_density`)

Which variant of each stage runs is the scene's scheme (`schemes.py`), fixed at construction. The PPE and
the gradient take the particle volume V = m/rho0 and the coefficient c as separate arrays, so a
variable coefficient (a point-implicit drag) needs no new kernel.

Departures from the paper, each with its test:
- the wall condition is the Adami et al. (2012) extrapolation with an impact term (`wall_pressure.py`);
- fluid-solid pairs in rho* are taken g dt^2 apart (`operators.predicted_density`), so the one-step fall
  towards the floor is not counted twice;
- the pressure gradient is the renormalised difference form (`operators.pressure_gradient_corrected`);
- operators use rho0 for the densities of Eq. (17)-(20): the flow is incompressible, and the summation
  density of a surface particle (about 0.76 rho0) is a kernel truncation, not a density.
"""
from __future__ import annotations

import logging

import numpy as np

from . import operators
from .fluid_updates import fluid_update, fluid_update_in_place, largest_excess, particle_skins
from .free_surface import (detect_free_surface, skin_density, truncated_lattice_density, unanchored_clusters,
                           unsupported)
from .kernels import SUPPORT_RADIUS, kernel_id
from .neighbours import NeighbourList, block_spread, build_neighbour_list, within
from .geometry import open_region
from .particles import FIXED, FLUID, Particles
from .porous_drag import PorousDrag
from .porous_interface import InterfaceTreatment
from .ppe_assembly import assemble_ppe_blocks, coefficient_jump_flux
from .predicted_pass import predicted_pass
from .pressure_solve import INDEX_SAMPLE, PressureSolver
from .profiling import StageTimers
from .scene import Scene
from .wall_pressure import extrapolate_wall_pressure, wall_velocity, wall_weights

log = logging.getLogger(__name__)
_ZERO = np.zeros(1)  # the offset of an update that has none (`fluid_updates.fluid_update`)
# The density correction's list is cut CORRECTION_ROOM dx beyond the support: where the correction moves no particle
# by more than half of it (c grad Q dt^2, a share of dx like the density error's), the list holds the shift's pairs
# after it (`Projection.advance`; docs/validation.md, "The cost of a step")
CORRECTION_ROOM = 0.06


class Projection:
    """The pressure-projection step of one scene; owns the PPE solver."""

    def __init__(self, scene: Scene, decomposition, timers: StageTimers, bodies=()) -> None:
        self.scene = scene
        self.scheme = scheme = scene.numerics
        self.decomposition = decomposition
        self.timers = timers
        self.bodies = list(bodies)
        self.kernel = kernel_id(scene.kernel)
        self.h = scene.h
        self.support = SUPPORT_RADIUS * self.h
        self.solver = PressureSolver(scheme.ksp_rtol, scheme.ksp_max_it, reuse_setup=scheme.amg_reuse,
                                     comm=decomposition.comm)
        self.solves = 0  # PPE solves so far, and their GMRES iterations together
        self.solve_iterations = 0
        self.rebuilds = 0  # neighbour lists searched again within a step (`cover`)
        self._closed = False  # no free surface this step: pressure fixed at one particle
        self._skin_table = truncated_lattice_density(self.h, scene.dx, self.kernel)  # `correct_density`
        self._rows = None  # the step's PPE unknowns, which rows are P = 0 and which are surface rows (`_solve`)
        # how far beyond a surface particle P = 0 is put (`known_pressure`)
        self._surface_depth = 0.5 * scene.dx if scheme.surface_condition == "robin" else 0.0
        # the corrected Laplacian uses the corrected gradient's renormalisation, with its floor
        self._moment_floor = scheme.gradient_floor if scheme.laplacian == "corrected" else -1.0
        self._source = (self.density_invariant_source if scheme.ppe_source == "density_invariant"
                        else self.divergence_free_source)
        self._positions = {"predicted": self.predicted_positions, "start": self.start_positions,
                           "filtered": self.filtered_positions}[scheme.operator_positions]
        # porous stages, only where the scene has zones
        self.drag = PorousDrag(scene) if scene.porous else None
        self._factor = None  # the step's 1/(1 + dt a) with porous zones
        self._prediction = None  # the step's u*, w* before the drag
        # the divergence-free source in the flux form of the variable-coefficient matrix
        # (`porous_divergence_free_source`)
        self._jump_source = bool(scene.porous) and scheme.ppe_source == "divergence_free"
        if self._jump_source:
            self._source = self.porous_divergence_free_source
        # The density, the surface and the divergence are taken where the PPE is, except for the density-invariant
        # source, which is the density the predicted step gives: at r* (`advance`).
        self._density_at_star = scheme.operator_positions == "predicted" or scheme.ppe_source == "density_invariant"
        self.interface = (InterfaceTreatment(scene, open_region(scene))
                          if scene.porous and scene.porous.interface_treatment else None)

    def list_radius(self, max_speed: float, dt: float) -> float:
        """Neighbour-list radius: the support plus twice the distance the fastest particle can travel
        this step (both ends of a pair move), plus rho*'s solid lift g dt^2 (`advance`)."""
        g = self.scene.physics.gravity
        return self.support + 2.2 * (max_speed + g * dt) * dt + g * dt * dt + 1e-6 * self.h

    def skins(self, p: Particles, max_speed: float, dt: float) -> np.ndarray:
        """Each particle's skin: the distance it may travel from r_n to any position of the step, at most half
        the skin of `list_radius` (whose cells the list keeps). It moves u* dt, |u*| <= |u| + 2 g dt (a net
        acceleration up to twice gravity), and the filtered positions add beta (u* - <u*>) dt, bounded by the spread
        of the velocity over the 3 x 3 cells around it (`neighbours.block_spread`; the local fit <u*> lies within
        the spread of the velocities it fits but where it extrapolates) plus g dt for the neighbours' different
        accelerations; then the
        solid lift g dt^2 and 0.01 dx for the density correction. Velocities 10 % over; a particle that travels
        further makes `cover` search again (tests/test_neighbours.py)."""
        g = self.scene.physics.gravity
        radius = self.list_radius(max_speed, dt)
        beta = self.scheme.noise_damping if self.scheme.operator_positions == "filtered" else 0.0
        spread = block_spread(p.x, p.z, radius, p.u, p.w) if beta > 0.0 else _ZERO
        return particle_skins(p.u, p.w, spread, beta, 2.0 * g * dt, g * dt, g * dt * dt, 0.01 * self.scene.dx, dt,
                              0.5 * (radius - self.support))

    # -- the step ---------------------------------------------------------------------
    def advance(self, p: Particles, n: int, dt: float, max_speed: float, time: float) -> NeighbourList:
        """Advance the owned particles p[:n] by dt from `time` (p[n:] is the halo); returns a neighbour list that
        holds every pair within the support at r_{n+1} (the step's list with its skin, or the density correction's
        cut of it), with the halo's positions and velocities refreshed."""
        total = len(p)
        rho0 = self.scene.physics.rho0
        volume = p.mass / rho0
        coefficient = np.full(total, 1.0 / rho0)
        with self.timers.stage("neighbours"):
            nl = build_neighbour_list(p.x, p.z, self.list_radius(max_speed, dt), self.skins(p, max_speed, dt),
                                      self.support)
        anchor = (p.x.copy(), p.z.copy())
        near_n = self.near(nl, *anchor)
        u_star, w_star = self.predict(p, near_n, n, dt)
        if self.drag is not None:
            self.drag.locate(p)  # every particle's zone from its position, for the filter and the drag
        if self.scheme.noise_filter is not None:
            u_star, w_star = self.filter_noise(p, near_n, u_star, w_star, n)
        if self.drag is not None:
            u_star, w_star, coefficient = self.porous_drag(p, dt, u_star, w_star, coefficient)
        x_star, z_star = p.x + u_star * dt, p.z + w_star * dt
        xg, zg = self._positions(p, near_n, anchor, x_star, z_star, u_star, w_star, dt, n)
        # Where the density pass is (`_density_at_star`): at r* it takes a solid lift = g dt^2 further in z
        # (`operators.predicted_density`), so a solid above a fluid particle counts from up to lift beyond the support.
        # The lists are shared where the positions are (the identity tells; a copy would only cost one more cut).
        xd, zd = (x_star, z_star) if self._density_at_star else (xg, zg)
        lift = self.scene.physics.gravity * dt * dt if self._density_at_star else 0.0
        nl = self.cover(nl, anchor, xd, zd, margin=lift)
        near_d = near_n if xd is anchor[0] else self.near(nl, xd, zd, margin=lift)
        if xg is xd:
            near_g = near_d
        else:
            nl = self.cover(nl, anchor, xg, zg)
            near_g = near_n if xg is anchor[0] else self.near(nl, xg, zg)
        with self.timers.stage("operators"):
            rho, divergence, umbrella_open = self.density_pass(p, near_d, xd, zd, u_star, w_star, n, lift)
            surface = self.free_surface(p, rho, umbrella_open, n)
            source = self._source(rho, divergence, dt, n)
            if self._jump_source:
                source = source - self.coefficient_jump_source(p, near_g, xg, zg, u_star, w_star, volume, coefficient,
                                                               dt, n)
            source = self._closed_domain(surface, source, p, n)
        rho, surface = self._local(total, rho, surface)
        with self.timers.stage("operators"):
            spray = unanchored_clusters(near_g.offsets, near_g.indices, xg, zg, p.kind, surface, self.support, n)
        if self._surface_depth > 0.0:  # the spray keeps P = 0 (`known_pressure`)
            surface, spray = self._local(total, surface[:n] | spray, spray)
        else:
            [surface] = self._local(total, surface[:n] | spray)
        surface, film = self.films(p, near_g, xg, zg, surface, n)
        known = self.known_pressure(surface, film, spray)
        outward = self.outward(p, near_g, xg, zg, volume, surface & ~known, n)
        with self.timers.stage("operators"):
            weight_sum, wall_constant = self.wall_condition(p, near_g, xg, zg, surface, film, dt)
        pressure = self._solve(p, near_g, xg, zg, volume, coefficient, surface, known, outward, source, weight_sum,
                               wall_constant, p.p, n)
        if self.interface is not None:
            pressure = self.interface_pressure(p, near_g, xg, zg, pressure, surface, volume, weight_sum, wall_constant,
                                               n)
        with self.timers.stage("operators"):
            extrapolate_wall_pressure(near_g.offsets, near_g.indices, xg, zg, p.kind, pressure, weight_sum,
                                      wall_constant, self.h, self.kernel)
            u_new, w_new = self.correct(p, near_g, xg, zg, pressure, u_star, w_star, volume, coefficient, dt, n)
            self.move(p, n, u_new, w_new, dt)
            p.p, p.rho, p.free_surface = pressure, rho, surface
        self.move_bodies(p, n, time, dt)
        self._exchange_positions(p, p.u, p.w)
        nl = self.cover(nl, anchor, p.x, p.z)
        if self.scheme.ppe_source != "divergence_free":
            return nl
        # The correction's cut, CORRECTION_ROOM beyond the support, is the shift's list too: nl covers the
        # support here (the room may lack pairs, which the correction does not read), and if nl still covers
        # the corrected positions and no particle moved more than half the room, the cut holds every pair of nl
        # within the support there.
        room = min(CORRECTION_ROOM * self.scene.dx, nl.radius - self.support)  # the list's radius bounds the cut
        near = self.near(nl, p.x, p.z, margin=room)
        before = (p.x.copy(), p.z.copy())
        self.correct_density(p, near, n, dt, surface, volume, coefficient)
        covered = self.cover(nl, anchor, p.x, p.z)
        return near if covered is nl and self._within_room(p, before, room) else covered

    def _within_room(self, p: Particles, before, room: float) -> bool:
        """Whether no particle (owned or halo, on any rank) moved more than room / 2 from `before`: a pair within the
        support now was then within the support plus room at `before`."""
        excess = largest_excess(p.x, p.z, before[0], before[1], 0.0, np.full(len(p), 0.5 * room))
        return self.decomposition.max(excess) <= 0.0

    def near(self, nl: NeighbourList, x: np.ndarray, z: np.ndarray, margin: float = 0.0) -> NeighbourList:
        """The pairs of the step's list closer than the kernel support (plus `margin`) at (x, z)
        (`neighbours.within`); `nl` must cover them (`cover` with the same margin)."""
        with self.timers.stage("neighbours"):
            return within(nl, x, z, self.support + margin)

    def predict(self, p: Particles, nl: NeighbourList, n: int, dt: float):
        """u* = u_n + (nu lap u_n + f - g e_z) dt for fluid particles (Eq. 7-9; Eq. 19 with the no-slip
        wall velocities of `wall_pressure.wall_velocity`); solids keep their velocity."""
        physics = self.scene.physics
        with self.timers.stage("operators"):
            u_wall, w_wall = wall_velocity(nl.offsets, nl.indices, p.x, p.z, p.u, p.w, p.kind, self.h, self.kernel)
            ax, az = operators.viscous_acceleration(nl.offsets, nl.indices, p.x, p.z, u_wall, w_wall, p.mass,
                                                    np.full(len(p), physics.rho0), p.kind, physics.nu, self.h,
                                                    self.kernel, n)
            ax += physics.body_force
        ax, az = self._local(len(p), ax, az)
        return (fluid_update(p.kind, p.u, dt, ax, _ZERO, p.u),
                fluid_update(p.kind, p.w, dt, az, np.array([physics.gravity]), p.w))

    def filter_noise(self, p: Particles, nl: NeighbourList, u_star, w_star, n: int):
        """u* -= eps (u* - <u*>) for the fluid (eps = noise_filter), <u*> the local linear fit of u* at r_n
        (`local_fit`). The PPE answers particle-scale divergence with a particle-scale pressure whose kick each step
        the compact Laplacian does not take back; the filter takes a share of that velocity a step
        (tests/test_dam_break.py). A linear flow passes untouched, under the free surface too, and clear water
        is not averaged with the slow water of a porous zone: a Shepard average did both, a viscosity that
        damped the wave over the porous bed (tests/test_porous_bed.py). Before the projection, so that the
        corrected velocity still carries the particle-scale motion that orders the particles (after it, a
        surface mode grows: tests/test_stability.py)."""
        mean_u, mean_w = self._fit = self.local_fit(p, nl, u_star, w_star, n)
        eps = self.scheme.noise_filter
        return (fluid_update(p.kind, u_star, -eps, u_star, mean_u, u_star),
                fluid_update(p.kind, w_star, -eps, w_star, mean_w, w_star))

    def local_fit(self, p: Particles, nl: NeighbourList, u_star, w_star, n: int):
        """<u*>, the local linear fit of u* at r_n over the fluid neighbours in the same porous zone or the same
        clear water (`operators.linear_fit_velocity`), owned and halo particles."""
        with self.timers.stage("operators"):
            mean_u, mean_w = operators.linear_fit_velocity(nl.offsets, nl.indices, p.x, p.z, u_star, w_star, p.kind,
                                                           p.zone, self.h, self.kernel, n)
        return self._local(len(p), mean_u, mean_w)

    def porous_drag(self, p: Particles, dt: float, u_star, w_star, coefficient):
        """In a porous zone: u* -> u*/(1 + dt a) and c -> c/(1 + dt a), a the Darcy-Forchheimer drag at |u_n|
        (Eq. 4, point-implicit; `porous_drag.py`), p.zone located this step (`advance`)."""
        self._factor = factor = self.drag.implicit_factor(p, dt)
        self._prediction = (u_star, w_star)
        if self.scheme.noise_filter is not None:  # the filtered positions' fit, of u* as the drag leaves it
            self._fit = (self._fit[0] * factor, self._fit[1] * factor)
        return u_star * factor, w_star * factor, coefficient * factor

    def interface_pressure(self, p, nl, x, z, pressure, surface, volume, weight_sum, wall_constant, n):
        """P of the band along the porous interface replaced by its Shepard average over the band
        (`porous_interface.py`), with each neighbour's pressure carried to the particle by the particle's
        corrected gradient (walls from the wall condition); the halo's band pressures refreshed."""
        with self.timers.stage("operators"):
            band = self.interface.band(x, z, p.kind)
            extrapolate_wall_pressure(nl.offsets, nl.indices, x, z, p.kind, pressure, weight_sum, wall_constant,
                                      self.h, self.kernel)
            gx, gz = operators.corrected_gradient_where(nl.offsets, nl.indices, x, z, pressure, volume, band,
                                                        self.h, self.kernel, n, self.scheme.gradient_floor)
            smoothed = self.interface.smooth(nl, x, z, pressure, gx, gz, band, surface, self.h, self.kernel, n)
        [pressure] = self._local(len(p), smoothed)
        return pressure

    def films(self, p, nl, x, z, surface, n):
        """(surface, film) of owned and halo particles: a fluid particle with no interior fluid neighbour within the
        support (a film on a wall, a droplet; `free_surface.unsupported`) is a surface particle, P = 0, and a film
        particle, in free fall: the wall condition takes no hydrostatic term from it."""
        total = len(p)
        with self.timers.stage("operators"):
            lonely = unsupported(nl.offsets, nl.indices, x, z, p.kind, surface, self.support, n)
        [surface] = self._local(total, surface[:n] | lonely)
        with self.timers.stage("operators"):
            film = surface[:n] & unsupported(nl.offsets, nl.indices, x, z, p.kind, surface, self.support, n)
        [film] = self._local(total, film)
        return surface, film

    def known_pressure(self, surface, film, spray):
        """The particles whose pressure is 0 and not solved for: every surface particle under the "dirichlet"
        surface condition (and the one fixed in a closed domain), else the films and the spray (in free fall). The
        "robin" condition puts P = 0 half a spacing beyond the other surface particles (`ppe_assembly._surface_row`):
        P = 0 on the particles is P = 0 about dx/2 inside the water, a first-order error that the collapse of a
        column gains energy from (docs/validation.md, "The surface condition")."""
        if self._surface_depth == 0.0 or self._closed:  # "dirichlet"
            return surface
        return film | spray

    def outward(self, p, nl, x, z, volume, mask, n):
        """The outward direction of the surface rows (`ppe_assembly._surface_row`): -grad P of the last step's
        pressure at (x, z) where mask, the direction of the surface's normal (P is constant along a free surface),
        also where the surface meets a wall; (0, 0) elsewhere, and where P has no gradient yet, for the kernel's."""
        if self._surface_depth == 0.0:
            return _ZERO, _ZERO
        with self.timers.stage("operators"):
            gx, gz = operators.corrected_gradient_where(nl.offsets, nl.indices, x, z, p.p, volume, mask, self.h,
                                                        self.kernel, n, self.scheme.gradient_floor)
        return -gx, -gz

    def density_pass(self, p, nl, x, z, u_star, w_star, n, lift):
        """(rho, div u*, umbrella-open) at (x, z) in one pass over the pairs (`predicted_pass`): the summation
        density of Eq. (16) (with the solid lift at r*), div u* in difference form for the divergence-free source
        (with porous zones of u* before the drag, kept by `porous_drag`), the umbrella test where the scheme has it.
        (x, z) are the PPE's positions (r* for the density-invariant source: `_density_at_star`), so that the
        surface, the source, the matrix and the gradient are taken in one place (docs/validation.md#dam_break)."""
        u, w = self._prediction if self._jump_source else (u_star, w_star)
        return predicted_pass(nl.offsets, nl.indices, x, z, u, w, p.mass, self.scene.physics.rho0, p.kind,
                              self.h, self.kernel, n, lift, self.scheme.surface_detection == "density_or_umbrella",
                              self.scheme.ppe_source == "divergence_free")

    def free_surface(self, p, rho, umbrella_open, n) -> np.ndarray:
        """Surface particles of the owned fluid: rho < ratio rho0 where `density_pass` takes it (section 5.1: rho*), and
        with the umbrella test also a particle with nothing over it (Marrone et al. 2010; `free_surface.open_umbrella`)."""
        rho0 = self.scene.physics.rho0
        return detect_free_surface(rho, p.kind[:n], rho0, self.scheme.free_surface_ratio) | umbrella_open

    def density_invariant_source(self, rho_star, divergence, dt, n):
        """S = alpha (rho0 - rho*)/(rho0 dt^2) (Eq. 10; alpha = density_relaxation, 1 in the paper)."""
        rho0 = self.scene.physics.rho0
        return self.scheme.density_relaxation * (rho0 - rho_star) / (rho0 * dt * dt)

    def divergence_free_source(self, rho_star, divergence, dt, n):
        """S = div u* / dt (Cummins & Rudman 1999), the divergence in difference form at the PPE's positions
        (`density_pass`)."""
        return divergence / dt

    def porous_divergence_free_source(self, rho_star, divergence, dt, n):
        """With porous zones: S = c_a rho0 div(u*)/dt - rho0 J(u*)/dt, u* the prediction before the drag (kept by
        `porous_drag`; `density_pass` takes its divergence), the first part here and J, the coefficient's jump, in
        `coefficient_jump_source` at the matrix's positions. The plain div(u*/(1 + dt a))/dt differs from it
        by a discretisation error where c jumps: in still water beside a porous block it made
        (docs/validation.md#porous), a flow at the foot of the interface that grows to a blow-up for
        K_p = 1e-10 m^2."""
        return self._factor[:n] * self.divergence_free_source(rho_star, divergence, dt, n)

    def coefficient_jump_source(self, p, nl, x, z, u_star, w_star, volume, coefficient, dt, n):
        """rho0 J(u*)/dt (`ppe_assembly.coefficient_jump_flux`), u* before the drag, at the matrix's positions."""
        u_raw, w_raw = self._prediction
        jump = coefficient_jump_flux(nl.offsets, nl.indices, x, z, u_raw, w_raw, volume, coefficient, p.kind, self.h,
                                     self.kernel, n)
        return self.scene.physics.rho0 * jump / dt

    # -- where the PPE and the gradient are evaluated ----------------------------------
    def predicted_positions(self, p, nl, anchor, x_star, z_star, u_star, w_star, dt, n):
        """r* (the paper). The pressure under a wave then answers the elevation eta_n + w_n dt: a damping of
        rate omega^2 dt / 2 for a wave of frequency omega (tests/test_wave_damping.py)."""
        return x_star, z_star

    def start_positions(self, p, nl, anchor, x_star, z_star, u_star, w_star, dt, n):
        """r_n: with the projected update the step is symplectic Euler (no damping of waves, nor of noise)."""
        return anchor

    def filtered_positions(self, p, nl, anchor, x_star, z_star, u_star, w_star, dt, n):
        """r_n + beta (u* - <u*>) dt, <u*> the local linear fit of u* (`local_fit`; the noise filter's, of u* before
        the filter, where the scheme has one: u* - <u*> is then (1 - eps) times the particle-scale part): the smooth
        (wave) part of the motion is taken at r_n, the particle-scale rest beta times as implicitly as the paper
        does (beta = noise_damping; tests/test_wave_damping.py). A linear flow is smooth on any support; a
        Shepard average, biased by h grad u at the surface, took part of it for noise. Solid particles stay at
        r_n."""
        mean_u, mean_w = self._fit if self.scheme.noise_filter is not None else self.local_fit(p, nl, u_star,
                                                                                                w_star, n)
        beta_dt = self.scheme.noise_damping * dt
        return (fluid_update(p.kind, anchor[0], beta_dt, u_star, mean_u, anchor[0]),
                fluid_update(p.kind, anchor[1], beta_dt, w_star, mean_w, anchor[1]))

    # -- the wall condition --------------------------------------------------------------
    def wall_condition(self, p, nl, x, z, surface, film, dt):
        """(weight_sum, wall_constant) of the Neumann wall condition at (x, z), with what each moving body
        makes of it (`bodies.Piston.wall_condition`); no hydrostatic term from the film particles (in free fall,
        `free_surface.unsupported`)."""
        u, normal_x, normal_z, impact = p.u, p.normal_x, p.normal_z, self._impact_weights(p, surface)
        for body in self.bodies:
            u, normal_x, normal_z, impact = body.wall_condition(p, u, normal_x, normal_z, impact)
        physics = self.scene.physics
        return wall_weights(nl.offsets, nl.indices, x, z, u, p.w, p.kind, normal_x, normal_z, physics.rho0,
                            physics.gravity, dt, self.h, self.kernel, impact, np.where(film, 0.0, 1.0))

    def _impact_weights(self, p: Particles, surface: np.ndarray) -> np.ndarray:
        """Weights of the impact term in the wall pressure, per wall and per fluid particle: a pair counts
        the larger of its two (`wall_pressure.wall_weights`).

        The divergence-free source needs the term for every pair: nothing else keeps fluid out of a
        wall. The density-invariant source answers an interior particle's approach to a fixed wall
        through rho* already (counting it twice grows a long wave from a side wall), so there the weight
        is 1 only for surface particles (they have P = 0 and no density condition) and for the particles
        of moving bodies (with rho* alone fluid walks into a piston), 0 for the others."""
        if self.scheme.ppe_source == "divergence_free":
            return np.ones(len(p))
        weights = surface.astype(np.float64)
        weights[p.body != FIXED] = 1.0
        return weights

    # -- correction ---------------------------------------------------------------------
    def correct(self, p, nl, x, z, pressure, u_star, w_star, volume, coefficient, dt, n):
        """u_{n+1} = u* - c grad(P) dt for the owned fluid (Eq. 11-12), the corrected gradient."""
        gx, gz = operators.pressure_gradient_corrected(nl.offsets, nl.indices, x, z, pressure, volume, coefficient,
                                                       p.kind, self.h, self.kernel, n, self.scheme.gradient_floor)
        return (fluid_update(p.kind, u_star[:n], -dt, gx, _ZERO, p.u[:n]),
                fluid_update(p.kind, w_star[:n], -dt, gz, _ZERO, p.w[:n]))

    def move(self, p: Particles, n: int, u_new: np.ndarray, w_new: np.ndarray, dt: float) -> None:
        """Positions (Eq. 13, or the projected r_n + u_{n+1} dt = r* - c grad(P) dt^2, where the PPE put
        the particles) and the new velocities of the owned fluid, in place."""
        if self.scheme.position_update == "trapezoid":
            step_u, step_w = 0.5 * (u_new + p.u[:n]), 0.5 * (w_new + p.w[:n])
        else:
            step_u, step_w = u_new, w_new
        fluid_update_in_place(p.kind, p.x, dt, step_u, n)
        fluid_update_in_place(p.kind, p.z, dt, step_w, n)
        p.u[:n], p.w[:n] = u_new, w_new

    def move_bodies(self, p: Particles, n: int, time: float, dt: float) -> None:
        """Each moving body to r_{n+1} with the fluid, before the density correction and the shifting weigh the
        fluid against it: with a body left at r_n, the fluid that followed a receding wall read as pressed
        against it, the correction pushed the wall's first column off by about u_w dt a step, and its density
        fell until particles deep in the water tested as free surface (P = 0; tests/test_flume.py)."""
        with self.timers.stage("other"):
            for body in self.bodies:
                body.move(p, n, time, dt)

    def correct_density(self, p: Particles, nl: NeighbourList, n: int, dt: float, surface, volume, coefficient):
        """Second solve of the two-step projection (Hu & Adams 2007): div(c grad Q) = (rho_ref - rho_{n+1})/(rho0
        dt^2) (times skin_correction in the skin under a surface), r_{n+1} -= c grad(Q) dt^2, solved to the scheme's
        correction_rtol or for correction_max_it GMRES iterations (a partial solve: the next step's correction takes
        what it leaves). The density error then costs no kinetic energy. Zero-gradient walls: the correction moves
        particles, it carries no gravity or impact, so its rows are the step's PPE matrix with the wall constants 0
        (`PressureSolver.solve_again`): the matrix at the PPE's positions, which differ from r_{n+1} by the step's
        particle-scale displacement: against a second assembly at r_{n+1}, a little more density error in the dam
        break, within the spread of its runs, and the flume's measures unchanged
        (docs/validation.md#the-pressure-solve)."""
        rho0 = self.scene.physics.rho0
        with self.timers.stage("operators"):
            rho_new = operators.predicted_density(nl.offsets, nl.indices, p.x, p.z, p.mass, p.kind, self.h,
                                                  self.kernel, n, 0.0)
            if self._closed:  # no skin
                source = self._compatible((rho0 - rho_new) / (rho0 * dt * dt), p, n, surface)
            else:
                # In the skin under a surface the summation density is short of rho0 by the kernel's truncation, not
                # by an expansion: there the reference is the truncated lattice's (`free_surface.skin_density`). With
                # rho0, the correction draws the top rows of still water down (tests/test_free_surface.py).
                reference = rho0 * skin_density(nl.offsets, nl.indices, p.x, p.z, p.kind, surface, self._skin_table,
                                                self.scene.dx, n)
                source = (reference - rho_new) / (rho0 * dt * dt)
                # That reference is a flat cut lattice's, an estimate where the surface bends or the particles are
                # disordered. Taken whole each step, its error became motion that the next projection answered with
                # work: the collapse rose above its initial energy (tests/test_dam_break.py). So the skin takes the
                # share skin_correction of its error a step.
                source = np.where(reference < rho0, self.scheme.skin_correction * source, source)
            weight_sum, wall_constant = wall_weights(nl.offsets, nl.indices, p.x, p.z, p.u, p.w, p.kind, p.normal_x,
                                                     p.normal_z, rho0, 0.0, dt, self.h, self.kernel,
                                                     np.zeros(len(p)), np.zeros(len(p)))
        unknown, dirichlet, surface_rows = self._rows
        rhs = np.where(dirichlet | surface_rows, 0.0, -source[unknown])
        # from the last step's Q (p.q): the density error changes little from step to step, and GMRES starts nearer
        solution, stats = self.solver.solve_again(rhs, p.q[unknown], rtol=self.scheme.correction_rtol,
                                                  iterations=self.scheme.correction_max_it)
        p.q = q = self._solution(p, unknown, dirichlet, solution, stats)
        self._exchange(weight_sum)  # the halo's solids, for the gradient
        with self.timers.stage("operators"):
            extrapolate_wall_pressure(nl.offsets, nl.indices, p.x, p.z, p.kind, q, weight_sum, wall_constant, self.h,
                                      self.kernel)
            gx, gz = operators.pressure_gradient_corrected(nl.offsets, nl.indices, p.x, p.z, q, volume, coefficient,
                                                           p.kind, self.h, self.kernel, n, self.scheme.gradient_floor)
            fluid_update_in_place(p.kind, p.x, -dt, gx * dt, n)
            fluid_update_in_place(p.kind, p.z, -dt, gz * dt, n)
        self._exchange_positions(p)

    # -- the PPE -------------------------------------------------------------------------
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

    def _solve(self, p, nl, x, z, volume, coefficient, surface, known, outward, source, weight_sum, wall_constant,
               guess, n) -> np.ndarray:
        """Assemble and solve the PPE for the owned fluid particles; pressure of the owned and halo
        fluid particles (solid pressures are left at 0, for `extrapolate_wall_pressure`). The rows, which of them
        are P = 0 and which are surface rows are kept for the density correction (`correct_density`)."""
        total = len(p)
        with self.timers.stage("ppe_assembly"):
            unknown = np.flatnonzero(p.kind[:n] == FLUID)
            offset = self.decomposition.row_offset(unknown.size)
            row_of = np.full(total, -1, np.int64)
            row_of[unknown] = offset + np.arange(unknown.size)
        self._exchange(row_of, weight_sum, wall_constant)  # the wall condition of the halo's solids too
        with self.timers.stage("ppe_assembly"):
            diagonal, off, rhs, dirichlet, surface_rows = assemble_ppe_blocks(
                nl.offsets, nl.indices, x, z, volume, coefficient, p.kind, surface, known, row_of, weight_sum,
                wall_constant, source, unknown, self.h, self.kernel, self._moment_floor, self._surface_depth,
                self.scheme.gradient_floor, *outward, offset, INDEX_SAMPLE)
        solution, stats = self.solver.solve(diagonal, off, rhs, guess[unknown], fixed=dirichlet | surface_rows)
        self._rows = (unknown, dirichlet, surface_rows)
        return self._solution(p, unknown, dirichlet, solution, stats)

    def _solution(self, p, unknown, dirichlet, solution, stats) -> np.ndarray:
        """The solve's values at the owned fluid particles (0 on P = 0 rows) and the halo's; its costs counted."""
        self.timers.add("ppe_assembly", stats.matrix_seconds)
        self.timers.add("amg_setup", stats.setup_seconds)
        self.timers.add("krylov_solve", stats.solve_seconds)
        self.solves += 1
        self.solve_iterations += stats.iterations
        pressure = np.zeros(len(p))
        pressure[unknown] = np.where(dirichlet, 0.0, solution)
        self._exchange(pressure)
        return pressure

    # -- halo and neighbours ------------------------------------------------------------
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

    def cover(self, nl: NeighbourList, anchor, x, z, margin: float = 0.0) -> NeighbourList:
        """`nl` if it still holds every pair within the support (plus `margin`) at positions (x, z), else a
        new list.

        Every list of a step is built at the step's start positions `anchor` (its radius covers the
        largest displacement from them), so one test, displacement from `anchor`, holds for all of
        them; a list built at (x, z) would not cover later positions counted from `anchor`. A list with
        per-particle skins holds if no particle moved more than its skin less half the margin; a new one takes
        the fastest particle's reach for all."""
        if nl.skin is None:
            moved = np.sqrt((x - anchor[0]) ** 2 + (z - anchor[1]) ** 2)
            excess = (2.0 * float(moved.max()) + margin - (nl.radius - self.support)) if x.size else -1.0
        else:
            excess = largest_excess(x, z, anchor[0], anchor[1], 0.5 * margin, nl.skin)
        if self.decomposition.max(excess) <= 0.0:
            return nl
        moved = np.sqrt((x - anchor[0]) ** 2 + (z - anchor[1]) ** 2)
        moved = self.decomposition.max(float(moved.max()) if x.size else 0.0)
        self.rebuilds += 1
        log.debug("particles moved %.3g, beyond the skin; rebuilding the neighbour list", moved)
        with self.timers.stage("neighbours"):
            return build_neighbour_list(anchor[0], anchor[1], self.support + margin + 2.2 * moved)

    def destroy(self) -> None:
        self.solver.destroy()
