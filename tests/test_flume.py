"""The flume parts in a run: the piston follows its trajectory, the damping zone slows what enters it,
the instruments' files and plots are written."""
import math

import numpy as np
import pytest

import pisph
from pisph.damping import DampingZone
from pisph.particles import FLUID, PADDLE
from pisph.scene import Damping


def _flume(**overrides):
    base = {"dx": 0.01, "t_end": 0.3, "tank.length": 3.0, "damping.length": 1.0,
            "fluid": [{"x_min": 0.0, "x_max": 3.0, "z_min": 0.0, "z_max": 0.1}],
            "instruments.crest": {"x_min": 0.2, "x_max": 2.0}, "instruments.profiles": []}
    base.update(overrides)
    return pisph.load_case("solitary_flat", **base)


def test_piston_follows_its_trajectory_and_pushes_the_water():
    # starting the motion later in the stroke (wave_maker trajectory shifted by running to t0/2
    # first would take long): run 0.6 s of the A/d = 0.45 stroke, which moves fastest early
    scene = _flume(**{"wave_maker.amplitude": 0.045, "t_end": 0.6})
    sim = pisph.Simulation(scene)
    start = sim.fields()
    paddle = start["body"] == PADDLE
    sim.run()
    end = sim.fields()
    order0, order1 = np.argsort(start["gid"]), np.argsort(end["gid"])
    moved = end["x"][order1] - start["x"][order0]
    expected = sim.paddle.position(sim.time) - sim.paddle.position(0.0)
    assert expected > 0.02  # 0.6 s into the stroke the piston has moved a measurable distance
    # every piston particle moved by the Newton-solved displacement (to round-off), and only along x
    assert np.abs(moved[paddle[order0]] - expected).max() < 1e-12
    assert np.abs(end["z"][order1] - start["z"][order0])[paddle[order0]].max() == 0.0
    assert np.allclose(end["u"][order1][paddle[order0]], sim.paddle.velocity(sim.time), rtol=1e-2)
    # the water in front of it moves with it: the first fluid column has the piston's speed within
    # 30 % (the depth-mean velocity of the wave under the piston is the piston speed), and no fluid
    # particle got behind the piston face
    fluid = end["kind"] == FLUID
    face = expected
    front = fluid & (end["x"] < face + 2 * scene.dx)
    assert front.sum() > 5
    assert np.mean(end["u"][front]) == pytest.approx(sim.paddle.velocity(sim.time), rel=0.3)
    assert end["x"][fluid].min() > face


def test_damping_profiles():
    zone = DampingZone(Damping(1.0, beta=2.0, profile="paper"), tank_length=3.0, depth=0.1, gravity=9.81)
    x = np.array([1.0, 2.0, 2.5, 3.0])
    # Eq. (25-26): 1 - exp(-beta (L - (x - x0))), whatever dt; 1 outside the zone
    expected = [1.0, 1 - math.exp(-2.0), 1 - math.exp(-1.0), 0.0]
    assert zone.factor(x, 0.01) == pytest.approx(expected)
    smooth = DampingZone(Damping(1.0, beta=2.0), tank_length=3.0, depth=0.1, gravity=9.81)
    rate = 2.0 * math.sqrt(9.81 / 0.1)  # beta sqrt(g/d) at the end wall
    f = smooth.factor(x, 0.01)
    assert f[:2] == pytest.approx([1.0, 1.0])  # no jump at the zone entrance
    assert f[2] == pytest.approx(math.exp(-0.25 * rate * 0.01))  # s^2 = 1/4 half way in
    assert f[3] == pytest.approx(math.exp(-rate * 0.01))
    # the same damping per unit time whatever the step: two steps of dt = one of 2 dt
    assert smooth.factor(x, 0.005) ** 2 == pytest.approx(smooth.factor(x, 0.01))
    u = np.ones(4)
    w = np.ones(4)
    smooth.apply(x, u, w, np.array([True, True, True, False]), 0.01)
    assert u[:3] == pytest.approx(f[:3]) and u[3] == 1.0  # solids are not touched


def test_instrument_files_and_plots_are_written(tmp_path):
    scene = _flume(**{"t_end": 0.1, "instruments.interval": 0.02})
    sim = pisph.Simulation(scene, output_dir=tmp_path)
    sim.run()
    sim.close()
    gauges = np.genfromtxt(tmp_path / "gauges.csv", delimiter=",", names=True)
    assert set(gauges.dtype.names) == {"time", *(g.name for g in scene.instruments.gauges)}
    assert gauges["time"][0] == 0.0 and gauges["time"][-1] == pytest.approx(0.1)
    # one sample at the first step at or after each multiple of the interval (steps are ~0.007 s here)
    multiples = 0.02 * np.arange(gauges["time"].size)
    assert np.all(gauges["time"] >= multiples - 1e-9) and np.all(gauges["time"] - multiples < 0.01)
    # before the wave arrives the column gauges read the still level (within a particle spacing's
    # worth of the first steps' settling: the surface particles settle by ~1e-4 m)
    assert np.abs(gauges["x10d"]).max() < 1e-3
    for name in ("probes.csv", "crest.csv", "crest_envelope.csv"):
        assert (tmp_path / name).is_file()
    import h5py
    with h5py.File(tmp_path / "particles.h5") as f:
        assert f["instruments/gauges/x10d"].shape == gauges["x10d"].shape
        assert "probes/floor_10d/p_dynamic" in f["instruments"]
    from pisph.plots import plot_run
    written = plot_run(tmp_path)
    assert {p.name for p in written} == {"gauges.png", "crest.png", "probes.png"}
    assert all(p.stat().st_size > 1000 for p in written)


@pytest.mark.slow
@pytest.mark.xfail(strict=True, raises=AssertionError, reason="measured reflection at x = 10 d: 31 % of the incident height (smooth "
                   "zone, 2 m), 36 % (paper's formula, 2 m), 54 % (paper's, 1 m); a bare wall (3 m flume): 85 %. "
                   "Velocity damping keeps the wave's mass: it piles up in the zone and runs back")
def test_damping_zone_reflects_less_than_5_percent():
    # A/d = 0.2, dx = d/10, flume 4 m with a 2 m zone; the gauge at x = 1 m sees the incident crest at
    # t ~ 1.85 s and whatever comes back from the zone before the end (t = 7.5 s; the wave would be back
    # from a bare wall at ~7.4 s).
    scene = _flume(**{"t_end": 7.5, "tank.length": 4.0, "damping.length": 2.0,
                      "fluid": [{"x_min": 0.0, "x_max": 4.0, "z_min": 0.0, "z_max": 0.1}],
                      "instruments.crest": {"x_min": 0.2, "x_max": 3.9}})
    sim = pisph.Simulation(scene)
    sim.run()
    records = sim.instruments.records()
    time, eta = records["time"], records["gauges"]["x10d"]
    incident = eta[time < 3.0].max()
    reflected = eta[time > 3.0].max()
    assert incident == pytest.approx(0.02, rel=0.1)
    assert reflected < 0.05 * incident
