"""The collapse of a water column (issue: ISPH core): bounded, volume-conserving, a surge front series."""
import csv
import math

import numpy as np
import pytest

import pisph
from pisph import SceneError
from pisph.schemes import DEFAULT_SCHEME, scheme_variant

COLUMN = 0.146  # column width a of cases/dam_break.toml


def _run(tmp_path=None, **overrides):
    scene = pisph.load_case("dam_break", **overrides)
    sim = pisph.Simulation(scene, output_dir=tmp_path)
    sim.run()
    return scene, sim


def _inside_tank(scene, sim):
    """No fluid particle got past the first layer of wall particles, at any step.

    The wall particles sit dx/2 behind the wall lines; a fluid particle may come closer to
    them than the lattice spacing (measured: up to 0.25 dx past the line at impact), but
    one past their centres has gone through the wall."""
    fields = sim.fields()
    fluid = fields["kind"] == 0
    x, z = fields["x"][fluid], fields["z"][fluid]
    inside = np.all((x > -scene.dx / 2) & (x < scene.tank.length + scene.dx / 2) & (z > -scene.dx / 2))
    return bool(inside) and max(row["wall_penetration"] for row in sim.history) < scene.dx / 2


def test_dam_break_runs_to_the_end(tmp_path):
    scene, sim = _run(tmp_path, dx=COLUMN / 20)  # 20 particles across, the case's 1 s
    assert sim.time == pytest.approx(scene.t_end)
    assert _inside_tank(scene, sim)
    initial, final = sim.initial_diagnostics, sim.diagnostics()
    assert final["n_fluid"] == initial["n_fluid"]
    # The criterion: volume conserved within 1 %.
    assert final["volume"] == pytest.approx(initial["volume"], rel=0.01)

    with open(tmp_path / "timeseries.csv") as handle:
        rows = list(csv.DictReader(handle))
    t = np.array([float(r["time"]) for r in rows])
    front = np.array([float(r["front_x"]) for r in rows])
    assert t[-1] == pytest.approx(scene.t_end)
    g = scene.physics.gravity
    scaled_t = t * math.sqrt(2 * g / COLUMN)
    # Ritter's ideal dam-break front, 2 sqrt(g H) with H = 2a, bounds any real front from above.
    ritter = COLUMN + 2 * math.sqrt(g * 2 * COLUMN) * t
    before_wall = front < scene.tank.length - scene.dx
    assert np.all(front[before_wall] <= ritter[before_wall] + scene.dx)
    # Martin & Moyce's fronts reach x = 4a (the wall) near T = t sqrt(2g/a) = 3; allow up to 3.6.
    arrival = scaled_t[np.argmax(front >= scene.tank.length - 1.5 * scene.dx)]
    assert 2.4 < arrival < 3.6
    # The snapshots are in the HDF5 file, every 0.05 s.
    import h5py
    with h5py.File(tmp_path / "particles.h5") as h5:
        frames = sorted(h5["frames"])
        assert len(frames) == round(scene.t_end / scene.output.interval) + 1
        last = h5["frames"][frames[-1]]
        assert set(last) >= {"x", "z", "u", "w", "p", "rho", "kind", "free_surface", "gid"}


@pytest.mark.parametrize("overrides", [
    pytest.param({"courant": 0.1}, marks=pytest.mark.slow), {"courant": 0.5},  # slow: 12-20 s validation runs
    pytest.param({"h_factor": 1.2}, marks=pytest.mark.slow), pytest.param({"h_factor": 1.8}, marks=pytest.mark.slow),
    {"particles_across": 4},
    pytest.param({"particles_across": 40}, marks=pytest.mark.slow),  # 100 s: a validation run
], ids=lambda o: "-".join(f"{k}{v}" for k, v in o.items()))
def test_dam_break_stays_bounded_at_the_extremes(overrides):
    overrides = dict(overrides)
    across = overrides.pop("particles_across", 20)
    scene, sim = _run(dx=COLUMN / across, t_end=0.4, **overrides)  # past the wall impact at t ~ 0.26 s
    assert _inside_tank(scene, sim)
    # Bounded: no particle leaves (the run would raise), and the kinetic energy never exceeds the
    # potential energy the column started with (all the energy there is).
    potential = sim.initial_diagnostics["potential_energy"]
    assert max(row["kinetic_energy"] for row in sim.history) < potential


