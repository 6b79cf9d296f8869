"""Linear stability of the still-water step (`pisph.stability`): the modes that grow, read off the
Jacobian of one step about a settled periodic tank 10 x 20 particles (dx = d/20, the flume's solver
block, or the density-invariant one it replaced), in a few seconds instead of seconds of simulated time."""
import numpy as np
import pytest

import pisph
from pisph.stability import growing_modes, step_jacobian, still_surface_modes, surface_growth
from conftest import DENSITY_INVARIANT, scheme_variant

DX = 0.005


FLUME_SCHEME_H = 1.25  # h / dx at which the density-invariant flume scheme keeps a still surface still


def _modes(overrides=DENSITY_INVARIANT, **more):
    """Still water under solitary_flat's solver block and shifting (filtered PPE positions, projected
    update), with `overrides` (the density-invariant scheme unless given), at h = FLUME_SCHEME_H dx
    unless overridden."""
    scene = pisph.load_case("still_water", **{"dx": DX, "h_factor": FLUME_SCHEME_H, "scheme": "pisph",
                                              **overrides, **more})
    return still_surface_modes(scene)[0]


@pytest.mark.slow  # a validation of the paper's scheme (10-30 s): the default suite keeps under 10 minutes
def test_second_layer_mode_grows_with_the_wider_cubic_spline():
    # h = 1.3 dx: a real eigenvalue 1.0128 (growth x12 per second at dt = 5.1 ms): the heights of the
    # second layer's particles alternating from particle to particle (2 dx), a creep (the velocities,
    # in units of dx / dt, carry < 0.1 % of the mode), 56 % of the mode in that layer (measured
    # 2026-12-12). It is what grew in the 1 m tanks of test_wave_damping. Bound: 1.005, 2.6 times below
    # the measured growth, above the monotone modes near the floor (1.0031 after the 40 settling
    # steps; they shrink with longer settling, the surface mode does not).
    modes = _modes(h_factor=1.3)
    top = max(modes, key=lambda m: m.modulus)
    assert not top.oscillating and top.modulus > 1.005
    assert top.layer_energy[1] > 0.4 and top.variable_energy["z"] > 0.9


@pytest.mark.parametrize("courant", [0.1, 0.2])
def test_no_surface_mode_grows_at_the_narrower_kernel_with_the_density_invariant_scheme(courant):
    # h = 1.25 dx: no mode with 30 % or more in the top two layers grows by 1e-3 per step, at the flume's
    # courant number (dt is then the viscous bound, 4.9 ms) and at half of it (smaller steps made the
    # mode grow faster at h = 1.3). Measured over all 800 modes: 5e-5 and 2e-4; the largest modes live
    # near the floor (1.0020 at courant 0.2, 1.0058 at 0.1). h = 1.27: 1e-4 and 0.0068 (its largest,
    # 1.0035 at 0.2, is the creep spread over alternating layers, 13 % in the top two); h = 1.29:
    # 0.0096 and 0.0136. Bound 1e-3: 5 times the measured value at 0.1.
    assert surface_growth(_modes(courant=courant)) < 1e-3


@pytest.mark.parametrize("courant", [0.1, 0.2])
def test_no_surface_mode_grows_with_the_flume_scheme_at_the_papers_kernel_width(courant):
    # solitary_flat's solver block as it is (divergence-free source, corrected Laplacian) at h = 1.3 dx:
    # measured surface growth 6.8e-4 (courant 0.2) and 7.8e-4 (0.1) per step (largest modes 1.0001,
    # monotone, below the top two layers). Bound 2e-3: 2.6 times the measured value, 6 times below the
    # density-invariant scheme's creep at this width (1.28 %, above).
    assert surface_growth(_modes({}, h_factor=1.3, courant=courant)) < 2e-3


@pytest.mark.parametrize("half", [scheme_variant("pisph", laplacian="standard", noise_filter=None),
                                  scheme_variant("pisph", ppe_source="density_invariant", density_relaxation=1.0,
                                                 correction_rtol=None, correction_max_it=None, skin_correction=None,
                                                 noise_filter=None)],
                         ids=["divergence_free_with_eq20", "density_invariant_corrected"])
@pytest.mark.slow  # a validation of the paper's scheme (10-30 s): the default suite keeps under 10 minutes
def test_it_takes_both_the_source_and_the_laplacian(half):
    # Either change alone leaves a growing surface mode at h = 1.3 dx (measured 1.56 % per step,
    # oscillating, for the divergence-free source with Eq. 20; 1.82 %, monotone, for the density-invariant
    # source with the corrected Laplacian). Bound 0.5 %: 3 times below both. Without the noise filter, as measured
    # (2026-12-13, before the filter): the test is of the source and the Laplacian; the filter damps such modes too.
    assert surface_growth(_modes(half, h_factor=1.3)) > 5e-3


@pytest.mark.slow  # a validation of the paper's scheme (10-30 s): the default suite keeps under 10 minutes
def test_the_papers_time_scheme_grows_a_surface_mode_at_any_of_these_widths():
    # still_water's own solver block (the paper's: PPE at the predicted positions, trapezoid update, no
    # shifting) at h = 1.25 dx: a second-layer creep of 1.02 % per step (1.04 % at 1.2, 0.98 % at 1.3;
    # with the projected update 0.45 %): it is the flume's filtered positions with the projected update
    # that the narrower kernel stabilises. Bound: 0.5 %, half the measured growth.
    scene = pisph.load_case("still_water", dx=DX, h_factor=FLUME_SCHEME_H)
    assert surface_growth(still_surface_modes(scene)[0]) > 5e-3


def test_jacobian_refuses_what_it_cannot_difference():
    tiny = {"dx": DX, "tank.length": 10 * DX, "tank.height": 0.25, "tank.periodic": True, "t_end": 1.0,
            "fluid": [{"x_min": 0.0, "x_max": 10 * DX, "z_min": 0.0, "z_max": 20 * DX}]}
    sim = pisph.Simulation(pisph.load_case("still_water", **tiny))  # ksp_rtol 1e-8: solver noise
    try:
        with pytest.raises(ValueError, match="tolerance"):
            growing_modes(sim, settle_steps=0)
    finally:
        sim.close()
    with pytest.raises(ValueError, match="not at rest"):
        still_surface_modes(pisph.load_case("poiseuille"))


def test_jacobian_leaves_the_simulation_as_it_found_it():
    tiny = {"dx": DX, "tank.length": 6 * DX, "tank.height": 0.1, "tank.periodic": True, "t_end": 1.0,
            "fluid": [{"x_min": 0.0, "x_max": 6 * DX, "z_min": 0.0, "z_max": 6 * DX}],
            "solver.ksp_rtol": 1e-12, "solver.amg_reuse": 1}
    sim = pisph.Simulation(pisph.load_case("still_water", **tiny))
    try:
        for _ in range(5):
            sim.step()
        before = {k: getattr(sim.particles, k)[:sim.n_owned].copy() for k in ("gid", "x", "z", "u", "w")}
        state = (sim.time, sim.step_count, sim.dt, len(sim.history))
        step_jacobian(sim)
        assert (sim.time, sim.step_count, sim.dt, len(sim.history)) == state
        for k, values in before.items():
            assert np.array_equal(getattr(sim.particles, k)[:sim.n_owned], values), k  # bit for bit
    finally:
        sim.close()
