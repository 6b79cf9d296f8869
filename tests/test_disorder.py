"""Still water whose particles are out of their lattice: what any flow leaves behind (the fluid the
piston pushed, a broken wave, the water in and around a breakwater) must settle, not boil.

A 1 m x 0.1 m walled tank at dx = d/10 under `solitary_flat`'s numerics, every fluid particle moved
by a seeded uniform random offset of up to 0.05 dx in x and z, run for 6 s (about 5 s each).
"""
import numpy as np
import pytest

import pisph
from pisph.particles import FLUID
from conftest import DENSITY_INVARIANT

DEPTH = 0.1
JITTER = 0.05  # of dx


def _largest_speed(**overrides) -> float:
    scene = pisph.load_case("solitary_flat", **{
        "dx": 0.01, "t_end": 6.0, "tank.length": 1.0, "damping": None, "wave_maker": None,
        "fluid": [{"x_min": 0.0, "x_max": 1.0, "z_min": 0.0, "z_max": DEPTH}],
        "instruments.gauges": [], "instruments.probes": [], "instruments.crest": None, "instruments.profiles": [],
        **overrides})
    sim = pisph.Simulation(scene)
    p, n = sim.particles, sim.n_owned
    fluid = np.flatnonzero(p.kind[:n] == FLUID)
    rng = np.random.default_rng(1)
    half = 0.5 * scene.dx
    p.x[fluid] = np.clip(p.x[fluid] + JITTER * scene.dx * rng.uniform(-1, 1, fluid.size), half, 1.0 - half)
    p.z[fluid] = np.clip(p.z[fluid] + JITTER * scene.dx * rng.uniform(-1, 1, fluid.size), half, DEPTH - half)
    try:
        sim.run()
        f = sim.fields()
    finally:
        sim.close()
    return float(np.hypot(f["u"], f["w"])[f["kind"] == FLUID].max())


def test_disordered_still_water_settles_with_the_flume_scheme():
    # Divergence-free source with the corrected Laplacian (the case's solver block): measured largest
    # speed 1.5e-3 m/s at 6 s (in a 15 s run of the same tank: 4.4e-3 at 0.5 s while the offsets relax,
    # 1.0-1.8e-3 from 2 s to 15 s). Bound 5e-3 m/s (0.5 % of sqrt(g d)): 3.3 times the measured value,
    # 13 times below the paper's source below.
    assert _largest_speed() < 5e-3


@pytest.mark.slow  # a validation of the paper's scheme: the default suite keeps under 10 minutes
def test_disordered_still_water_boils_with_the_papers_source_and_laplacian():
    # The same tank with the paper's pair, the density-invariant source (Eq. 10) and Eq. (20): the speeds
    # fall to 5e-3 m/s by 2 s, then grow at the surface and the walls to 0.064 m/s at 6 s (measured; 0.1 m/s
    # at h = 1.25 dx; the divergence-free source with Eq. (20) reached 0.5 m/s in /tmp runs, the
    # density-invariant one with the corrected Laplacian grows a surface mode, tests/test_stability.py).
    # Eq. (20) is not exact for the hydrostatic pressure on disordered particles (tests/test_operators.py).
    # Bound 2e-2 m/s, 3 times below the measured value.
    assert _largest_speed(**DENSITY_INVARIANT) > 2e-2
