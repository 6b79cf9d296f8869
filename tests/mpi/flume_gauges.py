"""Run a short solitary-wave flume with instruments on the slab cut of two ranks; save what they read (rank 0).

    mpirun -n 2 python tests/mpi/flume_gauges.py OUT.npz
"""
import sys

import numpy as np
from mpi4py import MPI

import dataclasses

import pisph
from pisph.geometry import build_particles

out = sys.argv[1]
base = pisph.load_case("solitary_flat", **{
    # Without shifting: its switches (surface rule, shift cap) turn round-off into 1e-8 m differences
    # near the piston within 150 steps (measured, far from the cut), which would hide what this run
    # checks: the instruments' sums across the cut. The rest as in the case (filtered PPE positions).
    "scheme": dataclasses.replace(pisph.get_scheme("pisph"), name="pisph[no shifting]", shifting_coefficient=None,
                                  shifting_max_fraction=None),
    "dx": 0.01, "t_end": 2.3, "solver.ksp_rtol": 1e-10, "solver.correction_rtol": 1e-10,
    "solver.correction_max_it": 500, "tank.length": 3.0,
    "damping.length": 1.0,
    "fluid": [{"x_min": 0.0, "x_max": 3.0, "z_min": 0.0, "z_max": 0.1}], "instruments.crest": {"x_min": 0.2, "x_max": 2.0}})
x = np.sort(build_particles(base).x)
cut = float(x[x.size // 2])  # where two ranks cut the slabs at the start (equal particle counts)
scene = base.with_overrides({
    "instruments.gauges": [{"name": "g_cut", "x": cut}, {"name": "g_cut_nearest", "x": cut, "method": "nearest_surface"}],
    "instruments.probes": [{"name": "p_cut", "x": cut, "z": 0.05}],
    "instruments.profiles": [{"name": "u_cut", "x": cut, "times": [2.0], "points": 21, "z_max": 0.15}]})
sim = pisph.Simulation(scene)
cuts = sim.decomposition.cuts.copy()
sim.run()
records = sim.instruments.records()
if MPI.COMM_WORLD.rank == 0:
    profile = records["profiles"]["u_cut"][0]
    np.savez(out, ranks=MPI.COMM_WORLD.size, gauge_x=cut, cuts=cuts, time=records["time"],
             gauge=records["gauges"]["g_cut"], nearest=records["gauges"]["g_cut_nearest"],
             probe=records["probes"]["p_cut"], profile_u=profile["u"], profile_w=profile["w"],
             crest=records["crest"]["eta_max"], envelope=records["crest"]["envelope"])
sim.close()
