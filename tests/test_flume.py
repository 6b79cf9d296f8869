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
    zone = DampingZone(Damping(1.0, beta=2.0, profile="paper"), tank_end=3.0, depth=0.1, gravity=9.81)
    x = np.array([1.0, 2.0, 2.5, 3.0])
    # Eq. (25-26): 1 - exp(-beta (L - (x - x0))), whatever dt; 1 outside the zone
    expected = [1.0, 1 - math.exp(-2.0), 1 - math.exp(-1.0), 0.0]
    assert zone.factor(x, 0.01) == pytest.approx(expected)
    smooth = DampingZone(Damping(1.0, beta=2.0), tank_end=3.0, depth=0.1, gravity=9.81)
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


GAUGES_X = {"x15d": 1.5, "x20d": 2.0}
REFLECTION_T_END = 9.0  # a wall at 4 m reflects the crest back past 15 d by 7.4 s (measured), its tail by 8.2 s


def _gauges(length: float, end: dict) -> dict:
    scene = _flume(**{"t_end": REFLECTION_T_END, "tank.length": length,
                      "fluid": [{"x_min": 0.0, "x_max": length, "z_min": 0.0, "z_max": 0.1}],
                      "instruments.crest": {"x_min": 0.2, "x_max": length - 0.1}, **end})
    sim = pisph.Simulation(scene)
    sim.run()
    records = sim.instruments.records()
    sim.close()
    return records


@pytest.fixture(scope="module")
def reference_flume():
    """The same wave in an 8 m flume (its end wall's reflection comes back past 20 d only after 13 s),
    run twice: the second time with ksp_rtol 1e-9 instead of the scheme's 1e-5, a change within the PPE's
    tolerance that lets the particle-scale noise behind the wave decorrelate as any change of the
    scene would."""
    return (_gauges(8.0, {"damping": None}), _gauges(8.0, {"damping": None, "solver.ksp_rtol": 1e-9}))


SAMPLE = 0.01  # s, the gauges' interval
# s: a running mean over 0.3 s keeps a solitary wave (time scale 1/(kc) = 0.24 s) and damps the particle-scale
# noise behind it (two equivalent runs differ there by up to 3 mm unsmoothed, 1.1 mm smoothed)
SMOOTHING = 0.3


def _smoothed(time, eta, grid):
    """eta on a uniform grid (linear interpolation; samples are 0.007-0.015 s apart), then its running mean
    over SMOOTHING (a solitary crest loses 11 % of its height by it, the same for incident and reflected)."""
    width = int(round(SMOOTHING / SAMPLE))
    return np.convolve(np.interp(grid, time, eta), np.ones(width) / width, mode="same")


def _reflection(reference_flume, end: dict) -> dict[str, tuple[float, float, float, float]]:
    """Per gauge at 15 and 20 d of a 4 m flume (A/d = 0.2, dx = d/10) whose far end is set by `end`:
    (incident crest; and of the smoothed records, `_smoothed`: incident crest, reflected height, noise).
    What the end sends back is the difference from the reference flume's record at the same gauge,
    and the reflected height its largest magnitude from 1 s after the incident crest (the wave has
    passed: eta < 1 % A 0.8 m behind the crest) to the end of the run: that leaves out the
    oscillation the piston leaves behind the wave, which both runs share. The noise is the same
    measure between the two reference runs, over the same window: what the method reads when nothing is reflected."""
    records = _gauges(4.0, end)
    return {gauge: _measure(reference_flume, records, gauge) for gauge in GAUGES_X}


def _measure(reference_flume, records, gauge: str) -> tuple[float, float, float, float]:
    reference, twin = reference_flume
    grid = np.arange(0.0, REFLECTION_T_END, SAMPLE)
    eta, ref, other = (_smoothed(r["time"], r["gauges"][gauge], grid) for r in (records, reference, twin))
    after = grid > grid[np.argmax(ref)] + 1.0  # nothing comes back within the reference run
    inside = grid < REFLECTION_T_END - 0.5 * SMOOTHING  # the running mean is whole
    raw = records["gauges"][gauge][records["time"] < grid[after][0]].max()
    return (raw, eta[~after].max(), np.abs(eta - ref)[after & inside].max(), np.abs(other - ref)[after & inside].max())


def _arrived(measured: dict) -> None:
    """The measurement's own condition; not AssertionError, so that an xfail(raises=AssertionError)
    on the reflection bound cannot be met by it."""
    for gauge, (crest, *_) in measured.items():
        if crest != pytest.approx(0.02, rel=0.05):  # the wave arrives with its height (issue: 5 % over 20 d)
            pytest.fail(f"{gauge}: incident crest {crest:.4g} m is not A = 0.02 m within 5 %")


