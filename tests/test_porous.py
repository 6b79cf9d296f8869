"""Porous zones (METHOD section 1, 4): the material of Eq. (5)-(6), the Darcy-Forchheimer drag inside the
projection, still water beside a porous block, and the interface band."""
import json
import math

import numpy as np
import pytest

import pisph
from pisph import SceneError
from pisph.particles import FLUID
from pisph.porous import forchheimer_from_d50, permeability_from_d50
from pisph.porous_interface import interface_segments, shepard_pressure
from pisph.geometry import open_region
from pisph.kernels import kernel_id
from pisph.neighbours import build_neighbour_list
from test_parallel import MPI_DIR, _mpirun
from conftest import lattice

NU = 1.0e-6


@pytest.mark.parametrize("d50,n,K,C,linear,quadratic", [
    (0.0055, 0.39, 1.025e-8, 0.506, 38.0, 760.0),  # Case I
    (0.015, 0.52, 1.895e-7, 0.807, 2.7, 502.0),  # Case II
])
def test_material_from_d50_matches_the_method_table(d50, n, K, C, linear, quadratic):
    # METHOD section 1 gives K_p and C_f to 4 and 3 figures, the drag terms to 2-3: half a unit of the
    # last figure each (K_p 5e-4, C_f 1e-3 relative; nu n/K_p and C_f n^2/sqrt(K_p) 2 %)
    zone = pisph.porous.PorousZone(x_min=0.0, x_max=1.0, z_min=0.0, z_max=1.0, porosity=n, d50=d50)
    assert permeability_from_d50(d50, n) == pytest.approx(K, rel=5e-4)
    assert forchheimer_from_d50(d50, n) == pytest.approx(C, rel=1.2e-3)
    assert zone.linear_drag(NU) == pytest.approx(linear, rel=0.02)
    assert zone.quadratic_drag == pytest.approx(quadratic, rel=0.02)


def _scene(zones, **extra):
    data = {"name": "p", "dx": 0.01, "t_end": 1.0, "tank": {"length": 0.4, "height": 0.3}, "water_level": 0.2,
            "porous": {"zones": zones}}
    data.update(extra)
    return data


BOX = {"x_min": 0.0, "x_max": 0.2, "z_min": 0.0, "z_max": 0.2}


@pytest.mark.parametrize("zone,key", [
    ({**BOX, "porosity": 1.0, "d50": 0.01}, "porosity must be in (0, 1)"),
    ({**BOX, "porosity": 0.0, "d50": 0.01}, "porosity must be in (0, 1)"),
    ({**BOX, "d50": 0.01}, "porosity must be in (0, 1)"),
    ({**BOX, "porosity": 0.4, "d50": -0.01}, "d50: must be a positive number"),
    ({**BOX, "porosity": 0.4, "permeability": 0.0, "forchheimer": 0.5}, "permeability: must be a positive"),
    ({**BOX, "porosity": 0.4, "permeability": 1e-8, "forchheimer": -1.0}, "forchheimer: must be a positive"),
    ({**BOX, "porosity": 0.4, "permeability": 1e-8}, "needs d50, or both permeability and forchheimer"),
    ({**BOX, "porosity": 0.4, "d50": 0.01, "permeability": 1e-8, "forchheimer": 0.5}, "not both"),
    ({**BOX, "x_max": 0.5, "porosity": 0.4, "d50": 0.01}, "porous.zones[0]: the region"),
    ({**BOX, "porosity": 0.4, "d50": 0.01, "colour": "grey"}, "porous.zones[0].colour: unknown key"),
])
def test_bad_zones_are_refused_naming_the_key(zone, key):
    with pytest.raises(SceneError) as info:
        pisph.Scene.from_dict(_scene([zone]))
    assert key in str(info.value) and "\n" not in str(info.value)


def test_overlapping_zones_are_refused_and_touching_ones_accepted():
    a = {**BOX, "porosity": 0.4, "d50": 0.01}
    with pytest.raises(SceneError, match=r"porous.zones\[1\]: overlaps porous.zones\[0\]"):
        pisph.Scene.from_dict(_scene([a, {**a, "x_min": 0.19, "x_max": 0.3}]))
    scene = pisph.Scene.from_dict(_scene([a, {**a, "x_min": 0.2, "x_max": 0.3, "porosity": 0.5}]))
    assert len(scene.porous.zones) == 2


def test_a_scene_without_zones_has_no_porous_stage(tank_scene):
    sim = pisph.Simulation(tank_scene())
    assert sim.projection.drag is None and sim.projection.interface is None