def test_the_default_scheme_runs_the_dam_break_through_the_impact_and_the_run_up():
    # 20 across to T = t sqrt(2 g / a) = 8, past the wall impact (T ~ 3) and the run-up. Before films on walls fell
    # freely and shifting kept off walls (`free_surface.unsupported`, `shifting.py`), the `pisph` scheme blew up
    # here at T = 5.1 (a particle at 66 m/s, single particles sliding up the side walls). Bounds: the largest speed
    # within 3 times Ritter's front speed 2 sqrt(2 g a) = 3.4 m/s (measured 4.6 m/s, the run-up jet); the energy
    # never above the initial, the criterion (measured peak 0.9991 at T = 0.07; the step sequence alone moves
    # it by a few 1e-4; before the skin's half correction and the filter at 0.1, 1.0012 at T = 2.0, while the column
    # collapses: docs/validation.md, "The collapse's last gain").
    _runs_to_T8_within(20, 0.2, 0.0)


@pytest.mark.slow  # 1900 steps, about 1.5 minutes
def test_the_default_scheme_holds_the_dam_breaks_energy_at_small_steps():
    # Courant 0.1: the gain made a step after the impact (the PPE's particle-scale kicks) piled up to 2.6-3.9 times
    # the initial energy, or a blow-up, before the noise filter (`Projection.filter_noise`); with it at 0.05 and P = 0
    # where the water ends the collapse still rose to 1.0036 at T = 2.05. Measured with the filter at 0.1 and half the
    # skin's density error corrected a step: peak 0.9998 at T = 0.04, 0.83 left at T = 8
    # (bench/dam_break_energy.py --courant 0.1). Bound: never above the initial, the criterion.
    _runs_to_T8_within(20, 0.1, 0.0)


def _runs_to_T8_within(across: int, courant: float, gain: float) -> None:
    g = 9.81
    scene, sim = _run(dx=COLUMN / across, t_end=8.0 / math.sqrt(2 * g / COLUMN), courant=courant)
    assert scene.numerics.name == DEFAULT_SCHEME
    assert sim.time == pytest.approx(scene.t_end)
    assert _inside_tank(scene, sim)
    assert max(row["max_speed"] for row in sim.history) < 3 * 2 * math.sqrt(2 * g * COLUMN)
    start = sim.initial_diagnostics["potential_energy"]
    assert max(row["kinetic_energy"] + row["potential_energy"] for row in sim.history) < (1 + gain) * start


def test_p_zero_on_the_surface_particles_is_what_the_collapse_gains_energy_from():
    # The default scheme's "robin" surface condition puts P = 0 where the water ends, dx/2 beyond the surface
    # particles (`ppe_assembly._surface_row`). P = 0 on the particles themselves ("dirichlet"), about dx/2 inside the
    # water, is a first-order error the collapse gains energy from: measured 1.0133 of the initial energy at 20
    # across to T = 8 with the noise filter at 0.05 (docs/validation.md, "The surface condition"). Bound 0.5 % above
    # the initial, where the default stays below it.
    g = 9.81
    scene, sim = _run(dx=COLUMN / 20, t_end=8.0 / math.sqrt(2 * g / COLUMN),
                      **scheme_variant(DEFAULT_SCHEME, surface_condition="dirichlet"))
    assert sim.time == pytest.approx(scene.t_end)
    assert _inside_tank(scene, sim)
    start = sim.initial_diagnostics["potential_energy"]
    assert max(row["kinetic_energy"] + row["potential_energy"] for row in sim.history) > 1.005 * start


@pytest.mark.parametrize("overrides,key", [
    ({"courant": 0.05}, "courant"), ({"courant": 0.6}, "courant"),
    ({"h_factor": 2.0}, "h_factor"), ({"h_factor": 1.0 - 0.01}, "h_factor"),
])
def test_dam_break_outside_the_stable_range_is_refused(overrides, key):
    with pytest.raises(SceneError, match=key):
        pisph.load_case("dam_break", **overrides)


@pytest.mark.slow
def test_dam_break_at_40_across_loses_energy_and_keeps_volume():
    # 40 particles across, 1 s (T = 11.5), one rank: the flow only dissipates, so
    # kinetic + potential energy must not rise above its start by more than the 1 % that the
    # energy of a still, settling lattice moves by (measured peak under `pisph`, bench/dam_break_energy.py --across 40:
    # E/E0 = 0.9998 at T = 1.93, the collapse; 1.0007 with the noise filter at 0.05 and the skin's density error
    # corrected whole; with P = 0 on the surface particles 1.0067, a first-order error that halves with dx; under
    # `impact` 0.996 at T = 2.8).
    scene, sim = _run(dx=COLUMN / 40)
    assert _inside_tank(scene, sim)
    start = sim.initial_diagnostics["potential_energy"]
    energy = [row["kinetic_energy"] + row["potential_energy"] for row in sim.history]
    assert max(energy) < 1.01 * start
    assert sim.diagnostics()["volume"] == pytest.approx(sim.initial_diagnostics["volume"], rel=0.01)
