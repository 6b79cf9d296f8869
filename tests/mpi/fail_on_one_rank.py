"""Make rank 1 fail in the middle of a step, in one of two ways; the run must end on every rank.

    mpirun -n 2 python tests/mpi/fail_on_one_rank.py blowup|exception DIR

Each rank that sees a SimulationError writes its message to DIR/rank<N>.txt; the run's output goes to DIR/out.
"""
import sys
import time
from pathlib import Path

import numpy as np
from mpi4py import MPI

import pisph

how = sys.argv[1]
sim = pisph.Simulation(pisph.load_case("dam_break", dx=0.0146, t_end=1.0), output_dir=Path(sys.argv[2]) / "out")
sim.step()
rank = MPI.COMM_WORLD.rank
if rank == 1:
    if how == "blowup":
        fluid = np.flatnonzero(sim.particles.kind[:sim.n_owned] == 0)
        sim.particles.u[fluid[0]] = np.nan  # a non-finite velocity: caught by the shared checks
    else:
        def broken(*args, **kwargs):
            raise RuntimeError("injected failure on rank 1")
        sim.projection.advance = broken  # an unexpected exception inside the step
if rank == 1:
    (Path(sys.argv[2]) / "injected.txt").write_text(repr(time.time()))  # when the failure was set up
try:
    sim.run()
except pisph.SimulationError as exc:
    (Path(sys.argv[2]) / f"rank{rank}.txt").write_text(str(exc))
    sys.exit(3)