@pytest.mark.slow
def test_reflection_measurement_sees_a_wall(reference_flume):
    # the method itself: a bare end wall sends back nearly all of the wave (measured, smoothed: 100.9 %
    # at 15 d, 100.3 % at 20 d)
    measured = _reflection(reference_flume, {"damping": None})
    _arrived(measured)
    for _, incident, reflected, _ in measured.values():
        assert reflected > 0.8 * incident


@pytest.mark.slow
def test_two_equivalent_runs_agree_behind_the_wave(reference_flume):
    # A reflection of 5 % can be read only if two equivalent runs differ by well under that: 2 % of A.
    # Measured (smoothed): below 0.05 % of A at 15 and 20 d (the runs differ by 3.5e-6 m in the positions
    # after 1 s, and that difference no longer grows behind the wave). With the density-invariant source
    # and Eq. (20) it was 5.6 / 5.8 %: the noise the stopped piston left in the water grew and decorrelated.
    for gauge in GAUGES_X:  # the reference run measured against itself: no reflection, only the noise
        _, incident, _, noise = _measure(reference_flume, reference_flume[0], gauge)
        assert noise < 0.02 * incident


@pytest.mark.slow
def test_absorbing_end_wall_takes_the_wave(reference_flume):
    # Measured (smoothed difference from the 8 m flume): 2.0 % at 15 d, 3.6 % at 20 d (1.9 / 2.4 % before the
    # umbrella free surface). With the density-invariant source and Eq. (20): 18.5 / 20.9 %, most of it the
    # +-5 mm the disordered water in front of the moved wall kept oscillating by after the wave, which the
    # wall followed.
    measured = _reflection(reference_flume, {"damping": None, "absorber": {"room": 0.5}})
    _arrived(measured)
    assert all(reflected < 0.05 * incident for _, incident, reflected, _ in measured.values())


@pytest.mark.slow
@pytest.mark.xfail(strict=True, raises=AssertionError, reason="measured, smoothed: 27.3 % at 15 d, 26.0 % at 20 d "
                   "(2 m smooth zone from x = 2 m; its entrance reflects too); the zone holds back the wave's mass, "
                   "which drains back as a long wave: a velocity damping cannot pass on the volume a solitary wave "
                   "carries. The absorbing end wall does (above)")
def test_damping_zone_reflects_less_than_5_percent(reference_flume):
    measured = _reflection(reference_flume, {"damping.length": 2.0})
    _arrived(measured)
    assert all(reflected < 0.05 * incident for _, incident, reflected, _ in measured.values())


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


def test_absorbing_wall_moves_with_the_wave_at_the_wall_not_at_its_gauge(monkeypatch):
    # The wall reads eta delta = 4 dx in front of itself; a wave travelling at c is there delta / c
    # before it reaches the wall, so the wall must move with the reading of delta / c ago. Fed a
    # solitary wave (A/d = 0.2) that the column gauge would read exactly, its velocity is the
    # depth-mean velocity c eta / (d + eta) of the wave at the wall line.
    import pisph.bodies as absorber
    scene = _flume(**{"absorber": {"room": 0.3}, "damping": None})
    d, g, amplitude = scene.still_water_depth, scene.physics.gravity, 0.02
    k, c = math.sqrt(3 * amplitude / (4 * d ** 3)), math.sqrt(g * (d + amplitude))
    t = {"now": 0.0}

    def eta(x, time):
        return amplitude / np.cosh(k * (x - 2.0 - c * time)) ** 2  # crest at x = 2 m at t = 0

    monkeypatch.setattr(absorber, "water_depth", lambda x, *args: d + eta(np.asarray(x), t["now"]))
    wall = absorber.AbsorbingWall(scene, decomposition=None)
    dt, errors = 0.004, []
    for step in range(int(1.5 / dt)):  # the crest reaches the wall (3 m) at t = 0.92 s
        t["now"] = step * dt
        u = wall.measure(None, 0, t["now"])
        at_wall = eta(wall.start, t["now"])
        expected = math.sqrt(g * (d + at_wall)) * at_wall / (d + at_wall)
        errors.append(u - expected)  # (measure() does not move the wall: its gauge stays put)
    peak = math.sqrt(g * (d + amplitude)) * amplitude / (d + amplitude)
    # what is left (measured 0.6 % of the peak): the local celerity sqrt(g (d + eta)) that sets the delay
    # instead of the wave's c (exact at the crest, up to 9.5 % too long where eta -> 0) and the linear
    # interpolation between readings 0.004 s apart; 2 % of the peak velocity bounds both. Without the
    # delay the wall runs ahead by delta / c = 0.037 s: an error of 0.77 k delta (measured 11.5 %).
    assert max(abs(e) for e in errors) < 0.02 * peak


