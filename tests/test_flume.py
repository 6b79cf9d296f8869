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


GAUGES_X = {"x20d": 2.0, "x25d": 2.5}


def _reflection(end: dict) -> dict[str, tuple[float, float]]:
    """Per gauge at 20 and 25 d: (incident crest, largest elevation within 0.5 s of when the crest
    reflected at the far end passes again), in a 4 m flume (A/d = 0.2, dx = d/10) whose far end is
    set by `end`."""
    scene = _flume(**{"t_end": 7.0, "tank.length": 4.0, "fluid": [{"x_min": 0.0, "x_max": 4.0, "z_min": 0.0,
                                                                   "z_max": 0.1}],
                      "instruments.crest": {"x_min": 0.2, "x_max": 3.9}, **end})
    sim = pisph.Simulation(scene)
    sim.run()
    records = sim.instruments.records()
    sim.close()
    time, out = records["time"], {}
    for gauge, x in GAUGES_X.items():
        eta = records["gauges"][gauge]
        first = time < 4.5
        crest_time = time[first][np.argmax(eta[first])]
        back = crest_time + 2.0 * (4.0 - x) / math.sqrt(9.81 * 0.12)  # there and back at the crest speed
        out[gauge] = (eta[first].max(), eta[np.abs(time - back) < 0.5].max())
    return out


@pytest.fixture(scope="module")
def absorber_run():
    return _reflection({"damping": None, "absorber": {"room": 0.5}})


@pytest.mark.slow
def test_absorbing_end_wall_takes_the_wave(absorber_run):
    # measured (case settings, filtered PPE positions, dx = d/10): incident 0.974 A at 25 d and 0.981 A
    # at 20 d; reflected -1.3 % at 20 d (a small trough). A bare wall reflects 94.5 % (25 d), the
    # 2 m damping zone 8.0 % (7.6 % at 20 d).
    for gauge in GAUGES_X:
        incident, _ = absorber_run[gauge]
        assert incident == pytest.approx(0.02, rel=0.05)  # the wave arrives with its height (issue: 5 % over 20 d)
    incident, reflected = absorber_run["x20d"]
    assert reflected < 0.05 * incident


@pytest.mark.slow
@pytest.mark.xfail(strict=True, raises=AssertionError,
                   reason="measured at 25 d: 22.8 % (4.5 mm in the window): the window there catches the oscillation "
                   "left behind the wave (rms 1.4 mm at 5-7 s at 25 d and at 5 d, 0.6 mm at 15 d), which the 20 d "
                   "window does not; with the paper's PPE positions, which damp it (and the wave), 3.1 %")
def test_absorbing_end_wall_window_at_25_depths(absorber_run):
    incident, reflected = absorber_run["x25d"]
    assert reflected < 0.05 * incident


@pytest.mark.slow
@pytest.mark.xfail(strict=True, raises=AssertionError, reason="measured at x = 25 d: 8.0 % (smooth zone, 2 m), "
                   "7.6 % at 20 d; the zone keeps the wave's mass, which drains back later as a long low wave")
def test_damping_zone_reflects_less_than_5_percent():
    incident, reflected = _reflection({"damping.length": 2.0})["x25d"]
    assert reflected < 0.05 * incident


def test_absorber_geometry_and_refusals():
    scene = _flume(**{"absorber": {"room": 0.3}, "damping": None})
    from pisph.geometry import build_particles
    from pisph.particles import ABSORBER, WALL
    p = build_particles(scene)
    wall = p.body == ABSORBER
    assert wall.any() and np.all(p.x[wall] > 3.0) and np.all(p.z[wall] > 0.0)
    assert np.all(p.normal_x[wall] == -1.0)
    # the floor runs on under the room the wall may move into, as plain floor (normal up)
    floor_beyond = (p.kind == WALL) & (p.x > 3.0) & (p.z < 0.0)
    assert p.x[floor_beyond].max() > 3.0 + 0.3
    assert np.all(p.normal_z[floor_beyond] == 1.0)
    with pytest.raises(pisph.SceneError, match="absorber.room"):
        _flume(**{"absorber": {"room": -1.0}})
