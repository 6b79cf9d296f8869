"""The default scheme's noise filter (`Projection.filter_noise`): u* -= eps (u* - <u*>), <u*> the local linear fit of
the fluid's velocity. It must leave a linear flow alone, not average across the edge of a porous zone, and take its
share of the particle-scale part; it is what holds the dam break's energy at small steps (tests/test_dam_break.py)."""
import numpy as np
import pytest

import pisph
from pisph.kernels import SUPPORT_RADIUS, kernel_id, kernel_value
from pisph.neighbours import build_neighbour_list
from pisph.particles import FLUID

DX = 0.01


@pytest.fixture(scope="module")
def tank():
    scene = pisph.load_case("still_water", **{"dx": DX, "tank.length": 0.2, "tank.height": 0.15, "scheme": "pisph",
                                              "fluid": [{"x_min": 0.0, "x_max": 0.2, "z_min": 0.0, "z_max": 0.1}]})
    sim = pisph.Simulation(scene)
    yield sim
    sim.close()


def _filter(sim, u, w):
    p, n, projection = sim.particles, sim.n_owned, sim.projection
    nl = projection.near(build_neighbour_list(p.x, p.z, projection.support), p.x, p.z)
    return projection.filter_noise(p, nl, u, w, n)


def test_a_uniform_and_a_linear_flow_pass_the_filter_unchanged(tank):
    p = tank.particles
    fluid = p.kind == FLUID
    uniform = np.where(fluid, 0.3, 0.0)
    u, w = _filter(tank, uniform, -uniform)
    assert np.abs(u - uniform).max() < 1e-12 and np.abs(w + uniform).max() < 1e-12  # round-off only
    # a linear flow (a strain and a shear) passes at every fluid particle by the walls and at the free surface
    # too, where the support is cut (a Shepard average there is biased by a share of h |grad u|); the particles
    # in the tank's corners (7 neighbours, fewer than the fit's FIT_NEIGHBOURS) take the Shepard average
    strain, shear = np.where(fluid, p.x - 0.1, 0.0), np.where(fluid, 2.0 * p.z, 0.0)
    u, w = _filter(tank, strain, shear)
    reach = SUPPORT_RADIUS * tank.scene.h
    corner = ((p.x < reach) | (p.x > 0.2 - reach)) & ((p.z < reach) | (p.z > 0.1 - reach))
    fitted = fluid & ~corner
    assert fitted.sum() > 0.8 * fluid.sum()
    assert np.abs(u - strain)[fitted].max() < 1e-12 and np.abs(w - shear)[fitted].max() < 1e-12
    assert np.abs(u - strain)[fluid & corner].max() > 1e-6  # the fallback is taken there


def test_clear_water_is_not_averaged_with_a_porous_zones(tank):
    # a slip between the water of a zone (at rest) and the clear water over it (0.5 m/s): each side is uniform,
    # so the filter leaves both as they are; averaged across the edge, the clear water's first rows would lose
    # eps times a share of the slip each step
    p = tank.particles
    fluid = p.kind == FLUID
    zone = p.zone.copy()
    try:
        p.zone[:] = np.where(fluid & (p.z < 0.05), 0, -1)
        slip = np.where(fluid & (p.z >= 0.05), 0.5, 0.0)
        u, _ = _filter(tank, slip, np.zeros(len(p)))
        assert np.abs(u - slip)[fluid].max() < 1e-12
    finally:
        p.zone[:] = zone


def test_the_filter_takes_its_share_of_a_checkerboard(tank):
    # u* alternating +-1 from particle to particle (the lattice's particle-scale mode): at an interior particle the
    # filter leaves 1 - eps (1 - s) of it, s the kernel average of the alternating sign over the support (on a
    # full, symmetric support the linear fit's value is that average), here summed by brute force over the
    # lattice, apart from the kernel sums of the code
    p, scene = tank.particles, tank.scene
    fluid = np.flatnonzero(p.kind == FLUID)
    sign = np.zeros(len(p))
    sign[fluid] = (-1.0) ** (np.rint(p.x[fluid] / DX - 0.5) + np.rint(p.z[fluid] / DX - 0.5))
    u, w = _filter(tank, sign.copy(), np.zeros(len(p)))
    reach = SUPPORT_RADIUS * scene.h
    kernel = kernel_id(scene.kernel)
    eps = scene.numerics.noise_filter
    checked = 0
    for a in fluid:
        if not (reach < p.x[a] < 0.2 - reach and reach < p.z[a] < 0.1 - reach):
            continue
        r = np.hypot(p.x[fluid] - p.x[a], p.z[fluid] - p.z[a])
        weights = np.array([kernel_value(d, scene.h, kernel) for d in r])
        s = float((weights * sign[fluid]).sum() / weights.sum()) * sign[a]
        assert u[a] == pytest.approx(sign[a] * (1.0 - eps * (1.0 - s)), rel=1e-12)
        checked += 1
    assert checked >= 10
    assert np.all(w == 0.0)
