"""Run the dam break for N steps on however many ranks mpirun gives, save the state by gid (rank 0).

    mpirun -n 2 python tests/mpi/dam_break_state.py STEPS OUT.npz [key=value ...]

A key `variant.CHOICE` puts the scene on a variant of its scheme (`schemes.scheme_variant`), e.g.
variant.surface_condition=robin.
"""
import sys

import numpy as np
from mpi4py import MPI

import pisph
from pisph.cli import parse_overrides
from pisph.schemes import scheme_variant

steps, out = int(sys.argv[1]), sys.argv[2]
overrides = parse_overrides(sys.argv[3:])
changes = {key.split(".", 1)[1]: overrides.pop(key) for key in list(overrides) if key.startswith("variant.")}
if changes:
    overrides.update(scheme_variant(overrides.get("scheme", pisph.load_case("dam_break").numerics.name), **changes))
scene = pisph.load_case("dam_break", **overrides)
sim = pisph.Simulation(scene)
initial = sim.initial_diagnostics
migrated = 0
for _ in range(steps):
    sim.step()
    migrated += int(sim.decomposition.moved)
fields = sim.fields()
data = sim.decomposition.gather({name: fields[name] for name in ("gid", "x", "z", "u", "w", "p", "mass", "kind")})
final = sim.diagnostics()
steps_with_migration = sim.decomposition.sum(migrated)
imbalance = sim.decomposition.imbalance(sim.n_owned) if sim.decomposition.size > 1 else 0.0
if MPI.COMM_WORLD.rank == 0:
    np.savez(out, ranks=MPI.COMM_WORLD.size, n_fluid_initial=initial["n_fluid"], n_fluid_final=final["n_fluid"],
             steps_with_migration=steps_with_migration, rebalances=sim.decomposition.rebalances,
             imbalance=imbalance,
             time=sim.time, **data)
sim.close()
