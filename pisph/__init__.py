"""pisph: incompressible SPH for waves and porous structures (Gui, Dong, Shao & Chen 2015).

The public API:

    scene = pisph.load_case("dam_break", t_end=0.5)     # or pisph.Scene.from_toml(path)
    sim = pisph.Simulation(scene, output_dir="out/db")  # output_dir=None writes nothing
    sim.run()                                           # or sim.step(); sim.time; sim.fields()

`Simulation` is imported lazily, so `python -m pisph` can hand PETSc its
command-line options before PETSc starts.
"""
from __future__ import annotations

from .cases import list_cases, load_case
from .errors import SceneError, SimulationError
from .scene import FluidBlock, Output, Physics, Scene, Solver, Tank
from .schemes import SCHEMES, Scheme, get_scheme

__all__ = ["Scene", "Tank", "FluidBlock", "Physics", "Solver", "Output", "Scheme", "SCHEMES", "get_scheme",
           "Simulation", "load_case", "list_cases", "SceneError", "SimulationError"]
__version__ = "0.1.0"


def __getattr__(name: str):
    if name == "Simulation":
        from .simulation import Simulation
        return Simulation
    raise AttributeError(f"module 'pisph' has no attribute {name!r}")
