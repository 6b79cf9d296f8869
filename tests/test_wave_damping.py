"""Where the pressure is evaluated in a step (`solver.ppe_positions`) decides how fast waves die.

At the predicted positions r* (the paper) the pressure under a wave answers an elevation already
moved by the step's own velocity, a damping of rate omega^2 dt / 2 (`Projection._operator_positions`);
"filtered" takes the smooth motion at r_n and damps only particle-scale noise. Both run the
`solitary_flat` wave at dx = d/10 (about 10 s each, 5 K particles): coarse, but the effect is a
property of dt, not of dx (measured: the same decay at d/10 and d/20 for the same dt).
The still-water tests at the end (about 15 s each, 4 K particles) pin down the free-surface mode
that makes long flume runs noisy, and what stops it.
"""
import math

import numpy as np
import pytest

import pisph
from conftest import DENSITY_INVARIANT, scheme_variant
from waves import crest

DEPTH = 0.1


def _positions(positions: str, base: str = "pisph") -> dict:
    """`base` with the PPE and the gradient evaluated at `positions` and the projected update."""
    return scheme_variant(base, operator_positions=positions, position_update="projected",
                          noise_damping=2.0 if positions == "filtered" else None)


def _decay(positions: str) -> tuple[float, float]:
    scene = pisph.load_case("solitary_flat", dx=0.01, **{**_positions(positions), "instruments.profiles": []})
    sim = pisph.Simulation(scene)
    sim.run()
    records = sim.instruments.records()
    sim.close()
    (h5, _), (h25, _) = (crest(records["time"], records["gauges"][g]) for g in ("x5d", "x25d"))
    return h5 / scene.wave_maker.amplitude, 1.0 - h25 / h5


@pytest.mark.slow  # a validation run (30-90 s): the default suite keeps under 10 minutes
def test_filtered_positions_keep_the_wave_the_papers_damp_it():
    # Under `pisph` (1 rank, A/d = 0.2, d/10, courant 0.2; 2026-12-24, commit 5932861): filtered 1.0090 A at 5 d,
    # 2.95 % lower after 20 d; predicted 0.9675 A, 11.97 %. The 5 % bound holds for "filtered" (the physical
    # laminar decay, Keulegan, is 1.4 % here); "predicted" must lose at least twice as much, or the mechanism the
    # option is built on is not there. Earlier runs: docs/validation.md#solitary_flat.
    height, decay = _decay("filtered")
    assert height == pytest.approx(1.0, abs=0.03)
    assert abs(decay) < 0.05  # neither lost nor gained
    _, decay_paper = _decay("predicted")
    assert decay_paper > max(2 * abs(decay), 0.05)  # 5 %: half the measured 9.9 %


def _still_speed(overrides: dict, kick: float = 0.0) -> float:
    """Largest fluid speed [m/s] at t_end of still water 1 m x 0.1 m (the `still_water` case with
    `overrides`); `kick`: rms of a random horizontal velocity [m/s] given to the fluid at t = 0."""
    base = {"tank.length": 1.0, "tank.height": 0.25, "output.interval": 5.0,
            "fluid": [{"x_min": 0.0, "x_max": 1.0, "z_min": 0.0, "z_max": DEPTH}]}
    sim = pisph.Simulation(pisph.load_case("still_water", **{**base, **overrides}))
    if kick:
        fluid = sim.particles.kind[:sim.n_owned] == 0
        sim.particles.u[:sim.n_owned][fluid] += kick * np.random.default_rng(1).standard_normal(int(fluid.sum()))
    sim.run()
    f = sim.fields()
    sim.close()
    return float(np.hypot(f["u"], f["w"])[f["kind"] == 0].max())


def _still_shallow(positions: str, t_end: float) -> float:
    return _still_speed({"dx": 0.01, "t_end": t_end, **_positions(positions, "gui2015")})


def test_filtered_positions_keep_shallow_still_water_still():
    # Nothing at the start of the step damps particle-scale noise; "filtered" takes that part twice
    # as implicitly as the paper (noise_damping = 2). Measured, 1 m x 0.1 m at dx = 0.01, largest
    # speed at t = 3 s: 1.30e-4 m/s (filtered, the local fit as <u*>; 9.3e-5 with a Shepard average), 4.2e-4
    # ("start"), 2e-4 (the paper's positions and update); with the trapezoid update and "start" 0.027 m/s (now
    # refused). Bound 1.6e-4 m/s (0.016 % of sqrt(g d)): below what "start" and the paper reach.
    assert _still_shallow("filtered", 3.0) < 1.6e-4


