"""Fickian particle shifting (Lind et al. 2012), a stage of the schemes that have it."""
import numpy as np

import pisph
from conftest import scheme_variant
from pisph.kernels import CUBIC_SPLINE
from pisph.neighbours import build_neighbour_list
from pisph.particles import FLUID, WALL
from pisph.shifting import shift_particles
from conftest import lattice

DX = 0.01


def _shift(x, z, u, w, surface=None):
    h = 1.3 * DX
    nl = build_neighbour_list(x, z, 2 * h)
    n = x.size
    surface = np.zeros(n, np.bool_) if surface is None else surface
    return shift_particles(nl.offsets, nl.indices, x, z, u, w, np.full(n, 1000 * DX * DX), np.full(n, 1000.0),
                           np.full(n, FLUID, np.int8), surface, h, CUBIC_SPLINE, DX, 2.0, 1e-3, 0.2 * DX, n,
                           np.zeros(n), np.zeros(n), 0.4)


def test_uniform_lattice_does_not_move_and_a_crowded_particle_moves_out():
    x, z = lattice(20, DX)
    u, w = np.full(x.size, 1.0), np.zeros(x.size)
    centre = np.argmin(np.hypot(x - 0.1, z - 0.1))
    interior = (x > 0.05) & (x < 0.15) & (z > 0.05) & (z < 0.15)
    new_x, new_z, _, _ = _shift(x, z, u, w)
    assert np.abs(new_x - x)[interior].max() < 1e-12 and np.abs(new_z - z)[interior].max() < 1e-12
    # Push one particle 0.3 dx towards its right neighbour: it is shifted back to the left,
    # down the concentration gradient, and by no more than the cap of 0.2 dx.
    x2 = x.copy()
    x2[centre] += 0.3 * DX
    new_x, new_z, _, _ = _shift(x2, z, u, w)
    assert new_x[centre] < x2[centre]
    assert x2[centre] - new_x[centre] <= 0.2 * DX + 1e-15
    assert abs(new_z[centre] - z[centre]) < 1e-12


def test_free_surface_particles_move_only_along_the_surface():
    x, z = lattice(20, DX)
    top = z > z.max() - 0.5 * DX
    u, w = np.full(x.size, 1.0), np.zeros(x.size)
    x2, z2 = x.copy(), z.copy()
    z2[top] -= 0.2 * DX * np.sin(np.arange(top.sum()))  # a rough surface
    _, new_z, _, _ = _shift(x2, z2, u, w, surface=top)
    # the normal here is about z: the shift of the surface particles is mostly horizontal
    assert np.abs(new_z - z2)[top].max() < 0.05 * DX


def _shift_by_a_wall(wall_normal: float, shear: float = 0.0, floor: float = 0.4):
    """A lattice of fluid, moving along x at 1 + shear z m/s, 1.5 dx above three rows of wall particles at rest with
    normal (0, wall_normal), grad u's eigenvalue floor `floor`; the fluid's shifted (x, z, u, w) and its (x, z)
    before."""
    x, z = lattice(20, DX)
    fluid = z.size
    wx, wz = np.meshgrid(np.arange(20) * DX + 0.5 * DX, -np.arange(3) * DX - DX)  # top wall row 1.5 dx below
    x, z = np.concatenate([x, wx.ravel()]), np.concatenate([z, wz.ravel()])
    n = x.size
    kind = np.full(n, FLUID, np.int8)
    kind[fluid:] = WALL
    u = np.where(kind == FLUID, 1.0 + shear * z, 0.0)
    h = 1.3 * DX
    nl = build_neighbour_list(x, z, 2 * h)
    shifted = shift_particles(nl.offsets, nl.indices, x, z, u, np.zeros(n), np.full(n, 1000 * DX * DX),
                              np.full(n, 1000.0), kind, np.zeros(n, np.bool_), h, CUBIC_SPLINE, DX, 2.0, 1e-3,
                              0.2 * DX, fluid, np.zeros(n), np.where(kind == WALL, wall_normal, 0.0), floor)
    return shifted, (x[:fluid], z[:fluid])


def test_a_shift_never_carries_a_particle_towards_a_wall():
    # 1.5 dx from the wall the first fluid row lacks neighbours below: its concentration gradient points into the
    # wall. With the wall's normal the shift keeps only the part along the wall; without it (normal 0) the row
    # would move down, which shows the configuration tests the rule.
    (_, new_z, _, _), (_, z) = _shift_by_a_wall(1.0)
    (_, free_z, _, _), _ = _shift_by_a_wall(0.0)
    first = z < 0.5 * DX + 1e-12
    assert np.all(free_z[first] < z[first] - 1e-3 * DX)
    assert np.all(new_z[first] >= z[first] - 1e-15)


def test_a_shift_carries_the_velocity_by_the_fluid_s_gradient_not_the_wall_s_no_slip():
    # the fluid moves uniformly at 1 m/s over walls at rest: grad u over the fluid neighbours is 0, so a particle
    # shifted towards the wall (normal 0: the shift is not cut) keeps its velocity; with the walls' u = 0 in
    # grad u it would be slowed by |u| / dx times the shift
    (_, _, new_u, new_w), _ = _shift_by_a_wall(0.0)
    assert np.abs(new_u - 1.0).max() < 1e-12 and np.abs(new_w).max() < 1e-12


def test_the_fluid_s_grad_u_of_a_shift_is_renormalised_by_a_wall():
    # a linear shear u = 1 + 50 z over walls at rest: the first row, which has no fluid below it, is shifted
    # towards the wall (normal 0: the shift is not cut) and must take u at its new height, exactly for a linear
    # field with the renormalised fluid-only grad u (to round-off); with the renormalisation floored away
    # (floor 1.0) the one-sided sum misses part of du/dz, which shows the row tests the rule. The row's two end
    # particles, whose support is also cut at the side, have an eigenvalue under the floor 0.4: left out.
    (_, new_z, new_u, _), (x, z) = _shift_by_a_wall(0.0, shear=50.0)
    (_, plain_z, plain_u, _), _ = _shift_by_a_wall(0.0, shear=50.0, floor=1.0)
    first = (z < 0.5 * DX + 1e-12) & (x > DX) & (x < 19 * DX)
    assert np.all(new_z[first] < z[first] - 1e-3 * DX)
    assert np.abs(new_u - (1.0 + 50.0 * z))[first].max() > 1e-4  # the shift moved them through the shear
    assert np.abs(new_u - (1.0 + 50.0 * new_z))[first].max() < 1e-12
    assert np.abs(plain_u - (1.0 + 50.0 * plain_z))[first].max() > 1e-5


def test_shifting_is_a_stage_only_when_asked():
    plain = pisph.Simulation(pisph.load_case("dam_break", dx=0.0146, t_end=0.05, scheme="impact"))
    shifted = pisph.Simulation(pisph.load_case("dam_break", dx=0.0146, t_end=0.05,
                                               **scheme_variant("impact", shifting_coefficient=2.0,
                                                                shifting_max_fraction=0.2)))
    assert plain._post_stages == [] and len(shifted._post_stages) == 1
    plain.run()
    shifted.run()
    a, b = plain.fields(), shifted.fields()
    order_a, order_b = np.argsort(a["gid"]), np.argsort(b["gid"])
    moved = np.abs(a["x"][order_a] - b["x"][order_b]).max()
    assert 0 < moved < 0.5 * 0.0146  # shifting moved particles, by less than half a spacing in 0.05 s
    assert abs(shifted.diagnostics()["volume"] / shifted.initial_diagnostics["volume"] - 1) < 0.01
