"""Run a scene given as a JSON file for its t_end on however many ranks mpirun gives, save the state (rank 0).

    mpirun -n 2 python tests/mpi/scene_state.py SCENE.json OUT.npz
"""
import json
import sys

import numpy as np
from mpi4py import MPI

import pisph

scene_file, out = sys.argv[1], sys.argv[2]
with open(scene_file) as f:
    sim = pisph.Simulation(pisph.Scene.from_dict(json.load(f)))
sim.run()
fields = sim.fields()
data = sim.decomposition.gather({key: fields[key] for key in ("gid", "x", "z", "u", "w", "p", "kind", "zone")})
if MPI.COMM_WORLD.rank == 0:
    np.savez(out, ranks=MPI.COMM_WORLD.size, time=sim.time, dt=sim.dt, **data)
sim.close()
