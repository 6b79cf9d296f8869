"""Run a registered case for t_end on however many ranks mpirun gives, save the state by gid (rank 0).

    mpirun -n 2 python tests/mpi/still_state.py CASE OUT.npz [key=value ...]
"""
import sys

import numpy as np
from mpi4py import MPI

import pisph
from pisph.cli import parse_overrides

name, out = sys.argv[1], sys.argv[2]
sim = pisph.Simulation(pisph.load_case(name, **parse_overrides(sys.argv[3:])))
sim.run()
fields = sim.fields()
data = sim.decomposition.gather({key: fields[key] for key in ("gid", "x", "z", "u", "w", "p", "kind")})
if MPI.COMM_WORLD.rank == 0:
    np.savez(out, ranks=MPI.COMM_WORLD.size, time=sim.time, **data)
sim.close()
