"""Scenes made of regions: a tank that starts anywhere, floor pieces at different heights, solid blocks,
porous zones and a water level (the tanks of METHOD sections 5 and 6)."""
import numpy as np
import pytest

import pisph
from pisph import SceneError
from pisph.geometry import build_particles, regions_containing
from pisph.particles import DUMMY, FLUID, WALL
from test_parallel import _mpirun, MPI_DIR

CASE_I = {  # METHOD section 5: a 0.4 m porous bed below z = 0 from x = 3 m, 0.4 m of water over it
    "name": "case_i", "dx": 0.04, "t_end": 1.0, "water_level": 0.4,
    "tank": {"length": 46.0, "height": 0.52, "floor": [{"x_max": 3.0, "z": 0.0}, {"x_max": 46.0, "z": -0.4}]},
    "porous": {"zones": [{"x_min": 3.0, "x_max": 46.0, "z_min": -0.4, "z_max": 0.0, "name": "bed",
                          "porosity": 0.39, "d50": 0.0055}]},
}
CASE_II = {  # METHOD section 6: a tank from -4 m to 4 m, d = 0.106 m, a 0.13 x 0.065 m block at the origin
    "name": "case_ii", "dx": 0.005, "t_end": 1.0, "water_level": 0.106,
    "tank": {"length": 8.0, "height": 0.2, "x_min": -4.0},
    "blocks": [{"x_min": 0.0, "x_max": 0.13, "z_min": 0.0, "z_max": 0.065}],
}


def _cells(scene, p):
    return {(int(i), int(j)) for i, j in zip(np.floor((p.x - scene.tank.x_min) / scene.dx + 1e-9),
                                             np.floor(p.z / scene.dx + 1e-9))}


def _check_walls(scene, p):
    """No two particles in one cell; every wall particle's normal points into the open region, one dx
    on; no gap: every lattice neighbour of a fluid cell below the water level holds a particle."""
    cells = _cells(scene, p)
    assert len(cells) == len(p)
    wall = p.kind == WALL
    ahead_x, ahead_z = p.x[wall] + scene.dx * p.normal_x[wall], p.z[wall] + scene.dx * p.normal_z[wall]
    solid = np.zeros(ahead_x.size, bool)
    for block in scene.blocks:
        solid |= block.contains(ahead_x, ahead_z)
    assert not solid.any()
    assert np.all(ahead_z > scene.tank.floor_at(np.clip(ahead_x, scene.tank.x_min, scene.tank.x_max)))
    assert np.allclose(np.hypot(p.normal_x[p.kind != FLUID], p.normal_z[p.kind != FLUID]), 1.0)
    fluid = p.kind == FLUID
    for i, j in _cells(scene, p.take(np.flatnonzero(fluid & (p.z < scene.water_level - 1.5 * scene.dx)))):
        for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            assert (i + di, j + dj) in cells, (i + di, j + dj)


def _normal_at(scene, p, x, z):
    k = int(np.argmin(np.hypot(p.x - x, p.z - z)))
    assert p.kind[k] != FLUID
    return p.normal_x[k], p.normal_z[k]


def test_case_i_tank_steps_down_into_the_bed():
    scene = pisph.Scene.from_dict(CASE_I)
    p = build_particles(scene)
    fluid = p.kind == FLUID
    # 75 columns over the solid floor with 10 rows, 1075 columns over the bed with 20 rows (10 in the bed)
    assert fluid.sum() == 75 * 10 + 1075 * 20
    assert (regions_containing(scene.porous.zones, p.x[fluid], p.z[fluid]) == 0).sum() == 1075 * 10
    _check_walls(scene, p)
    s = 0.5 ** 0.5
    h = 0.5 * scene.dx
    assert _normal_at(scene, p, 1.0, -h) == pytest.approx((0.0, 1.0))  # the upper floor
    assert _normal_at(scene, p, 3.0 - h, -0.2) == pytest.approx((1.0, 0.0))  # the step's face
    assert _normal_at(scene, p, 3.0 - h, -h) == pytest.approx((s, s))  # the step's convex corner
    assert _normal_at(scene, p, 3.0 - h, -0.4 - h) == pytest.approx((s, s))  # the concave corner at its foot
    assert _normal_at(scene, p, 20.0, -0.4 - h) == pytest.approx((0.0, 1.0))  # the lower floor
    assert _normal_at(scene, p, 46.0 + h, 0.2) == pytest.approx((-1.0, 0.0))  # the end wall
    # three layers (h = 1.3 dx: support 2.6 dx) behind every face, the first of them WALL
    column = (np.abs(p.x - 1.0 - h) < 1e-9) & (p.kind != FLUID)
    assert sorted(p.kind[column]) == [WALL, DUMMY, DUMMY]


