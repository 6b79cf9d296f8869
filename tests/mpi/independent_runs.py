"""Every rank runs a scene of its own on MPI.COMM_SELF (an ensemble in one mpirun): rank r runs the
dam break for STEPS[r] steps and saves its state by gid to OUT_DIR/rank{r}.npz.

    mpirun -n 2 python tests/mpi/independent_runs.py OUT_DIR STEPS0,STEPS1 [key=value ...]
"""
import sys
from pathlib import Path

import numpy as np
from mpi4py import MPI

import pisph
from pisph.cli import parse_overrides

out, steps = Path(sys.argv[1]), [int(s) for s in sys.argv[2].split(",")]
rank = MPI.COMM_WORLD.rank
sim = pisph.Simulation(pisph.load_case("dam_break", **parse_overrides(sys.argv[3:])), comm=MPI.COMM_SELF)
for _ in range(steps[rank]):
    sim.step()
fields = sim.fields()
np.savez(out / f"rank{rank}.npz", ranks=sim.decomposition.size, time=sim.time,
         **{name: fields[name] for name in ("gid", "x", "z", "u", "w", "p")})
sim.close()