# -- the drag ----------------------------------------------------------------------------------------
def _channel(K, C_f, force, t_end, ranks_scheme="pisph", half=False, treatment=True):
    """A periodic channel under a lid, driven by a body force along x, filled by a porous medium (or, with
    `half`, porous in its left half only), no gravity."""
    zone = {"x_min": 0.0, "x_max": 0.1 if half else 0.2, "z_min": 0.0, "z_max": 0.1, "porosity": 0.4,
            "permeability": K, "forchheimer": C_f}
    return {"name": "porous_channel", "dx": 0.01, "t_end": t_end, "scheme": ranks_scheme,
            "physics": {"gravity": 0.0, "body_force": force},
            "tank": {"length": 0.2, "height": 0.1, "periodic": True, "lid": True},
            "fluid": [{"x_min": 0.0, "x_max": 0.2, "z_min": 0.0, "z_max": 0.1}],
            "porous": {"zones": [zone], "interface_treatment": treatment}}


def _darcy_forchheimer(K, C_f, force, n=0.4):
    """The discharge velocity u with f = nu n/K u + C_f n^2/sqrt(K) u^2."""
    A, B = NU * n / K, C_f * n * n / math.sqrt(K)
    return (-A + math.sqrt(A * A + 4.0 * B * force)) / (2.0 * B)


# (K, C_f, f, t_end): u = 2.4 mm/s, Darcy-dominated (Forchheimer 4 % of f), relaxation rate 40 /s; and
# u = 10 mm/s, Forchheimer 2/3 of f, relaxation rate 2 /s: t_end = 5 s leaves exp(-10) of the start-up
CHANNELS = [(1e-8, 0.5, 0.1, 0.5), (1e-6, 0.5, 0.012, 5.0)]


def _core_velocity(u, z, kind):
    # particles 3 dx and more from the walls: the Brinkman layer, sqrt(K / n) = 0.16 mm and 1.6 mm, and
    # the wall's viscous pull on the first rows are behind them
    core = (kind == FLUID) & (z > 0.03) & (z < 0.07)
    return float(u[core].mean())


@pytest.mark.parametrize("K,C_f,force,t_end", CHANNELS)
def test_porous_channel_meets_the_darcy_forchheimer_balance(K, C_f, force, t_end):
    sim = pisph.Simulation(pisph.Scene.from_dict(_channel(K, C_f, force, t_end)))
    sim.run()
    f = sim.fields()
    # 1 % (the bound): at steady state the lagged |u| is exact, so what is left is the start-up
    # (below 1e-4 at these t_end) and the SPH divergence of a uniform flow (none on the lattice)
    assert _core_velocity(f["u"], f["z"], f["kind"]) == pytest.approx(_darcy_forchheimer(K, C_f, force), rel=0.01)


@pytest.mark.parametrize("K,C_f,force,t_end", CHANNELS)
def test_porous_channel_on_two_ranks(tmp_path, K, C_f, force, t_end):
    scene_file, out = tmp_path / "scene.json", tmp_path / "state.npz"
    scene_file.write_text(json.dumps(_channel(K, C_f, force, t_end)))
    result = _mpirun(2, MPI_DIR / "scene_state.py", scene_file, out)
    assert result.returncode == 0, result.stderr
    data = dict(np.load(out))
    assert int(data["ranks"]) == 2
    assert _core_velocity(data["u"], data["z"], data["kind"]) == pytest.approx(_darcy_forchheimer(K, C_f, force),
                                                                              rel=0.01)


# -- still water beside a porous block ------------------------------------------------------------------
def _still_beside_block(K, n, treatment=True, **extra):
    zone = {**BOX, "porosity": n, "permeability": K, "forchheimer": 0.5}
    return pisph.Scene.from_dict(_scene([zone], porous={"zones": [zone], "interface_treatment": treatment}, **extra))


def test_a_material_too_stiff_for_the_step_is_refused_before_the_run():
    # 1e-10 m^2 at porosity 0.2: nu n/K = 2000 /s; the force bound dt = 0.2 sqrt(h/g) = 7.3 ms makes
    # 1 + dt a = 15.6, where still water beside the block blew up (docs/validation.md#porous)
    with pytest.raises(SceneError) as info:
        _still_beside_block(1e-10, 0.2)
    message = str(info.value)
    assert message.startswith("porous.zones[0]: K_p = 1e-10 m^2") and "set dt_max <= 0.0035 s" in message


@pytest.mark.parametrize("K,n,dt_max", [(1e-5, 0.95, 0.01), (1e-7, 0.5, 0.01), (1e-9, 0.2, 0.01), (1e-9, 0.95, 0.01),
                                         (1e-10, 0.2, 0.002)])
