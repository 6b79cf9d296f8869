"""Reference case II (METHOD section 6): a solitary wave over a submerged porous breakwater; the case clock,
the transmission and reflection coefficients, the profiles and windows."""
import json
import math

import numpy as np
import pytest

import pisph
from pisph.instruments import _parabola_peak
from pisph.output import read_table
from pisph.wave_coefficients import coefficients
from test_parallel import _mpirun

G, D = 9.81, 0.106
A = 0.0477  # METHOD's A/d = 0.45: the crest height the case aims at at WG1


def _solitary(t, height, t_crest):
    c = math.sqrt(G * (D + height))
    k = math.sqrt(3 * height / (4 * D ** 3))
    return height / np.cosh(k * c * (t - t_crest)) ** 2


def test_coefficients_of_a_synthetic_record():
    # an incident wave, its reflection back at the incident gauge after the round trip to the structure, a
    # transmitted wave downstream; the reflection and transmission are the same shape scaled (0.2 and 0.6),
    # so height and energy coefficients must both come back to round-off and the tails the windows cut off
    # (sech^2 at > 2 wave lengths: < 1e-3)
    t = np.arange(0.0, 12.0, 0.005)
    height, t_i = 0.045, 2.5
    c = math.sqrt(G * (D + height))
    x_i, x_s, x_t = -1.8, 0.0, 1.8
    eta_i = _solitary(t, height, t_i) + 0.2 * _solitary(t, height, t_i + 2 * (x_s - x_i) / c)
    eta_t = 0.6 * _solitary(t, height, t_i + (x_t - x_i) / c)
    # and the trough a stopping piston sends 1.1 s behind the reflection: outside the reflected window
    eta_i -= 0.2 * _solitary(t, height, t_i + 2 * (x_s - x_i) / c + 1.1)
    out = coefficients(t, eta_i, eta_t, x_i, x_t, x_s, 4.0, D, G)
    assert out["incident_height"] == pytest.approx(height, rel=1e-3)
    assert out["reflection"] == pytest.approx(0.2, abs=2e-3)
    assert out["transmission"] == pytest.approx(0.6, abs=2e-3)
    assert out["reflection_energy"] == pytest.approx(0.2, abs=2e-3)
    assert out["transmission_energy"] == pytest.approx(0.6, abs=2e-3)
    assert out["dissipated_energy"] == pytest.approx(1 - 0.04 - 0.36, abs=3e-3)
    # a reflection larger than the incident wave (a steep structure, a far end sending the wave back) is
    # still told from it: the incident crest is the first one
    big = _solitary(t, height, t_i) + 1.3 * _solitary(t, height, t_i + 2 * (x_s - x_i) / c)
    out = coefficients(t, big, eta_t, x_i, x_t, x_s, 4.0, D, G)
    assert out["incident_height"] == pytest.approx(height, rel=1e-3)
    assert out["reflection"] == pytest.approx(1.3, abs=2e-3)
    # a record that ends before the reflection is back gives no reflection coefficient, not a wrong one
    short = t < t_i + 2.0
    out = coefficients(t[short], eta_i[short], eta_t[short], x_i, x_t, x_s, 4.0, D, G)
    assert out["reflection"] is None and out["transmission"] is None


def test_crest_passage_between_samples():
    # the crest time from three samples about 0.01 s apart, unevenly spaced as steps are: the parabola's vertex
    # is within 0.1 ms of the true crest (the sech^2 crest's quartic term over +-0.01 s moves it by ~20 us);
    # the largest sample alone is up to 5 ms off
    t = np.cumsum(np.r_[0.0, 0.01 * (1 + 0.3 * np.sin(np.arange(99)))])
    eta = _solitary(t, A, 0.4537)
    k = int(np.argmax(eta))
    assert abs(_parabola_peak(t[k - 1:k + 2], eta[k - 1:k + 2]) - 0.4537) < 1e-4


