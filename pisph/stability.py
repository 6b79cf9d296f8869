"""Linear stability of one time step about a state: the Jacobian of the step, by central differences.

A step maps the fluid particles' positions and velocities (x, z, u, w) to new ones. About still water
at rest, a mode of that map with |eigenvalue| > 1 grows every step; in a run it shows only after
seconds, once it has grown out of round-off, and mixed with everything else. Here it is read off in
seconds, deterministically, with its place (particle layer) and kind (real: monotone growth; complex:
an oscillation). For a small tank (a few hundred fluid particles): the Jacobian is dense, one column
per degree of freedom, two steps per column. One rank only; an analysis tool, never on the time-step
path.

The step must be a smooth function of the state for the differences to mean anything: the PPE is
solved to a relative tolerance <= 1e-10 with a new AMG set-up every solve (`solver.amg_reuse = 1`),
every evaluation starts from a copy of the same saved particles, time, step count and dt, and the
free-surface flags must come out the same on both sides of each difference (else: ValueError).
Scenes with moving bodies (piston, absorbing wall) or instruments are refused: their state is not
saved.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .particles import FLUID, Particles
from .scene import Scene
from .simulation import Simulation

VARIABLES = ("x", "z", "u", "w")


@dataclass
class Mode:
    eigenvalue: complex
    layer_energy: np.ndarray  # share of the mode in each particle layer, top (free surface) first
    variable_energy: dict[str, float]  # share in x, z, u, w (positions in units of dx, velocities of dx / dt)

    @property
    def modulus(self) -> float:
        return abs(self.eigenvalue)

    @property
    def oscillating(self) -> bool:
        return abs(self.eigenvalue.imag) > 1e-6 * abs(self.eigenvalue)


def _copy(particles: Particles) -> Particles:
    return particles.take(np.arange(len(particles)))


def _where(sim: Simulation, gids: np.ndarray) -> np.ndarray:
    """Local indices of the owned particles with these gids (a step may reorder the particles)."""
    owned = sim.particles.gid[:sim.n_owned]
    order = np.argsort(owned)
    return order[np.searchsorted(owned[order], gids)]


def step_jacobian(sim: Simulation, relative_step: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """(J, fluid gids): J is the Jacobian of one step of `sim` from its present state, over the fluid
    particles' (x, z, u, w), in units of dx for positions and of dx / dt for velocities, rows and
    columns ordered variable by variable, particles in the order of the returned gids. `sim` is left
    in the state it had."""
    scene = sim.scene
    if not sim.decomposition.serial:
        raise ValueError("step_jacobian: one rank only")
    loosest = max(sim.projection.solver.rtol, scene.numerics.correction_rtol or 0.0)
    if loosest > 1e-10 or scene.numerics.amg_reuse != 1:
        raise ValueError("step_jacobian: needs PPE tolerances (solver.ksp_rtol, or -ksp_rtol, and solver.correction_rtol "
                         "with a divergence-free scheme) <= 1e-10 and "
                         "solver.amg_reuse = 1, or the differences are solver noise")
    if scene.wave_maker is not None or scene.absorber is not None or sim.instruments.active:
        raise ValueError("step_jacobian: a scene without wave maker, absorber or instruments (their state is not saved)")
    saved = sim.particles.take(np.arange(sim.n_owned))
    time, count, dt, history = sim.time, sim.step_count, sim.dt, len(sim.history)
    fluid = np.flatnonzero(saved.kind == FLUID)
    gids = saved.gid[fluid]
    unit_dt = dt if dt > 0 else scene.dt_max
    scale = np.array([scene.dx, scene.dx, scene.dx / unit_dt, scene.dx / unit_dt])
    base = np.array([getattr(saved, v)[fluid] for v in VARIABLES]) / scale[:, None]

    def step(state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        sim.particles = _copy(saved)
        sim.n_owned = len(saved)
        for v, values in zip(VARIABLES, state * scale[:, None]):
            getattr(sim.particles, v)[fluid] = values
        sim.time, sim.step_count, sim.dt = time, count, dt
        sim.step()
        p, where = sim.particles, _where(sim, gids)
        return np.array([getattr(p, v)[where] for v in VARIABLES]) / scale[:, None], p.free_surface[where]

    m = fluid.size
    jacobian = np.empty((4 * m, 4 * m))
    try:
        for column in range(4 * m):
            variable, i = divmod(column, m)
            plus, minus = base.copy(), base.copy()
            plus[variable, i] += relative_step
            minus[variable, i] -= relative_step
            (after_plus, surface_plus), (after_minus, surface_minus) = step(plus), step(minus)
            if not np.array_equal(surface_plus, surface_minus):
                raise ValueError(f"step_jacobian: the free-surface flags differ between the two sides of column "
                                 f"{column}: the step is not smooth here (settle longer or change relative_step)")
            jacobian[:, column] = ((after_plus - after_minus) / (2.0 * relative_step)).ravel()
    finally:
        sim.particles, sim.n_owned = saved, len(saved)
        sim.time, sim.step_count, sim.dt = time, count, dt
        del sim.history[history:]
    return jacobian, gids


def growing_modes(sim: Simulation, count: int | None = None, settle_steps: int = 40) -> list[Mode]:
    """The modes of one step of `sim` after `settle_steps` steps, largest |eigenvalue| first (`count`
    of them; all if None)."""
    for _ in range(settle_steps):
        sim.step()
    jacobian, gids = step_jacobian(sim)
    values, vectors = np.linalg.eig(jacobian)
    z = sim.particles.z[_where(sim, gids)]
    layer = np.round((z.max() - z) / sim.scene.dx).astype(int)  # 0: the top layer
    modes = []
    for j in np.argsort(-np.abs(values))[:count]:
        energy = (np.abs(vectors[:, j]) ** 2).reshape(4, gids.size)
        total = energy.sum()
        modes.append(Mode(complex(values[j]),
                          np.array([energy[:, layer == k].sum() / total for k in range(layer.max() + 1)]),
                          {v: float(energy[q].sum() / total) for q, v in enumerate(VARIABLES)}))
    return modes


def still_surface_modes(scene: Scene, columns: int = 10, layers: int = 20) -> tuple[list[Mode], float]:
    """(every mode, largest |eigenvalue| first; the time step) of still water under `scene`'s numerics:
    a periodic tank `columns` x `layers` particles at its dx, with its kernel, h/dx, courant number,
    physics, scheme and tuning (PPE solved to 1e-12, a new AMG set-up every solve); nothing
    else of the scene. Gravity must act and no body force: the tank must be at rest."""
    if scene.physics.gravity <= 0 or scene.physics.body_force != 0:
        raise ValueError(f"still_surface_modes: {scene.name} has no gravity or a body force: its water is not at rest")
    data = scene.to_dict()
    width, depth = columns * scene.dx, layers * scene.dx
    keep = {key: data[key] for key in ("dx", "h_factor", "kernel", "courant", "dt_max", "physics", "scheme")}
    still = Scene.from_dict({**keep, "name": f"{scene.name}-still-surface", "t_end": 1.0,
                             "tank": {"length": width, "height": 2.5 * depth, "periodic": True},
                             "fluid": [{"x_min": 0.0, "x_max": width, "z_min": 0.0, "z_max": depth}],
                             "solver": {**data["solver"], **_tight(scene.numerics), "amg_reuse": 1}})
    sim = Simulation(still)
    try:
        return growing_modes(sim), sim.dt
    finally:
        sim.close()


def surface_growth(modes: list[Mode]) -> float:
    """Largest |eigenvalue| - 1 among the modes with at least 30 % of their energy in the top two layers
    (0: none grows). Pass every mode: a surface mode may rank below many interior ones."""
    return max([m.modulus - 1.0 for m in modes if m.layer_energy[:2].sum() > 0.3] + [0.0])


def _tight(scheme) -> dict:
    """Solver overrides that solve every PPE of `scheme` to 1e-12."""
    tight = {"ksp_rtol": 1e-12}
    if scheme.correction_rtol is not None:
        tight["correction_rtol"] = 1e-12
        tight["correction_max_it"] = scheme.ksp_max_it
    return tight
