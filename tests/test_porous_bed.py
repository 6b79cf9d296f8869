"""Reference case I (METHOD section 5): a solitary wave over a porous bed, against Packwood & Peregrine
(1980), and the pressure continuity across the bed top."""
import numpy as np
import pytest

import pisph
from pisph.output import read_table
from pisph.studies import DISTANCES, packwood_peregrine
from test_parallel import _mpirun

RHO_G = 1000.0 * 9.81
H_I = 0.11  # the case's wave height
PAIRS = (("P1", "P2"), ("P3", "P4"), ("P5", "P6"))


def test_short_piece_keeps_the_pressure_continuous_across_the_bed_top():
    # the first half second (the piston starting, the bed's water settling): every pair, 2 mm above and
    # below the bed top, reads the same pressure to 5 % of rho0 g H_i (54 Pa, the scale of the wave's
    # dynamic pressure there); a drag that bent the hydrostatic pressure inside the bed, or an interface
    # band that shifted it, would show here first
    sim = pisph.Simulation(pisph.load_case("porous_bed", t_end=0.5))
    sim.run()
    probes = sim.instruments.records()["probes"]
    for above, below in PAIRS:
        a, b = probes[above][1:, 0], probes[below][1:, 0]  # t = 0 has no pressure yet
        assert np.all(np.abs(a - b) < 0.05 * RHO_G * H_I), (above, below, np.abs(a - b).max())
    assert sim.decomposition.sum(int((sim.particles.zone[:sim.n_owned] == 0).sum())) == 1075 * 10
    sim.close()


@pytest.mark.slow
def test_crest_decays_over_the_bed_as_packwood_and_peregrine(tmp_path):
    result = _mpirun(2, "-m", "pisph", "case", "porous_bed", "--out", tmp_path, timeout=3000)
    assert result.returncode == 0, result.stderr
    scene = pisph.load_case("porous_bed")
    zone = scene.porous.zones[0]
    envelope = read_table(tmp_path / "crest_envelope.csv")
    H_i = float(np.interp(3.0, envelope["x"], envelope["eta_max"]))
    assert H_i == pytest.approx(H_I, rel=0.05)  # the piston's wave reaches the bed at the height asked for
    ratio = np.interp(3.0 + DISTANCES, envelope["x"], envelope["eta_max"]) / H_i
    theory = packwood_peregrine(DISTANCES, H_i, 0.4, 0.4, zone.K_p, 1.0e-6, 9.81)
    # the 3 % at every 4 m (the paper's ISPH lies slightly below the theory)
    assert np.all(np.abs(ratio - theory) < 0.03), (ratio, theory)
    probes = read_table(tmp_path / "probes.csv")
    for above, below in PAIRS:
        a, b = probes[f"{above}_p_dynamic"][1:], probes[f"{below}_p_dynamic"][1:]
        # each pair within 5 % of its peak dynamic pressure throughout (METHOD section 6.3)
        assert np.abs(a - b).max() < 0.05 * np.abs(a).max(), (above, np.abs(a - b).max(), np.abs(a).max())