def test_coarse_breakwater_reads_its_clock_profiles_and_window(tmp_path):
    # the case at dx = 0.02 m (5 particles over the depth) up to just after the crest crossed the block:
    # the clock's crest passage, the profiles at their case-clock times and the window's frames
    scene = pisph.load_case("breakwater", dx=0.02, t_end=4.7)
    sim = pisph.Simulation(scene, output_dir=tmp_path)
    summary = sim.run()
    records = sim.instruments.records()
    passage = summary["crest_passage"]
    wg1 = records["gauges"]["WG1"]
    t_wg1 = records["time"][np.argmax(wg1)]
    # the crest travels the 1.8 m from WG1 at the solitary wave's speed sqrt(g (d + H)): within 6 % (at 5
    # particles over the depth the wave runs 5 % slow; at dx = 0.01 m 1 %)
    speed = 1.8 / (passage - t_wg1)
    assert speed == pytest.approx(math.sqrt(G * (D + wg1.max())), rel=0.06)
    profiles = records["profiles"]
    first = profiles["x0cm"][0]
    assert first["requested_time"] == 1.45 and first["time"] == pytest.approx(passage, abs=1e-12)
    # under the crest at the weather face the water moves on, at most at the long-wave speed c H / (d + H)
    wet = np.isfinite(first["u"])
    a = scene.wave_maker.amplitude
    assert 0 < np.nanmean(first["u"][wet]) < math.sqrt(G * (D + a)) * a / (D + a)
    # every requested time not after the end of the run is there, in order
    for pf in scene.instruments.profiles:
        due = [t for t in pf.times if passage + t - 1.45 < scene.t_end]
        assert [rec["requested_time"] for rec in profiles[pf.name]] == due
    frames = records["windows"]["block"]
    assert len(frames) == pytest.approx((4.7 - 3.5) / 0.025 + 1, abs=1)
    assert all(np.all((f["x"] >= -0.15) & (f["x"] <= 0.35)) for f in frames)
    sim.close()
    from pisph.plots import plot_run
    names = {p.name for p in plot_run(tmp_path)}
    assert {"profiles_u.png", "profiles_w.png", "window_block_t1.45.png"} <= names


@pytest.mark.slow
def test_breakwater_at_dx_001_on_two_ranks(tmp_path):
    # the check: the full 8 s at dx = 0.01 m on 2 ranks
    result = _mpirun(2, "-m", "pisph", "case", "breakwater", "dx=0.01", "--out", tmp_path, timeout=3000)
    assert result.returncode == 0, result.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    info = json.loads((tmp_path / "run_info.json").read_text())
    assert summary["failure"] is None and summary["time"] == pytest.approx(8.0)
    assert summary["n_particles"] == info["n_particles"]  # no particle lost
    gauges = read_table(tmp_path / "gauges.csv")
    # the crest at WG1 within 5 % of A. Measured (2 ranks, 2026-12-21): 0.04953 m, 1.038 A; at d/10 the piston's wave
    # comes out about 3 % higher than at the case's d/20 (crest envelope 1.034 A against 1.016 A 0.2 m from the
    # piston; docs/validation.md#breakwater), so the margin to the bound is 1.2 %
    assert gauges["WG1"].max() == pytest.approx(A, rel=0.05)
    assert gauges["WG2"].max() < gauges["WG1"].max()
    # volume to 0.5 % (what the absorbing wall lets out is counted by the tank's moving end)
    assert abs(summary["volume_final"] / summary["volume_initial"] - 1) < 0.005
    k = summary["transmission"]
    assert 0 < k["transmission"] < 1 and 0 < k["reflection"] < k["transmission"]
    assert 0 < k["dissipated_energy"] < 1


def test_observed_order_of_a_known_error():
    # differences made by an error e = C dx^p at the study's three resolutions give p back to 1e-6
    from pisph.convergence import observed_order, rms_difference
    dx = (0.0065, 0.005, 0.0035)
    for p in (0.7, 1.0, 2.0, 3.1):
        e = [0.3 * h ** p for h in dx]
        assert observed_order(dx, e[0] - e[1], e[1] - e[2]) == pytest.approx(p, abs=1e-6)
    assert observed_order(dx, 1.0, 2.0) is None  # differences that grow fit no positive order
    # the RMS difference of two sampled lines, one shifted by 0.1: 0.1, on the overlap only
    x = np.linspace(0, 1, 11)
    assert rms_difference(x, x + 0.1, np.linspace(0.2, 1.0, 5), np.linspace(0.2, 1.0, 5)) == pytest.approx(0.1)


