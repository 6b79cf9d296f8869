"""A solitary wave on a flat bed (`solitary_flat`): the wave the piston makes and how it travels.

The issue's criteria, measured at the column gauges 5 and 25 depths from the piston's start:
crest height at 5 d within 3 % of A; crest speed between them within 2 % of sqrt(g (d + A));
crest height at 25 d within 5 % of the one at 5 d. Met at A/d = 0.2 with the paper's (Boussinesq)
trajectory, and at 0.45 with Grimshaw's third-order one. At 0.45 the Boussinesq trajectory makes a crest
of 1.014 A at 5 d that then sheds height (0.968 A at 25 d, 4.6 %) and travels 2.0 % slower than
sqrt(g (d + A)), both on the edge of the bounds: what is tested of it is that it sheds more and travels slower
than Grimshaw's wave, the reason the cases use Grimshaw's; Rayleigh's keeps its height over 20 d
(0.5 %) at 1.007 of the speed, but starts 3.7 % above A. Slow: about 3-9 minutes per run, one run per
A/d and piston trajectory (4 runs).
"""
import math

import numpy as np
import pytest

import pisph
from waves import crest

DEPTH = 0.1


def test_crest_of_a_sampled_sech2():
    # the refinement recovers the crest of a sampled solitary profile far better than the sample spacing
    t = np.arange(0.0, 4.0, 0.01)
    eta = 0.02 / np.cosh(3.0 * (t - 2.0037)) ** 2
    height, when = crest(t, eta)
    assert height == pytest.approx(0.02, rel=1e-3)
    assert when == pytest.approx(2.0037, abs=1e-3)


@pytest.fixture(scope="module")
def solitary(tmp_path_factory):
    """The case run at a given A/d (once per module: the height, speed and decay tests share it)."""
    runs = {}

    def run(ratio, theory="boussinesq"):
        if (ratio, theory) not in runs:
            amplitude = ratio * DEPTH
            scene = pisph.load_case("solitary_flat", **{"wave_maker.amplitude": amplitude, "wave_maker.theory": theory})
            sim = pisph.Simulation(scene, output_dir=tmp_path_factory.mktemp(f"solitary_{ratio}_{theory}"))
            sim.run()  # to t_end = 3.5 s: a blow-up fails the test here
            records = sim.instruments.records()
            sim.close()
            time = records["time"]
            runs[ratio, theory] = (amplitude, crest(time, records["gauges"]["x5d"]),
                                   crest(time, records["gauges"]["x25d"]))
        return runs[ratio, theory]
    return run


# The bounds are the flume issue's (module docstring). Measured under `pisph` (2026-12-24, commit 21f51b0, 1 rank):
# A/d = 0.2, Boussinesq: 1.0085 A at 5 d, 2.77 % lost to 25 d, speed 0.9904 sqrt(g (d + A)); A/d = 0.45, Grimshaw:
# 0.9910 A, 1.26 %, 0.9857; Boussinesq: 1.0059 A, 5.25 %, 0.9738. Earlier runs: docs/validation.md#solitary_flat.
WAVES = [(0.2, "boussinesq"), (0.45, "grimshaw")]


@pytest.mark.slow
@pytest.mark.parametrize("ratio, theory", [(0.2, "boussinesq"), (0.45, "grimshaw"), (0.45, "boussinesq")])
def test_crest_height_at_5_depths(ratio, theory, solitary):
    amplitude, (h5, _), _ = solitary(ratio, theory)
    assert h5 == pytest.approx(amplitude, rel=0.03)


@pytest.mark.slow
@pytest.mark.parametrize("ratio, theory", WAVES)
def test_crest_speed(ratio, theory, solitary):
    amplitude, (_, t5), (_, t25) = solitary(ratio, theory)
    speed = (2.5 - 0.5) / (t25 - t5)
    assert speed == pytest.approx(math.sqrt(9.81 * (DEPTH + amplitude)), rel=0.02)


@pytest.mark.slow
@pytest.mark.parametrize("ratio, theory", WAVES)
def test_crest_keeps_its_height_over_20_depths(ratio, theory, solitary):
    _, (h5, _), (h25, _) = solitary(ratio, theory)
    assert h25 == pytest.approx(h5, rel=0.05)


@pytest.mark.slow
def test_rayleigh_trajectory_keeps_the_large_wave_over_20_depths(solitary):
    # wave_maker.theory = "rayleigh" (Guizien & Barthelemy 2002): the piston pushes Rayleigh's wider
    # wave, which travels without the Boussinesq wave's adjustment. Measured at A/d = 0.45 (d/20, the case's
    # settings): 1.037 / 1.051 / 1.047 / 1.042 / 1.031 A from 5 to 25 d (0.5 % lower after 20 d), speed
    # 1.007 sqrt(g (d + A)); its crest at 5 d (3.7 % above A) is not asserted here.
    amplitude, (h5, t5), (h25, t25) = solitary(0.45, "rayleigh")
    assert h25 == pytest.approx(h5, rel=0.05)
    assert (2.5 - 0.5) / (t25 - t5) == pytest.approx(math.sqrt(9.81 * (DEPTH + amplitude)), rel=0.02)


@pytest.mark.slow
def test_the_papers_trajectory_sheds_the_large_wave_that_grimshaws_keeps(solitary):
    # The known limit the cases avoid with wave_maker.theory = "grimshaw" (README, Known limits): at A/d = 0.45 the
    # Boussinesq stroke's wave loses 4.6 % of its height from 5 to 25 d and travels at 0.980 sqrt(g (d + A)),
    # Grimshaw's keeps it (+0.7 %) at 0.995 (2026-12-21, P = 0 on the surface particles; 2026-12-24 under `pisph`:
    # 5.25 % against 1.26 %, 0.974 against 0.986; docs/validation.md#solitary_flat). Bounds: half the 2026-12-21 gaps,
    # 0.026 in h25/h5 and 0.0075 in speed; the 2026-12-13 runs had gaps of 0.058 and 0.017.
    def measures(theory):
        amplitude, (h5, t5), (h25, t25) = solitary(0.45, theory)
        return h25 / h5, (2.5 - 0.5) / (t25 - t5) / math.sqrt(9.81 * (DEPTH + amplitude))
    (kept_b, speed_b), (kept_g, speed_g) = measures("boussinesq"), measures("grimshaw")
    assert kept_b < kept_g - 0.026
    assert speed_b < speed_g - 0.0075