def test_positions_and_relaxation_options_are_checked():
    with pytest.raises(pisph.SceneError, match="operator_positions must be one of"):
        scheme_variant("pisph", operator_positions="middle")
    with pytest.raises(pisph.SceneError, match="solver.noise_damping"):
        pisph.load_case("solitary_flat", **{"solver.noise_damping": -1.0})
    # the paper's trapezoid update with the pressure at the start of the step amplifies every wave
    with pytest.raises(pisph.SceneError, match="position_update"):
        scheme_variant("pisph", position_update="trapezoid")
    for bad in (0.0, 1.5, float("nan")):
        with pytest.raises(pisph.SceneError, match="solver.density_relaxation"):
            pisph.load_case("still_water", scheme="gui2015", **{"solver.density_relaxation": bad})
    with pytest.raises(pisph.SceneError, match="solver.density_relaxation: scheme 'pisph' does not use it"):
        pisph.load_case("still_water", scheme="pisph", **{"solver.density_relaxation": 0.5})




STILL = 1e-3  # m/s: 0.1 % of sqrt(g d), an order above what the still cases reach (measured below)


def _still_water_1m(kick: float = 0.0, **overrides) -> float:
    """`_still_speed` after 5 s at dx = d/20 with side walls and the solver block of `solitary_flat`
    (filtered PPE positions, projected update, shifting; courant 0.2), at h = 1.25 dx unless overridden."""
    return _still_speed({"dx": 0.005, "t_end": 5.0, "scheme": "pisph", "h_factor": 1.25, **overrides}, kick)


@pytest.mark.slow  # a validation run (30-90 s): the default suite keeps under 10 minutes
def test_walled_still_water_stays_still_with_the_flume_scheme_at_the_wider_kernel():
    # The case's scheme (divergence-free source, corrected Laplacian) at its h = 1.3 dx: no surface mode
    # (tests/test_stability.py); measured largest speed at 5 s: 1.5e-5 m/s (1.1e-5 at h = 1.25 dx), against
    # 0.023 m/s with the density-invariant scheme below. Bound STILL, 67 times the measured value: the
    # test tells still from the creep, not one small speed from another.
    assert _still_water_1m(h_factor=1.3) < STILL


# Measured with DENSITY_INVARIANT (1 rank, 2026-12-12), largest speed at 5 s: the cubic spline at h = 1.25 dx with side
# walls 8.6e-6 m/s (5.6e-6 at 7 s); at h = 1.3 dx 0.023 m/s (0.19 at 7 s): the second-layer mode of
# tests/test_stability.py, seeded by the walls (kicked, a periodic tank grows it too: below). With a lid
# (no free surface) < 1e-6; Wendland C2 h = 1.3 dx < 1e-4; h = 1.5 dx 0.077. The bound: 0.1 % of
# sqrt(g d), an order above what the still cases reach.


@pytest.mark.slow  # a validation run (30-90 s): the default suite keeps under 10 minutes
def test_walled_shallow_still_water_stays_still_with_the_density_invariant_flume_solver():
    assert _still_water_1m(**DENSITY_INVARIANT) < STILL


@pytest.mark.slow  # a validation run (30-90 s): the default suite keeps under 10 minutes
def test_walled_still_water_grows_the_surface_mode_at_the_wider_kernel_with_the_density_invariant_source():
    # The paper-like h = 1.3 dx: 0.023 m/s at 5 s (above); the bound, 10 STILL, is 2.3 times below it.
    assert _still_water_1m(h_factor=1.3, **DENSITY_INVARIANT) > 10 * STILL


@pytest.mark.slow  # 5 s of a 1 m tank each (30 s): a validation run
@pytest.mark.parametrize("overrides", [{"tank.lid": True, "tank.height": DEPTH, "h_factor": 1.3},
                                       {"kernel": "wendland_c2", "h_factor": 1.3}], ids=["lid", "wendland"])
def test_walled_still_water_stays_still_without_surface_or_with_the_narrower_kernel(overrides):
    # density-invariant, at h = 1.3 dx: no free surface (a closed channel: measured 1e-16 J/m at 5 s), or
    # Wendland (< 1e-4 m/s)
    assert _still_water_1m(**overrides, **DENSITY_INVARIANT) < STILL


@pytest.mark.slow  # a validation run (30-90 s): the default suite keeps under 10 minutes
def test_under_relaxed_density_source_keeps_a_kicked_surface_still():
    # At h = 1.3 dx, periodic (no walls to seed it), kicked with rms 5e-5 m/s (largest initial speed
    # 1.9e-4 m/s): with the paper's source (relaxation 1) the second-layer mode grows (measured 0.042 m/s
    # at 5 s); with 0.5 the kick stays at its size (4.5e-4). Bounds: STILL, 2.2 times the relaxed run,
    # and 10 STILL, 4 times below the unrelaxed one. (The relaxation halves the mode's growth per step,
    # tests/test_stability.py; at courant 0.1 it is not enough.)
    periodic = {"tank.periodic": True, "h_factor": 1.3, **DENSITY_INVARIANT}
    assert _still_water_1m(5e-5, **periodic, **{"solver.density_relaxation": 0.5}) < STILL
    assert _still_water_1m(5e-5, **periodic) > 10 * STILL
