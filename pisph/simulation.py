"""A simulation: a scene's particles advanced in time, with output and failure checks.

A step is a list of stages decided once, at construction, from what the scene holds: the moving bodies
set their velocities (`bodies.py`), the projection advances the particles and moves the bodies with them
(`projection.Projection`), then, only where the scene needs them, particle shifting (the scheme's) and the
damping zone, which slows the fluid in it. A stage the scene does not need is not in the list.
"""
from __future__ import annotations

import logging
import math
from pathlib import Path
from time import perf_counter
from typing import Any, Callable

import numpy as np

from .bodies import moving_bodies
from .damping import DampingZone
from .decomposition import Decomposition
from .diagnostics import fluid_diagnostics, state_scan
from .errors import SceneError, SimulationError
from .geometry import build_particles
from .instruments import InstrumentSet
from .neighbours import NeighbourList
from .output import OutputWriter
from .particles import FLUID, Particles, spatial_order
from .profiling import StageTimers
from .projection import Projection
from .scene import Scene
from .shifting import shift_particles
from .timestep import choose_dt
from .wave_coefficients import scene_coefficients

log = logging.getLogger(__name__)

REORDER_EVERY = 20  # steps between spatial sorts of the particles (also after any migration)
REBALANCE_EVERY = 50  # steps between checks of the slab balance