def _with_absorbing_wall():
    """A flume simulation with an absorbing end wall (0.3 m of room), and that wall."""
    from pisph.bodies import AbsorbingWall
    sim = pisph.Simulation(_flume(**{"absorber": {"room": 0.3}, "damping": None}))
    wall, = [b for b in sim.bodies if isinstance(b, AbsorbingWall)]
    return sim, wall


def test_wall_penetration_is_measured_from_the_end_wall_where_it_has_moved():
    # The absorbing wall moves out by up to absorber.room and the water follows it: water past the tank's
    # end but in front of the moved wall is not in the wall. Moving the wall and the water behind it 0.1 m out
    # (10 dx) keeps the penetration as it was (< dx/2: every particle starts in front of the wall line);
    # moving the water alone puts it 0.1 m - dx/2 past the wall line (the last particles sit dx/2 inside).
    from pisph.particles import FLUID
    sim, wall = _with_absorbing_wall()
    p, n, dx = sim.particles, sim.n_owned, sim.scene.dx
    near_end = (p.kind[:n] == FLUID) & (p.x[:n] > wall.start - 0.5)
    p.x[:n][near_end] += 0.1
    assert sim.diagnostics()["wall_penetration"] == pytest.approx(0.1 - 0.5 * dx, abs=1e-9)
    wall.position = 0.1
    assert sim.diagnostics()["wall_penetration"] < 0.5 * dx
    sim.close()


def test_a_particle_past_the_moved_end_wall_stops_the_run_and_one_in_front_of_it_does_not():
    # Behind the moved absorbing wall's particles (dx/2 past its line) a particle has left the tank;
    # 0.05 m past the tank's end but in front of a wall moved 0.1 m out it has not.
    from pisph import SimulationError
    from pisph.particles import FLUID
    sim, wall = _with_absorbing_wall()
    p, n = sim.particles, sim.n_owned
    last = int(np.argmax(np.where(p.kind[:n] == FLUID, p.x[:n], -np.inf)))
    p.x[last] = wall.start + 0.05
    wall.position = 0.1
    sim._check_state()  # in front of the wall
    wall.position = 0.0
    with pytest.raises(SimulationError, match=f"particle {int(p.gid[last])} left the tank"):
        sim._check_state()
    sim.close()


def test_the_water_follows_a_receding_end_wall_without_tearing_off_it(monkeypatch):
    # The absorbing wall driven out at 0.2 m/s (reached in 0.1 s): the fluid column next to it keeps its density
    # and no particle under the surface there tests as free surface (P = 0). With the wall moved to r_{n+1} only
    # after the density correction (and the shifting), the correction read the water that followed it as pressed
    # against it and pushed it off by about u_w dt a step: the column's density fell by 0.04 in 0.2 s at the
    # breakwater's wall and particles down to the foot got P = 0 (docs/validation.md#breakwater). Bounds: the
    # column's mean density within 1 % of rho0 after the first 0.1 s (measured: 0.6 % with the wall moved with the
    # fluid, 4.9 % without), and no surface flag more than 3 dx under the surface.
    from pisph.bodies import AbsorbingWall

    def driven(self, p, n, time):
        self.velocity = min(2.0 * time, 0.2)
        return self.velocity

    monkeypatch.setattr(AbsorbingWall, "measure", driven)
    scene = _flume(**{"absorber": {"room": 0.3}, "damping": None, "wave_maker.amplitude": 0.001, "t_end": 0.3})
    sim = pisph.Simulation(scene)
    wall, = [b for b in sim.bodies if isinstance(b, AbsorbingWall)]
    dx, worst_density, deep_flags = scene.dx, 0.0, 0
    while sim.time < 0.3 - 1e-9:
        sim.step()
        p, n = sim.particles, sim.n_owned
        face = wall.start + wall.position
        column = (p.kind[:n] == FLUID) & (p.x[:n] > face - dx)
        surface_z = p.z[:n][column].max()
        deep = column & (p.z[:n] < surface_z - 3 * dx)
        if sim.time > 0.1:
            worst_density = max(worst_density, abs(p.rho[:n][deep].mean() / scene.physics.rho0 - 1.0))
        deep_flags += int(p.free_surface[:n][deep].sum())
    assert wall.position > 0.04  # the wall did recede
    assert worst_density < 0.01
    assert deep_flags == 0
    sim.close()
