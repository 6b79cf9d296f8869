"""A solitary wave on a flat bed (`solitary_flat`): the wave the piston makes and how it travels.

The issue's criteria, measured at the column gauges 5 and 25 depths from the piston's start:
crest height at 5 d within 3 % of A; crest speed between them within 2 % of sqrt(g (d + A));
crest height at 25 d within 5 % of the one at 5 d (not met yet: marked xfail with the measured
decay). Slow: about 2-4 minutes per run.
"""
import math

import numpy as np
import pytest

import pisph

DEPTH = 0.1


def crest(time: np.ndarray, eta: np.ndarray) -> tuple[float, float]:
    """Height and time of the largest elevation, refined by the parabola through the three samples around it."""
    k = int(np.nanargmax(eta))
    if 0 < k < eta.size - 1:
        y0, y1, y2 = eta[k - 1], eta[k], eta[k + 1]
        denominator = y0 - 2 * y1 + y2
        if denominator < 0:
            shift = 0.5 * (y0 - y2) / denominator  # in samples, within (-1/2, 1/2)
            step = 0.5 * (time[k + 1] - time[k - 1])
            return float(y1 - 0.25 * (y0 - y2) * shift), float(time[k] + shift * step)
    return float(eta[k]), float(time[k])


def test_crest_of_a_sampled_sech2():
    # the refinement recovers the crest of a sampled solitary profile far better than the sample spacing
    t = np.arange(0.0, 4.0, 0.01)
    eta = 0.02 / np.cosh(3.0 * (t - 2.0037)) ** 2
    height, when = crest(t, eta)
    assert height == pytest.approx(0.02, rel=1e-3)
    assert when == pytest.approx(2.0037, abs=1e-3)


def _run(ratio, directory):
    amplitude = ratio * DEPTH
    scene = pisph.load_case("solitary_flat", **{"wave_maker.amplitude": amplitude})
    sim = pisph.Simulation(scene, output_dir=directory)
    sim.run()  # to t_end = 3.5 s: a blow-up fails the test here
    records = sim.instruments.records()
    sim.close()
    time = records["time"]
    return amplitude, crest(time, records["gauges"]["x5d"]), crest(time, records["gauges"]["x25d"])


@pytest.mark.slow
@pytest.mark.parametrize("ratio", [0.2, 0.45])
def test_solitary_wave_height_and_speed(ratio, tmp_path):
    # measured (case defaults, 1 rank): A/d = 0.2: crest at 5 d = 0.980 A, speed 0.991 c;
    # A/d = 0.45: 0.988 A, 0.985 c
    amplitude, (h5, t5), (h25, t25) = _run(ratio, tmp_path)
    assert h5 == pytest.approx(amplitude, rel=0.03)
    speed = (2.5 - 0.5) / (t25 - t5)
    assert speed == pytest.approx(math.sqrt(9.81 * (DEPTH + amplitude)), rel=0.02)


@pytest.mark.slow
@pytest.mark.xfail(strict=True, raises=AssertionError, reason="measured crest decay over 20 d: 9.5 % (A/d = 0.2) and 14 % (0.45) with the "
                   "case defaults, 5.6 % at A/d = 0.2 without shifting; the issue asks for 5 %")
@pytest.mark.parametrize("ratio", [0.2, 0.45])
def test_solitary_wave_keeps_its_height_over_20_depths(ratio, tmp_path):
    amplitude, (h5, t5), (h25, t25) = _run(ratio, tmp_path)
    assert h25 == pytest.approx(h5, rel=0.05)