class Simulation:
    """A scene's particles advanced in time. `output_dir=None` writes no files.

    `comm` (an mpi4py communicator, MPI.COMM_WORLD by default) holds the ranks that share this
    scene; `MPI.COMM_SELF` makes every rank run a scene of its own (each is then rank 0 of its
    communicator and writes output: give each its own `output_dir`). An `output_dir` that holds an earlier
    run is refused unless `overwrite`."""

    def __init__(self, scene: Scene, output_dir: str | Path | None = None, comm=None, overwrite: bool = False) -> None:
        self.scene = scene
        self.scheme = scene.numerics  # the scheme with the scene's tuning values
        self.decomposition = Decomposition(comm, period=scene.tank.length if scene.tank.periodic else None)
        self.decomposition.band = scene.dx
        # Every rank builds the whole (deterministic) initial set and keeps its slab.
        self.particles: Particles = self.decomposition.distribute(build_particles(scene))
        self.n_owned = len(self.particles)
        self.timers = StageTimers()
        self.paddle = scene.paddle()  # the wave maker's trajectory, or None
        self.bodies = moving_bodies(scene, self.decomposition)
        self.projection = Projection(scene, self.decomposition, self.timers, self.bodies)
        self.time = 0.0
        self.step_count = 0
        self.dt = 0.0
        self.history: list[dict[str, float]] = []
        self._solves_before = (0, 0)  # the projection's PPE solves and their iterations before this step
        self._heights_allowed = self._heights()
        # A free-surface flow released from rest in this tank cannot beat free fall from its top, ten times over.
        gravity = scene.physics.gravity
        self._speed_limit = (10.0 * math.sqrt(2.0 * gravity * (scene.tank.height - scene.tank.bottom)) if gravity > 0
                             else math.inf)
        # Stages after the projection: only what the scene needs.
        self._post_stages: list[Callable[[NeighbourList, float], None]] = []
        if self.scheme.shifting:
            self._post_stages.append(self._shift)
        if scene.damping:
            self.damping = DampingZone(scene.damping, scene.tank.x_max, scene.still_water_depth, scene.physics.gravity)
            self._post_stages.append(self._damp)
        self.instruments = InstrumentSet(scene, self.decomposition)
        self.instruments.sample(0.0, self.particles, self.n_owned, force=True)
        self.output = OutputWriter(output_dir, self.decomposition, overwrite) if output_dir is not None else None
        self._next_output = 0.0
        self._last_snapshot = -math.inf
        self._failure: str | None = None
        self._initial = self.diagnostics()
        self._next_checkpoint = scene.output.checkpoint_interval or math.inf  # simulated time
        self._last_checkpoint_wall = perf_counter()

    @classmethod
    def restart(cls, scene: Scene, directory: str | Path, comm=None) -> "Simulation":
        """The run in `directory` continued from its checkpoint (`checkpoint.py`), writing on into it."""
        from . import checkpoint
        sim = cls(scene, output_dir=None, comm=comm)
        try:
            particles, cuts, state = checkpoint.read(Path(directory), scene, sim.decomposition)
        except SceneError:
            sim.close()
            raise
        sim.restore(particles, cuts, state)
        sim.output = OutputWriter(directory, sim.decomposition, overwrite=True, resume=state["output"])
        sim.output.rewrite_series(sim.history)
        return sim

    def checkpoint_state(self) -> dict[str, Any]:
        """Everything but the particles that the next step reads or the run reports (`checkpoint.py`)."""
        return {"time": self.time, "step_count": self.step_count, "dt": self.dt, "history": self.history,
                "solves_before": self._solves_before, "initial": self._initial,
                "projection": (self.projection.solves, self.projection.solve_iterations,
                               dict(self.projection.solver.setups)),
                "next_output": self._next_output, "last_snapshot": self._last_snapshot,
                "next_checkpoint": self._next_checkpoint,
                "decomposition": {"moved": self.decomposition.moved, "rebalances": self.decomposition.rebalances},
                "bodies": [body.state() for body in self.bodies], "instruments": self.instruments.state(),
                "output": self.output.state() if self.output is not None else None}

    def restore(self, particles: Particles, cuts, state: dict[str, Any]) -> None:
        self.particles = particles
        self.n_owned = self.decomposition.n_owned = len(particles)
        if cuts is not None:
            self.decomposition.cuts = cuts
            self.decomposition.moved = state["decomposition"]["moved"]
        else:
            self.decomposition.moved = True  # new slabs: the particles are put in cell order at the next step
        self.decomposition.rebalances = state["decomposition"]["rebalances"]
        self.time, self.step_count, self.dt = state["time"], state["step_count"], state["dt"]
        self.history = state["history"]
        self._solves_before, self._initial = state["solves_before"], state["initial"]
        self.projection.solves, self.projection.solve_iterations, setups = state["projection"]
        self.projection.solver.setups = dict(setups)
        self._next_output, self._last_snapshot = state["next_output"], state["last_snapshot"]
        self._next_checkpoint = state["next_checkpoint"]
        for body, saved in zip(self.bodies, state["bodies"]):
            body.restore(saved)
        self.instruments.restore(state["instruments"])

    # -- public API ---------------------------------------------------------------
    def fields(self) -> dict[str, np.ndarray]:
        """Copies of the owned particles' fields (x, z, u, w, p, rho, kind, gid, free_surface, mass, ...)."""
        return {name: array[:self.n_owned].copy() for name, array in self.particles.arrays().items()}

    def diagnostics(self) -> dict[str, float]:
        """Energies, volume, fastest speed and surge front of the fluid (all ranks)."""
        return fluid_diagnostics(self.particles, self.n_owned, self.decomposition, self.scene.physics.gravity,
                                 self.scene.physics.rho0, self.scene.tank, self._end_walls())

    def _end_walls(self) -> tuple[float, float]:
        """The x of the end walls' lines where they are now: a piston face or an absorbing wall that has
        moved, else the tank's ends (infinite if periodic)."""
        tank = self.scene.tank
        x0, x1 = (-math.inf, math.inf) if tank.periodic else (tank.x_min, tank.x_max)
        for body in self.bodies:
            low, high = body.bounds()
            x0 = low if math.isfinite(low) else x0
            x1 = high if math.isfinite(high) else x1
        return x0, x1

    @property
    def initial_diagnostics(self) -> dict[str, float]:
        return dict(self._initial)

    @property
    def ppe_iterations(self) -> int:
        """GMRES iterations of the last step's PPE solves together (two solves a step in the
        divergence-free schemes, one in the others)."""
        return self.history[-1]["ppe_iterations"] if self.history else 0

    def run(self, t_end: float | None = None, progress=None) -> dict[str, Any]:
        """Advance to `t_end` (the scene's by default), writing output; returns the summary. `progress`: a
        `progress.Progress` told of every step (the command line's)."""
        t_end = self.scene.t_end if t_end is None else t_end
        wall0 = perf_counter()
        if self.output is not None and self.step_count == 0:
            extra = {"n_particles": self.decomposition.sum(self.n_owned)}
            if self.paddle is not None:
                extra["wave_maker"] = {"depth": self.paddle.depth, "stroke": self.paddle.stroke,
                                       "crest_time": self.paddle.crest_time, "duration": self.paddle.duration,
                                       "celerity": self.paddle.celerity, "wavenumber": self.paddle.wavenumber}
            self.output.write_run_info(self.scene.to_dict(), extra)
            self._write_snapshot()
        try:
            while self.time < t_end * (1 - 1e-12):
                self.step(t_end - self.time)
                if progress is not None:
                    progress.update(self.time, self.step_count, self.dt, self.ppe_iterations)
                if self.output is not None:
                    self.output.series_row(self.history[-1])
                    if self.time >= self._next_output - 1e-12:
                        self._write_snapshot()
                    if self._checkpoint_due():
                        self._write_checkpoint()
        except SimulationError as exc:
            self._failure = str(exc)
            raise
        finally:
            summary = self.summary(perf_counter() - wall0)
            if self.output is not None:
                if self._last_snapshot != self.time:
                    self._write_snapshot()
                elif self.instruments.active:
                    self.output.instruments(self.instruments.records())
                self.output.finish(summary)
        return summary

    def step(self, max_dt: float | None = None) -> float:
        """Advance one step (of at most `max_dt`); returns dt.

        A `SimulationError` is raised on every rank alike (the checks agree collectively). Any
        other exception on one rank of several would leave the others waiting in a collective
        call, so it is reported on that rank's stderr in one line and all ranks are aborted.
        """
        if self.decomposition.serial:
            return self._step(max_dt)
        try:
            return self._step(max_dt)
        except SimulationError:
            raise
        except Exception as exc:  # noqa: BLE001 - anything else must not hang the other ranks
            self.decomposition.abort(f"pisph: rank {self.decomposition.rank} failed: "
                                     f"{type(exc).__name__}: {exc}")
            raise

    def _step(self, max_dt: float | None) -> float:
        sc, decomposition = self.scene, self.decomposition
        with self.timers.stage("migration"):
            owned = self.particles if decomposition.trivial else self.particles.take(slice(0, self.n_owned))
            owned = decomposition.migrate(owned)
            if self.step_count % REBALANCE_EVERY == 0:
                owned = decomposition.rebalance(owned)
            if self.step_count % REORDER_EVERY == 0 or decomposition.moved:
                owned = owned.take(spatial_order(owned.x, owned.z, 2.0 * sc.h))
                self.projection.solver.invalidate()  # the unknowns were renumbered
        with self.timers.stage("other"):
            fluid = owned.kind == FLUID
            speed = np.sqrt(owned.u[fluid] ** 2 + owned.w[fluid] ** 2)
            max_speed = decomposition.max(float(speed.max()) if speed.size else 0.0)
            body = math.hypot(sc.physics.gravity, sc.physics.body_force)
            dt = choose_dt(max_speed, sc.h, sc.courant, body, sc.physics.nu, sc.dt_max)
            if max_dt is not None and max_dt > 0:
                # Land on max_dt in equal steps: a sliver of a last step would make the
                # density-invariant source, (rho0 - rho*)/(rho0 dt^2), read noise as pressure.
                dt = max_dt / math.ceil(max_dt / dt - 1e-9)
        for body in self.bodies:  # the velocity of each moving body over this step
            body.set_velocity(owned, self.time, dt)
        with self.timers.stage("halo_exchange"):
            # Halo: the neighbour-list radius twice over, for the wall particles' own fluid neighbours.
            self.particles = decomposition.build_halo(owned, 2.0 * self.projection.list_radius(max_speed, dt))
            self.n_owned = decomposition.n_owned
        nl = self.projection.advance(self.particles, self.n_owned, dt, max_speed, self.time)
        for stage in self._post_stages:
            stage(nl, dt)
        self.time += dt
        self.step_count += 1
        self.dt = dt
        with self.timers.stage("other"):
            self._check_state()
            solves, iterations = self.projection.solves, self.projection.solve_iterations
            self.history.append({"step": self.step_count, "time": self.time, "dt": dt,
                                 "ppe_solves": solves - self._solves_before[0],
                                 "ppe_iterations": iterations - self._solves_before[1], **self.diagnostics()})
            self._solves_before = (solves, iterations)
        with self.timers.stage("instruments"):
            self.instruments.sample(self.time, self.particles, self.n_owned)
        return dt

    def summary(self, wall_seconds: float | None = None) -> dict[str, Any]:
        final = self.diagnostics()
        iterations = [row["ppe_iterations"] for row in self.history]
        return {
            "scene": self.scene.name,
            "time": self.time,
            "steps": self.step_count,
            "ranks": self.decomposition.size,
            "n_particles": self.decomposition.sum(self.n_owned),
            "wall_seconds": wall_seconds,
            "mean_ppe_iterations": float(np.mean(iterations)) if iterations else 0.0,
            "max_ppe_iterations": int(max(iterations)) if iterations else 0,
            "amg_setups": dict(self.projection.solver.setups),
            "volume_initial": self._initial["volume"],
            "volume_final": final["volume"],
            "max_kinetic_energy": max((row["kinetic_energy"] for row in self.history), default=0.0),
            "max_wall_penetration": max((row["wall_penetration"] for row in self.history), default=0.0),
            "initial_potential_energy": self._initial["potential_energy"],
            "failure": self._failure,
            "stage_seconds": dict(self.timers.seconds),
            **self._wave_summary(),
        }

    def _wave_summary(self) -> dict[str, Any]:
        """The case clock's crest passage and the structure's coefficients, for scenes that ask for them."""
        spec, out = self.scene.instruments, {}
        if spec.clock is not None:
            out["crest_passage"] = self.instruments.crest_passage()
        if spec.transmission is not None:
            out["transmission"] = scene_coefficients(self.scene, self.instruments.records())
        return out

    def close(self) -> None:
        self.projection.destroy()
        if self.output is not None:
            self.output.close()

    # -- stages and checks -----------------------------------------------------------
    def _shift(self, nl: NeighbourList, dt: float) -> None:
        # nl holds every pair within the support (`Projection.advance`); the loop skips the pairs beyond it
        p, sc, n, scheme = self.particles, self.scene, self.n_owned, self.scheme
        with self.timers.stage("operators"):
            x, z, u, w = shift_particles(nl.offsets, nl.indices, p.x, p.z, p.u, p.w, p.mass,
                                         np.full(len(p), sc.physics.rho0), p.kind, p.free_surface, sc.h,
                                         self.projection.kernel, sc.dx, scheme.shifting_coefficient, dt,
                                         scheme.shifting_max_fraction * sc.dx, n, p.normal_x, p.normal_z,
                                         scheme.gradient_floor)
            p.x[:n], p.z[:n], p.u[:n], p.w[:n] = x, z, u, w
        with self.timers.stage("halo_exchange"):
            self.decomposition.update_halo_positions(p.x, p.z, p.u, p.w)

    def _damp(self, nl: NeighbourList, dt: float) -> None:
        p, n = self.particles, self.n_owned
        with self.timers.stage("other"):
            self.damping.apply(p.x[:n], p.u[:n], p.w[:n], p.kind[:n] == FLUID, dt)

    def _heights(self) -> tuple[float, float]:
        """Where a fluid particle may be in z: above the floor's particles, below the lid's or twice the
        tank height."""
        sc, tank = self.scene, self.scene.tank
        margin = 0.5 * sc.dx
        return tank.bottom - margin, tank.height + margin if tank.lid else 2.0 * tank.height - tank.bottom

    def _check_state(self) -> None:
        """A blow-up or a particle out of the tank ends the run, on every rank, with one message."""
        p = self.particles
        z0, z1 = self._heights_allowed
        x0, x1 = self._end_walls()  # a piston face or an end wall where it has moved to
        x0, x1 = x0 - 0.5 * self.scene.dx, x1 + 0.5 * self.scene.dx  # past the walls' first particles
        fastest, speed, too_fast, first_out, outside = state_scan(p.kind, p.x, p.z, p.u, p.w, self.n_owned, x0, x1,
                                                                  z0, z1, self._speed_limit)
        message = None
        if too_fast:
            message = (f"blow-up at t={self.time:.6g} s: particle {int(p.gid[fastest])} moves at {speed:.3g} m/s, "
                       f"more than 10 sqrt(2 g H_tank) = {self._speed_limit:.3g} m/s; try a smaller courant "
                       f"(now {self.scene.courant}) or dx")
        elif outside:
            message = (f"particle {int(p.gid[first_out])} left the tank at t={self.time:.6g} s "
                       f"(x={p.x[first_out]:.4g}, z={p.z[first_out]:.4g}; {outside} particles out): the run is "
                       f"unstable, try a smaller courant (now {self.scene.courant}) or dx")
        message = self.decomposition.agree_on_failure(message)
        if message is not None:
            raise SimulationError(message)

    def _checkpoint_due(self) -> bool:
        """At the simulated-time interval, or when the wall-clock interval has passed on any rank (collective)."""
        due = self.time >= self._next_checkpoint - 1e-12
        wall = self.scene.output.checkpoint_wall
        if wall > 0:  # every rank takes the slowest clock's word
            due = due or self.decomposition.max(perf_counter() - self._last_checkpoint_wall) >= wall
        return due

    def _write_checkpoint(self) -> None:
        from . import checkpoint
        self._next_checkpoint = _next_multiple(self.time, self.scene.output.checkpoint_interval)
        self._last_checkpoint_wall = perf_counter()
        checkpoint.write(self, self.output.directory)

    def _write_snapshot(self) -> None:
        self.output.snapshot(self.time, self.step_count, self.fields())
        if self.instruments.active:
            self.output.instruments(self.instruments.records())
        self._last_snapshot = self.time
        self._next_output = _next_multiple(self.time, self.scene.output.interval)


def _next_multiple(time: float, interval: float) -> float:
    """The first multiple of `interval` after `time` (inf for interval 0: never)."""
    return (math.floor(time / interval + 1e-9) + 1) * interval if interval > 0 else math.inf