def test_case_ii_tank_starts_at_minus_4_m_with_a_block_at_the_origin():
    scene = pisph.Scene.from_dict(CASE_II)
    p = build_particles(scene)
    fluid = p.kind == FLUID
    # 1600 columns of 21 rows (z < 0.106), less the block's 26 x 13 cells
    assert fluid.sum() == 1600 * 21 - 26 * 13
    assert p.x[fluid].min() == pytest.approx(-4.0 + 0.0025) and p.x[fluid].max() == pytest.approx(4.0 - 0.0025)
    _check_walls(scene, p)
    s, h = 0.5 ** 0.5, 0.5 * scene.dx
    assert _normal_at(scene, p, 0.065, 0.065 - h) == pytest.approx((0.0, 1.0))  # the block's top
    assert _normal_at(scene, p, h, 0.03) == pytest.approx((-1.0, 0.0))  # its weather face
    assert _normal_at(scene, p, 0.13 - h, 0.03) == pytest.approx((1.0, 0.0))  # its lee face
    assert _normal_at(scene, p, h, 0.065 - h) == pytest.approx((-s, s))  # a convex corner
    assert _normal_at(scene, p, h, -h) == pytest.approx((-s, s))  # the concave corner at its foot
    # the floor under the block is no boundary: no solid particle deeper than three layers below the block
    assert not ((p.kind != FLUID) & (p.x > 0.02) & (p.x < 0.11) & (p.z > 0.02) & (p.z < 0.045)).any()


@pytest.mark.parametrize("changes,key", [
    ({"blocks": [{"x_min": 0.5, "x_max": 5.0, "z_min": 0.0, "z_max": 0.1}]}, "blocks[0]: the region"),
    ({"porous": {"zones": [{"points": [[0.0, 0.0], [0.1, 0.0], [0.1, 0.9]], "porosity": 0.4, "d50": 0.01}]}},
     "porous.zones[0]: the region"),
    ({"porous": {"zones": [{"points": [[0.0, 0.0], [0.1, 0.0]], "porosity": 0.4, "d50": 0.01}]}},
     "points must be three or more"),
    ({"blocks": [{"x_min": 0.5, "x_max": 0.4, "z_min": 0.0, "z_max": 0.1}]}, "x_max must exceed x_min"),
    ({"water_level": -0.5}, "water_level: -0.5 must lie above the lowest floor"),
    ({"tank": {"length": 1.0, "height": 0.6, "floor": [{"x_max": 0.5, "z": 0.0}]}}, "the last piece must end"),
    ({"tank": {"length": 1.0, "height": 0.6, "floor": [{"x_max": 0.5, "z": 0.0}, {"x_max": 0.4, "z": 0.0}]}},
     "tank.floor[1].x_max: 0.4 must exceed"),
])
def test_bad_regions_are_refused_naming_the_key(changes, key):
    data = {"name": "s", "dx": 0.02, "t_end": 1.0, "tank": {"length": 1.0, "height": 0.6}, "water_level": 0.3}
    data.update(changes)
    with pytest.raises(SceneError) as info:
        pisph.Scene.from_dict(data)
    assert key in str(info.value) and "\n" not in str(info.value)


def test_a_floor_off_the_lattice_is_refused():
    scene = pisph.load_case("step_and_block", **{"tank.floor": [{"x_max": 0.405, "z": 0.0}, {"x_max": 1.0, "z": -0.1}]})
    with pytest.raises(SceneError, match=r"tank.floor\[0\].x_max: 0.405 is not a whole number of dx"):
        build_particles(scene)


def _zero_pressure_level(scene):
    """Where the scene's scheme puts P = 0 in still water: the water level ("robin": dx/2 beyond the top row's
    centres), or the top row's centres ("dirichlet")."""
    robin = scene.numerics.surface_condition == "robin"
    return scene.water_level - (0.0 if robin else 0.5 * scene.dx)


HYDROSTATIC = 0.002  # the bound of the step-and-block tests below


def _hydrostatic_error(f, level):
    """Largest |P - rho0 g (z_s - z)| / (rho0 g (z_s - z)) over the fluid deeper than 2 dx, z_s the level
    where P = 0 (`_zero_pressure_level`)."""
    fluid = f["kind"] == FLUID
    depth = level - f["z"][fluid]
    expected = 1000.0 * 9.81 * depth
    deep = depth > 0.02
    return float(np.max(np.abs(f["p"][fluid][deep] - expected[deep]) / expected[deep]))


def test_still_water_over_a_step_and_a_block_stays_hydrostatic_on_one_rank():
    # cases/step_and_block.toml, 1 s under the default scheme; depth counted from where the scheme puts P = 0. The
    # issue asks for 1 % of rho0 g depth; measured 0.01 % (docs/validation.md#step_and_block). Bound 0.2 %, a quarter
    # of the 0.78 % the top rows' sinking gave before the density correction's skin reference.
    scene = pisph.load_case("step_and_block")
    sim = pisph.Simulation(scene)
    sim.run()
    f = sim.fields()
    sim.close()
    assert _hydrostatic_error(f, _zero_pressure_level(scene)) < HYDROSTATIC
    assert np.hypot(f["u"], f["w"])[f["kind"] == FLUID].max() < 1e-3  # 0.1 % of sqrt(g d): at rest


def test_still_water_over_a_step_and_a_block_stays_hydrostatic_on_two_ranks(tmp_path):
    out = tmp_path / "state.npz"
    result = _mpirun(2, MPI_DIR / "still_state.py", "step_and_block", out)
    assert result.returncode == 0, result.stderr
    data = dict(np.load(out))
    assert int(data["ranks"]) == 2 and float(data["time"]) == pytest.approx(1.0)
    assert _hydrostatic_error(data, _zero_pressure_level(pisph.load_case("step_and_block"))) < HYDROSTATIC