def test_still_water_beside_a_porous_block_stays_at_rest_and_hydrostatic(K, n, dt_max):
    # the block fills the left half of the tank to the water level; with the drag on u* alone (the PPE's
    # coefficient left at 1/rho0) the pressure stays hydrostatic and u = g dt (1 - 1/(1 + dt a)) upwards in
    # the block: 3-30 mm/s after one step for these materials, 10-100 times the bound below. Sand
    # (1e-10 m^2) runs at the dt_max its refusal asks for (next test).
    sim = pisph.Simulation(_still_beside_block(K, n, dt_max=dt_max))
    sim.run()
    f = sim.fields()
    fluid = f["kind"] == FLUID
    speed = np.hypot(f["u"], f["w"])[fluid]
    # at rest: 5 mm/s is 0.4 % of sqrt(g d) = 1.4 m/s (measured 0.1-4 mm/s, largest at the interface's
    # foot and top for the stiffest material)
    assert speed.max() < 5e-3
    # hydrostatic on both sides of the interface: P - rho0 g (z_s - z) the same everywhere below the top
    # two rows, z_s the surface row's height, to 0.25 % of rho0 g d (5 Pa, 0.5 mm of water). Measured: a
    # step across the interface of 0.01-2.9 Pa, growing with the drag, the same with the treatment off:
    # the drag of a slow circulation (0.1 mm/s through the block) that starts where the free surface meets
    # the interface (docs/validation.md#porous)
    z, p = f["z"][fluid], f["p"][fluid]
    z_s = z.max()
    deep = z < z_s - 2.5 * 0.01
    excess = p[deep] - 1000.0 * 9.81 * (z_s - z[deep])
    assert np.ptp(excess) < 2.5e-3 * 1000.0 * 9.81 * 0.2
    inside = f["zone"][fluid] == 0
    assert inside.sum() == 400 and (f["zone"][fluid] == -1).sum() == 400


@pytest.mark.slow
@pytest.mark.parametrize("K,n,dt_max", [(1e-5, 0.95, 0.01), (1e-9, 0.95, 0.01), (1e-10, 0.2, 0.002)])
def test_still_water_beside_a_porous_block_for_five_seconds(K, n, dt_max):
    # the extremes over 5 s: at rest to 0.5 % of sqrt(g d) (7.5 mm/s; measured at most 0.14 / 4.95 / 1.1 mm/s,
    # the stiffest material's circulation saturating, not growing), hydrostatic to 5 Pa (measured at most
    # 0.03 / 4.5 / 0.39 Pa)
    sim = pisph.Simulation(_still_beside_block(K, n, dt_max=dt_max, t_end=5.0))
    for second in range(1, 6):
        sim.run(t_end=float(second))
        f = sim.fields()
        fluid = f["kind"] == FLUID
        assert np.hypot(f["u"], f["w"])[fluid].max() < 7.5e-3
        z, p = f["z"][fluid], f["p"][fluid]
        deep = z < z.max() - 2.5 * 0.01
        assert np.ptp(p[deep] - 1000.0 * 9.81 * (z.max() - z[deep])) < 5.0


# -- the interface band -----------------------------------------------------------------------------------
def test_interface_is_where_a_zone_meets_open_water():
    bed = {"name": "bed", "dx": 0.04, "t_end": 1.0, "water_level": 0.4,
           "tank": {"length": 46.0, "height": 0.52, "floor": [{"x_max": 3.0, "z": 0.0}, {"x_max": 46.0, "z": -0.4}]},
           "porous": {"zones": [{"x_min": 3.0, "x_max": 46.0, "z_min": -0.4, "z_max": 0.0, "porosity": 0.39,
                                 "d50": 0.0055}]}}
    scene = pisph.Scene.from_dict(bed)
    segments = interface_segments(scene, open_region(scene))
    # the bed's top only: its face against the step, its floor and the end wall are solid
    assert segments.tolist() == [[46.0, 0.0, 3.0, 0.0]]
    block = _scene([{"x_min": 0.1, "x_max": 0.2, "z_min": 0.0, "z_max": 0.1, "porosity": 0.5, "d50": 0.01}])
    scene = pisph.Scene.from_dict(block)
    segments = interface_segments(scene, open_region(scene))
    assert sorted(map(tuple, segments.tolist())) == [(0.1, 0.1, 0.1, 0.0), (0.2, 0.0, 0.2, 0.1), (0.2, 0.1, 0.1, 0.1)]
    # a periodic channel porous in its left half: the two vertical lines, and their images one period away
    scene = pisph.Scene.from_dict(_channel(1e-8, 0.5, 0.1, 1.0, half=True))
    segments = interface_segments(scene, open_region(scene))
    assert sorted(set(np.round(segments[:, 0], 9))) == [-0.2, -0.1, 0.0, 0.1, 0.2, 0.3]


