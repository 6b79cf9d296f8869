"""A run that cannot go on stops with one clear message and keeps its output."""
import json

import numpy as np
import pytest

import pisph
from pisph import SimulationError


def test_unconverged_pressure_solve_is_an_error_naming_the_cause(tmp_path):
    # Two GMRES iterations cannot reach a relative residual of 1e-12 on a 5 K-unknown PPE.
    scene = pisph.load_case("still_water", dx=0.02, **{"solver.ksp_max_it": 2, "solver.ksp_rtol": 1e-12})
    sim = pisph.Simulation(scene, output_dir=tmp_path)
    with pytest.raises(SimulationError, match="pressure Poisson solve did not converge") as info:
        sim.run()
    assert "\n" not in str(info.value)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert "did not converge" in summary["failure"]
    assert (tmp_path / "particles.h5").is_file()


def test_blow_up_is_detected():
    scene = pisph.load_case("still_water", dx=0.02)
    sim = pisph.Simulation(scene)
    sim.step()
    fluid = np.flatnonzero(sim.particles.kind == 0)
    sim.particles.u[fluid[100]] = 1.0e3  # a particle flung at 1 km/s
    with pytest.raises(SimulationError, match="blow-up"):
        sim.step()


def test_periodic_tank_shorter_than_the_halo_is_refused_naming_the_cause():
    # 5 dx long (a scene may be as short as 4 dx): shorter than two neighbour radii (2 x 2.6 dx and
    # more), a particle's neighbourhood would hold a neighbour and that neighbour's periodic image
    # at once, two entries for one column of its PPE row.
    scene = pisph.load_case("poiseuille", **{"tank.length": 0.005, "fluid": [
        {"x_min": 0.0, "x_max": 0.005, "z_min": 0.0, "z_max": 0.02}]})
    sim = pisph.Simulation(scene)
    with pytest.raises(SimulationError, match=r"periodic tank \(0.005 m\) is shorter than the halo width") as info:
        sim.step()
    assert "\n" not in str(info.value)