def _fake_run(directory, error, wall):
    """A run folder as a finished breakwater run leaves it, its readings the exact ones plus `error`."""
    directory.mkdir(parents=True)
    t = np.linspace(0.0, 8.0, 801)
    eta = _solitary(t, A, 2.5) + error
    (directory / "gauges.csv").write_text("time,WG1,x0,WG2\n" + "\n".join(
        f"{a},{b},{b},{0.5 * b}" for a, b in zip(t, eta)) + "\n")
    rows = ["name,requested_time,time,z,u,w"]
    for name in ("x-4cm", "x8cm"):
        for z in np.linspace(0.0, 0.15, 31):
            rows.append(f"{name},2.05,4.6,{z},{0.1 + z + error},{0.05 * z - error}")
    (directory / "profiles.csv").write_text("\n".join(rows) + "\n")
    (directory / "summary.json").write_text(json.dumps({"wall_seconds": wall, "time": 8.0, "failure": None,
                                                        "ranks": 2, "steps": 100, "n_particles": 1000,
                                                        "mean_ppe_iterations": 12.5, "volume_initial": 2.0,
                                                        "volume_final": 1.99}))
    (directory / "run_info.json").write_text(json.dumps({"scene": {"t_end": 8.0}}))


def test_convergence_report_finds_the_order_of_a_known_error(tmp_path):
    # readings off the exact ones by 2 dx^2: the table's differences shrink and its observed order is 2
    from pisph.breakwater_study import convergence_report
    from pisph.studies import STUDIES
    runs = STUDIES["breakwater-convergence"].runs
    for run in runs:
        dx = pisph.load_case(run.case, **run.overrides).dx
        _fake_run(tmp_path / run.label, 2.0 * dx ** 2, wall=1.0 / dx)
    convergence_report(tmp_path, runs)
    result = json.loads((tmp_path / "breakwater_convergence.json").read_text())
    assert len(result["triples"]) == len(runs) - 2 >= 2
    for name, orders in result["observed_order"].items():
        assert orders == pytest.approx([2.0] * (len(runs) - 2), abs=1e-3), name
        differences = result["rms_differences"][name]
        assert all(fine < coarse for coarse, fine in zip(differences[:-1], differences[1:]))


def test_tradeoff_report_picks_the_least_error_inside_each_budget(tmp_path):
    # three breakwater runs: the finest is the reference (error 0); inside 1 minute only the cheapest fits
    from pisph.studies import Run
    from pisph.tradeoff import report
    runs = (Run("breakwater/a", "breakwater", {"dx": 0.01}), Run("breakwater/b", "breakwater", {"dx": 0.0065}),
            Run("breakwater/c", "breakwater", {"dx": 0.005}))
    for run, error, wall in zip(runs, (0.004, 0.001, 0.0), (50.0, 500.0, 3000.0)):
        _fake_run(tmp_path / run.label, error, wall)
    report(tmp_path, runs)
    rows = {r["label"]: r for r in json.loads((tmp_path / "tradeoff.json").read_text())}
    assert rows["breakwater/c"]["error"] == 0.0
    assert rows["breakwater/c"]["reference"] and not rows["breakwater/a"]["reference"]
    # eta differs by the constant 0.004 at WG1 and 0.002 at WG2: RMS over both sqrt((0.004^2 + 0.002^2)/2) / A
    assert rows["breakwater/a"]["error"] == pytest.approx(math.sqrt((0.004 ** 2 + 0.002 ** 2) / 2) / A, rel=1e-6)
    table = (tmp_path / "accuracy_vs_cost.md").read_text()
    assert "| 1 minute | breakwater/a" in table and "| 10 minutes | breakwater/b" in table
    assert "| 1 hour | breakwater/c (the reference" in table
    # the summary's volume 2.0 -> 1.99 is -0.50 %, its mean PPE iterations 12.5
    assert rows["breakwater/a"]["volume_change"] == pytest.approx(-0.005) and "| 12.5 | -0.50% |" in table
