"""Linear stability of one time step about a state: the Jacobian of the step, by central differences.

A step maps the fluid particles' positions and velocities (x, z, u, w) to new ones. About still water
at rest, a mode of that map with |eigenvalue| > 1 grows every step; in a run it shows only after
seconds, once it has grown out of round-off, and mixed with everything else. Here it is read off in
seconds, deterministically, with its place (particle layer) and kind (real: monotone growth; complex:
an oscillation). For a small tank (a few hundred fluid particles): the Jacobian is dense, one column
per degree of freedom, two steps per column. One rank only; an analysis tool, never on the time-step
path.

The step must be a smooth function of the state for the differences to mean anything: the PPE is
solved to `solver.ksp_rtol` <= 1e-10 with a new AMG set-up every solve (`solver.amg_reuse = 1`),
and the step is always taken from the same saved particle set, time and step count (so that no
reordering happens in between).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .particles import FLUID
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


def step_jacobian(sim: Simulation, relative_step: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """(J, fluid gids): J is the Jacobian of one step of `sim` from its present state, over the fluid
    particles' (x, z, u, w), in units of dx for positions and of dx / dt for velocities, rows and
    columns ordered variable by variable, particles in the order of the returned gids."""
    solver = sim.scene.solver
    if not sim.decomposition.serial:
        raise ValueError("step_jacobian: one rank only")
    if solver.ksp_rtol > 1e-10 or solver.amg_reuse != 1:
        raise ValueError("step_jacobian: needs solver.ksp_rtol <= 1e-10 and solver.amg_reuse = 1, or the "
                         "differences are solver noise")
    saved = sim.particles.take(slice(0, sim.n_owned))
    time, count = sim.time, sim.step_count
    fluid = np.flatnonzero(saved.kind == FLUID)
    gids = saved.gid[fluid]
    dt = sim.dt if sim.dt > 0 else sim.scene.dt_max
    scale = np.array([sim.scene.dx, sim.scene.dx, sim.scene.dx / dt, sim.scene.dx / dt])
    base = np.array([getattr(saved, v)[fluid] for v in VARIABLES]) / scale[:, None]

    def step(state: np.ndarray) -> np.ndarray:
        sim.particles = saved.take(slice(None))
        sim.n_owned = len(sim.particles)
        for v, values in zip(VARIABLES, state * scale[:, None]):
            getattr(sim.particles, v)[fluid] = values
        sim.time, sim.step_count = time, count
        sim.step()
        p = sim.particles
        order = np.argsort(p.gid[:sim.n_owned])
        where = order[np.searchsorted(p.gid[:sim.n_owned][order], gids)]
        return np.array([getattr(p, v)[where] for v in VARIABLES]) / scale[:, None]

    m = fluid.size
    jacobian = np.empty((4 * m, 4 * m))
    for column in range(4 * m):
        variable, i = divmod(column, m)
        plus, minus = base.copy(), base.copy()
        plus[variable, i] += relative_step
        minus[variable, i] -= relative_step
        jacobian[:, column] = ((step(plus) - step(minus)) / (2.0 * relative_step)).ravel()
    sim.particles, sim.n_owned = saved, len(saved)
    sim.time, sim.step_count = time, count
    sim.history.clear()
    return jacobian, gids


def growing_modes(sim: Simulation, count: int = 5, settle_steps: int = 40) -> list[Mode]:
    """The `count` modes of largest |eigenvalue| of one step of `sim` after `settle_steps` steps."""
    for _ in range(settle_steps):
        sim.step()
    jacobian, gids = step_jacobian(sim)
    values, vectors = np.linalg.eig(jacobian)
    p = sim.particles
    order = np.argsort(p.gid[:sim.n_owned])
    z = p.z[order[np.searchsorted(p.gid[:sim.n_owned][order], gids)]]
    layer = np.round((z.max() - z) / sim.scene.dx).astype(int)  # 0: the top layer
    modes = []
    for j in np.argsort(-np.abs(values))[:count]:
        energy = (np.abs(vectors[:, j]) ** 2).reshape(4, gids.size)
        total = energy.sum()
        modes.append(Mode(complex(values[j]),
                          np.array([energy[:, layer == k].sum() / total for k in range(layer.max() + 1)]),
                          {v: float(energy[q].sum() / total) for q, v in enumerate(VARIABLES)}))
    return modes


def still_surface_modes(scene: Scene, count: int = 6, columns: int = 10, layers: int = 20) -> list[Mode]:
    """The `count` largest modes of still water under `scene`'s numerics: a periodic tank `columns` x
    `layers` particles at its dx, with its kernel, h/dx, courant number, physics, solver block (PPE
    solved to 1e-12, a new AMG set-up every solve) and shifting; nothing else of the scene."""
    data = scene.to_dict()
    width, depth = columns * scene.dx, layers * scene.dx
    keep = {key: data[key] for key in ("dx", "h_factor", "kernel", "courant", "dt_max", "physics", "shifting")}
    still = Scene.from_dict({**keep, "name": f"{scene.name}-still-surface", "t_end": 1.0,
                             "tank": {"length": width, "height": 2.5 * depth, "periodic": True},
                             "fluid": [{"x_min": 0.0, "x_max": width, "z_min": 0.0, "z_max": depth}],
                             "solver": {**data["solver"], "ksp_rtol": 1e-12, "amg_reuse": 1}})
    sim = Simulation(still)
    try:
        return growing_modes(sim, count)
    finally:
        sim.close()


def surface_growth(modes: list[Mode]) -> float:
    """Largest |eigenvalue| - 1 among the modes with most of their energy in the top two layers (0: none grows)."""
    return max([m.modulus - 1.0 for m in modes if m.layer_energy[:2].sum() > 0.3] + [0.0])