def test_band_average_keeps_a_linear_pressure_and_smooths_noise():
    dx, h = 0.01, 0.013
    x, z = lattice(20, dx, jitter=0.1)
    kind = np.zeros(x.size, np.int8)
    nl = build_neighbour_list(x, z, 2.0 * h)
    band = np.abs(x - 0.1) < 0.02
    surface = np.zeros(x.size, bool)
    linear = 3.0 + 200.0 * x - 9810.0 * z
    gx, gz = np.full(x.size, 200.0), np.full(x.size, -9810.0)
    out = shepard_pressure(nl.offsets, nl.indices, x, z, linear, gx, gz, band, surface, h, kernel_id("cubic_spline"),
                           x.size)
    # a linear pressure carried by its own gradient comes back to round-off, also at the band's edges
    assert np.abs(out - linear).max() < 1e-9 * np.abs(linear).max()
    # the plain average (no gradient) of a hydrostatic pressure is off at the band's edges by about
    # rho0 g times the offset of the neighbours' centroid; the carried one is not
    plain = shepard_pressure(nl.offsets, nl.indices, x, z, linear, 0 * gx, 0 * gz, band, surface, h,
                             kernel_id("cubic_spline"), x.size)
    assert np.abs(plain - linear)[band].max() > 10.0
    # noise of one particle is spread over its band neighbours: its amplitude at least halves
    rng = np.random.default_rng(1)
    noise = rng.normal(0.0, 1.0, x.size)
    smoothed = shepard_pressure(nl.offsets, nl.indices, x, z, linear + noise, gx, gz, band, surface, h,
                                kernel_id("cubic_spline"), x.size)
    inner = band & (z > 0.03) & (z < 0.17)
    assert np.std((smoothed - linear)[inner]) < 0.5 * np.std(noise[inner])
    assert np.array_equal(smoothed[~band], (linear + noise)[~band])


def test_interface_band_across_a_rank_boundary(tmp_path):
    # a channel porous in its left half, the interface band on: the 2-rank run cuts it at x = 0.1, through
    # the band. 2 ranks differ from 1 by the PPE tolerance (1e-10 here) times the conditioning only;
    # a band average that missed the halo would change pressures by percents at once
    data = _channel(1e-7, 0.5, 0.05, 0.3, half=True)
    data["solver"] = {"ksp_rtol": 1e-10, "correction_rtol": 1e-10, "correction_max_it": 500}
    scene_file = tmp_path / "scene.json"
    scene_file.write_text(json.dumps(data))
    states = []
    for ranks in (1, 2):
        out = tmp_path / f"state_{ranks}.npz"
        result = _mpirun(ranks, MPI_DIR / "scene_state.py", scene_file, out)
        assert result.returncode == 0, result.stderr
        d = dict(np.load(out))
        order = np.argsort(d["gid"])
        states.append({k: d[k][order] for k in ("gid", "x", "u", "p", "kind")})
    one, two = states
    fluid = one["kind"] == FLUID
    assert np.array_equal(one["gid"], two["gid"])
    scale = np.abs(one["p"][fluid]).max()
    assert scale > 0.0
    assert np.abs(one["p"] - two["p"])[fluid].max() < 1e-5 * scale
    assert np.abs(one["u"] - two["u"])[fluid].max() < 1e-5 * np.abs(one["u"][fluid]).max()


def test_packwood_peregrine_decay_matches_the_method_numbers():
    from pisph.studies import DISTANCES, packwood_peregrine
    # METHOD section 5 (H_i = 0.11 m, h0 = h_p = 0.4 m, K_p = 1.025e-8 m^2) gives the ratios to 4 figures,
    # computed from a C_s rounded down (0.01784; its own K_h and C0 give 0.017850): that moves the ratios
    # by up to 1.0e-4 (at 24-28 m), the ratios' rounding adds 5e-5
    expected = [0.9532, 0.9106, 0.8717, 0.8359, 0.8030, 0.7726, 0.7443]
    ratio = packwood_peregrine(DISTANCES, 0.11, 0.4, 0.4, 1.025e-8, 1.0e-6, 9.81)
    assert ratio == pytest.approx(expected, abs=1.5e-4)

