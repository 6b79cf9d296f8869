"""Free-surface flags: the density rule, the umbrella scan, and droplets whose PPE block would be singular."""
import numpy as np
import pytest

from pisph.free_surface import (detect_free_surface, open_umbrella, skin_density, truncated_lattice_density,
                                unanchored_clusters)
from pisph.kernels import kernel_id
from pisph.neighbours import build_neighbour_list
from pisph.operators import predicted_density
from pisph.particles import FLUID, WALL

DX = 0.01
H = 1.3 * DX  # the flume's h / dx
RHO0 = 1000.0


def _scene():
    """A 5 x 5 block of fluid with one surface particle, a 2-particle droplet by a wall, a lone
    particle and (index 9 of the halo, last) a 2-particle group touching the halo."""
    dx = 0.01
    gx, gz = np.meshgrid(np.arange(5) * dx, np.arange(5) * dx)
    x = [*gx.ravel(), 0.2, 0.21, 0.4, 0.6, 0.61, 0.22, 0.22]
    z = [*gz.ravel(), 0.0, 0.0, 0.0, 0.0, 0.0, 0.01, 0.02]
    kind = [FLUID] * 25 + [FLUID, FLUID, FLUID, FLUID, FLUID, WALL, WALL]
    surface = np.zeros(len(x), bool)
    surface[24] = True  # the block's top-right particle
    # owned: everything but the last fluid particle of the pair at x = 0.6 (index 29) and the walls
    order = [*range(29), 30, 31, 29]
    x, z, kind, surface = (np.asarray(a)[order] for a in (x, z, kind, surface))
    return x, z, np.asarray(kind, np.int8), surface, 30


def test_only_droplets_without_surface_or_halo_are_spray():
    x, z, kind, surface, n_owned = _scene()
    nl = build_neighbour_list(x, z, 0.026)
    spray = unanchored_clusters(nl.offsets, nl.indices, x, z, kind, surface, 0.026, n_owned)
    assert not spray[:25].any()  # the block reaches a surface particle
    assert spray[25] and spray[26]  # the droplet by the wall sees only walls and itself
    assert spray[27]  # the lone particle
    assert not spray[28]  # its partner at index 31 is a halo particle: another rank decides
    assert not spray[29:].any()  # walls are never flagged


def _clusters_by_union(x, z, kind, surface, radius, n_owned):
    """The definition, pair by pair in Python: owned fluid particles linked (within `radius`) to each other and to
    halo fluid particles; a cluster with a surface particle or a halo particle is anchored."""
    parent = list(range(len(x)))

    def root(a):
        while parent[a] != a:
            a = parent[a]
        return a
    for a in range(n_owned):
        for b in range(len(x)):
            if b != a and kind[a] == FLUID and kind[b] == FLUID and (x[a] - x[b]) ** 2 + (z[a] - z[b]) ** 2 < radius ** 2:
                parent[root(a)] = root(b)
    anchored = {root(a) for a in range(len(x)) if kind[a] == FLUID and (surface[a] or a >= n_owned)}
    return np.array([kind[a] == FLUID and root(a) not in anchored for a in range(n_owned)])


def test_spray_is_what_no_anchor_reaches_in_a_scatter_of_droplets():
    # 400 particles scattered so sparsely that they form many small clusters (41 of the 340 owned are spray; 38
    # differ if the halo anchors nothing, 17 if the surface does not), a tenth walls, a tenth surface, the last 60
    # a halo: the search must agree with the definition on every particle
    rng = np.random.default_rng(7)
    x, z = rng.uniform(0.0, 0.5, 400), rng.uniform(0.0, 0.5, 400)
    kind = np.where(rng.uniform(size=400) < 0.1, WALL, FLUID).astype(np.int8)
    surface = rng.uniform(size=400) < 0.1
    radius, n_owned = 0.026, 340
    nl = build_neighbour_list(x, z, radius)
    spray = unanchored_clusters(nl.offsets, nl.indices, x, z, kind, surface, radius, n_owned)
    expected = _clusters_by_union(x, z, kind, surface, radius, n_owned)
    assert 20 < expected.sum() < n_owned - 20  # both kinds present in numbers
    assert np.array_equal(spray, expected)


def _layer(sx, sz, skin=None, jitter=0.0, seed=1, rows=12):
    """A lattice of fluid 30 across and `rows` deep, strained by sx horizontally and sz vertically, on three
    rows of wall. skin = (spacing, gap): the top row replaced by particles `spacing` dx apart, `gap` dx over
    the row below."""
    gx, gz = np.meshgrid((np.arange(30) + 0.5) * DX * sx, (np.arange(rows) + 0.5) * DX * sz)
    x, z = gx.ravel(), gz.ravel()
    if skin is not None:
        below = z < z.max() - 1e-9
        top_x = np.arange(0.25 * DX, x.max(), skin[0] * DX)
        x = np.r_[x[below], top_x]
        z = np.r_[z[below], np.full(top_x.size, z[below].max() + skin[1] * DX)]
    rng = np.random.default_rng(seed)
    x, z = x + rng.uniform(-jitter, jitter, x.size) * DX, z + rng.uniform(-jitter, jitter, x.size) * DX
    wx, wz = np.meshgrid((np.arange(30) + 0.5) * DX * sx, -(np.arange(3) + 0.5) * DX * sz)
    kind = np.r_[np.full(x.size, FLUID, np.int8), np.full(wx.size, WALL, np.int8)]
    x, z = np.r_[x, wx.ravel()], np.r_[z, wz.ravel()]
    mass = np.full(x.size, RHO0 * DX * DX)
    nl = build_neighbour_list(x, z, 2.0 * H)
    rho = predicted_density(nl.offsets, nl.indices, x, z, mass, kind, H, kernel_id("cubic_spline"), x.size, 0.0)
    density = detect_free_surface(rho, kind, RHO0, 0.95)
    umbrella = open_umbrella(nl.offsets, nl.indices, x, z, mass, RHO0, kind, H, kernel_id("cubic_spline"), x.size)
    fluid = kind == FLUID
    top = fluid & (z > z[fluid].max() - 0.5 * DX)
    inner = fluid & (np.abs(x - x[fluid].mean()) < 8.0 * DX * sx)  # away from the lattice's open sides
    return rho, density, umbrella, top & inner, ~top & inner


@pytest.mark.parametrize("strain", [(1.0, 1.0), (1 / 1.45, 1.45)])
def test_both_tests_flag_the_top_row_of_a_lattice_and_nothing_under_it(strain):
    # a regular layer, and the Lagrangian strain under an A/d = 0.45 crest (the column stretched by 1.45)
    _, density, umbrella, top, under = _layer(*strain, jitter=0.05)
    assert density[top].all() and not density[under].any()
    assert umbrella[top].all() and not umbrella[under].any()


def test_umbrella_flags_the_skin_the_density_test_misses():
    # The top of the A/d = 0.45 crest in `solitary_flat` (d/20, t = 1.8 s, measured): the top row bunched to
    # 0.58 dx apart, 1.6 dx over the next; its summation densities read 0.97-1.02 rho0, none below the 0.95
    # threshold, so the crest had no P = 0 row. The same skin on the lattice reads 0.98 rho0.
    rho, density, umbrella, top, under = _layer(1 / 1.45, 1.45, skin=(0.58, 1.6))
    assert rho[top].min() > 0.95 * RHO0 and not density[top].any()
    assert umbrella[top].all() and not umbrella[under].any()


def test_umbrella_leaves_particles_by_a_wall_to_the_density_test():
    # Scanned, the surface next to a stopped piston flickered and its noise grew (free_surface.open_umbrella):
    # a particle with a wall or dummy particle in its support is not scanned. A film two rows deep has the
    # floor's wall rows in every support: the density test flags its top row, the umbrella none of it but the
    # two open corners, cut to below FILM_EIGENVALUE at the layer's ends, which the density test flags too.
    rho, density, umbrella, top, under = _layer(1.0, 1.0, rows=2)
    assert density[top].all() and not umbrella[top | under].any()
    assert np.count_nonzero(umbrella) == 2 and density[umbrella].all()


@pytest.mark.parametrize("offset, flagged", [
    ((0.0, 0.5), False),    # straight over it, near: in the cone (|r_ab| < sqrt(2) h, the diamond about T)
    ((0.0, 1.8), False),    # straight over it, far: in the disc of radius h about T
    ((0.65, 0.35), True),   # in that disc but outside the diamond, and nearer than sqrt(2) h: not in the region
    ((1.2, 1.2), True),     # beyond sqrt(2) h and outside the disc
])
def test_umbrella_scan_region(offset, flagged):
    # One particle added, at offset * h from a top-row particle of a regular fluid lattice (no walls, whose
    # normal is straight up, T = r_a + h z): it covers the particle only inside the region. The added
    # particle keeps the first-moment eigenvalue of the scanned one at 0.52-0.63, below 0.75.
    gx, gz = np.meshgrid((np.arange(30) + 0.5) * DX, (np.arange(12) + 0.5) * DX)
    x, z = gx.ravel(), gz.ravel()
    a = int(np.argmin(np.abs(x - 15 * DX) + np.abs(z - z.max())))
    x, z = np.r_[x, x[a] + offset[0] * H], np.r_[z, z[a] + offset[1] * H]
    kind, mass = np.full(x.size, FLUID, np.int8), np.full(x.size, RHO0 * DX * DX)
    nl = build_neighbour_list(x, z, 2.0 * H)
    umbrella = open_umbrella(nl.offsets, nl.indices, x, z, mass, RHO0, kind, H, kernel_id("cubic_spline"), x.size)
    assert umbrella[a] == flagged


def test_a_filament_along_a_wall_is_a_surface_particle():
    # The 40-across dam break blew up on such a filament (docs/validation.md#dam_break): particles bunched 0.5 dx
    # apart in one column 1.5 dx from a wall. The wall's dummies and the column's own neighbours fill its kernel
    # sum above 0.95 rho0, and the umbrella scan leaves particles by a wall to the density test; its smallest
    # first-moment eigenvalue, 0.11, flags it (a lattice's top row reads 0.50, which the two-row film above keeps).
    fz = np.arange(30) * 0.5 * DX
    wx, wz = np.meshgrid(-(np.arange(3) + 0.5) * DX, (np.arange(25) - 5) * DX)
    x, z = np.r_[np.full(fz.size, 1.5 * DX), wx.ravel()], np.r_[fz, wz.ravel()]
    kind = np.r_[np.full(fz.size, FLUID, np.int8), np.full(wx.size, WALL, np.int8)]
    mass = np.full(x.size, RHO0 * DX * DX)
    nl = build_neighbour_list(x, z, 2.0 * H)
    rho = predicted_density(nl.offsets, nl.indices, x, z, mass, kind, H, kernel_id("cubic_spline"), x.size, 0.0)
    umbrella = open_umbrella(nl.offsets, nl.indices, x, z, mass, RHO0, kind, H, kernel_id("cubic_spline"), x.size)
    middle = (kind == FLUID) & (np.abs(fz.mean() - z) < 5 * DX)  # away from the column's open ends
    assert rho[middle].min() > 0.95 * RHO0 and not detect_free_surface(rho, kind, RHO0, 0.95)[middle].any()
    assert umbrella[middle].all() and not umbrella[kind != FLUID].any()


def test_the_pass_at_the_predicted_positions_equals_its_kernels():
    # predicted_pass makes rho*, the umbrella test and div u* in one loop over the pairs; on a jittered layer on a
    # wall, with a free surface, a solid lift and a velocity field, its rho* and div u* must be what
    # predicted_density and velocity_divergence give, to round-off (1e-12 of their scale: sums of some 20 terms,
    # added in another order). Its umbrella flags (open_umbrella is this pass; the tests above check its rules)
    # must not depend on the divergence being made beside them, and must be the layer's top row: every top
    # particle away from the open sides, no particle two rows down there.
    from pisph.operators import velocity_divergence
    from pisph.predicted_pass import predicted_pass

    gx, gz = np.meshgrid((np.arange(30) + 0.5) * DX, (np.arange(12) + 0.5) * DX)
    rng = np.random.default_rng(7)
    x, z = gx.ravel() + rng.uniform(-0.2, 0.2, gx.size) * DX, gz.ravel() + rng.uniform(-0.2, 0.2, gx.size) * DX
    wx, wz = np.meshgrid((np.arange(30) + 0.5) * DX, -(np.arange(3) + 0.5) * DX)
    kind = np.r_[np.full(x.size, FLUID, np.int8), np.full(wx.size, WALL, np.int8)]
    x, z = np.r_[x, wx.ravel()], np.r_[z, wz.ravel()]
    u, w = np.sin(20.0 * x) * (kind == FLUID), np.cos(15.0 * z) * z * (kind == FLUID)
    mass = np.full(x.size, RHO0 * DX * DX)
    kernel, lift = kernel_id("cubic_spline"), 0.05 * DX
    nl = build_neighbour_list(x, z, 2.0 * H + lift)
    rho, div, umbrella = predicted_pass(nl.offsets, nl.indices, x, z, u, w, mass, RHO0, kind, H, kernel, x.size, lift,
                                        True, True)
    assert np.allclose(rho, predicted_density(nl.offsets, nl.indices, x, z, mass, kind, H, kernel, x.size, lift),
                       rtol=1e-12, atol=0.0)
    expected = velocity_divergence(nl.offsets, nl.indices, x, z, u, w, mass, np.full(x.size, RHO0), kind, H, kernel,
                                   x.size)
    assert np.abs(expected).max() > 1.0  # the field has a divergence to compare
    assert np.allclose(div, expected, rtol=0.0, atol=1e-12 * np.abs(expected).max())
    alone = predicted_pass(nl.offsets, nl.indices, x, z, u, w, mass, RHO0, kind, H, kernel, x.size, lift, True,
                           False)
    assert np.array_equal(alone[0], rho) and not alone[1].any() and np.array_equal(alone[2], umbrella)
    fluid = kind == FLUID
    inner = fluid & (np.abs(x - 0.15) < 0.08)
    row = np.rint(gz.ravel() / DX - 0.5)
    top, deep = np.zeros(x.size, bool), np.zeros(x.size, bool)
    top[:row.size], deep[:row.size] = row == 11, row <= 9
    assert umbrella[top & inner].all() and not umbrella[deep & inner].any()
    off = predicted_pass(nl.offsets, nl.indices, x, z, u, w, mass, RHO0, kind, H, kernel, x.size, lift, False, False)
    assert np.array_equal(off[0], rho) and not off[1].any() and not off[2].any()


def test_still_water_reads_half_a_spacing_of_head_on_its_top_row(tank_scene):
    # The default scheme's "robin" surface row puts P = 0 where the water ends, dx/2 above the top row's centres
    # (`ppe_assembly._surface_row`): hydrostatic still water then reads rho0 g dx/2 there. The row is exact for a
    # linear pressure; the bound, 1 % of it on every top-row particle (corners by the walls included), leaves room
    # for the walls' share of the gradient (measured values in docs/validation.md, "The surface condition").
    import pisph
    from pisph.schemes import DEFAULT_SCHEME
    scene = tank_scene(t_end=0.2)
    assert scene.numerics.name == DEFAULT_SCHEME
    sim = pisph.Simulation(scene)
    sim.run()
    f = sim.fields()
    sim.close()
    fluid = f["kind"] == FLUID
    top = fluid & (f["z"] > f["z"][fluid].max() - 0.25 * 0.02)
    assert top.sum() == 50  # the whole top row, 1 m at dx = 0.02
    assert np.allclose(f["p"][top], RHO0 * 9.81 * 0.01, rtol=0.01)


def test_still_waters_top_rows_stay_at_their_lattice_places(tank_scene):
    # The skin under the surface reads a summation density short of rho0 by the kernel's truncation; the density
    # correction takes the truncated lattice's density as its reference there (`free_surface.skin_density`). With
    # rho0 it drew the top rows down, the top row by 0.023 dx in 1 s (docs/validation.md, "The surface condition");
    # measured now: 2e-4 dx. Bound 0.005 dx, a fifth of that sinking, on each of the top four rows.
    import pisph
    sim = pisph.Simulation(tank_scene(t_end=1.0))
    sim.run()
    f = sim.fields()
    sim.close()
    fluid = f["kind"] == FLUID
    for k in range(4):
        lattice = 0.49 - 0.02 * k
        row = fluid & (np.abs(f["z"] - lattice) < 0.25 * 0.02)
        assert row.sum() == 50
        assert abs(f["z"][row].mean() - lattice) < 0.005 * 0.02


def test_a_closed_boxs_pinned_particle_is_no_skin():
    # A closed domain fixes its pressure at one particle, flagged as a surface particle (`Projection._compatible`);
    # it is no surface, and the density correction keeps rho0 as the reference round it. With the skin's reference
    # there the pin in the corner of a box of still water under a lid moved 0.13 dx in 1 s; measured now: 3.5e-6 dx.
    # Bound 1e-3 dx on every particle, a hundredth of that drift.
    import pisph
    dx = 0.01
    scene = pisph.Scene.from_dict({"name": "box", "dx": dx, "t_end": 1.0, "scheme": "pisph",
                                   "tank": {"length": 0.2, "height": 0.1, "lid": True},
                                   "fluid": [{"x_min": 0.0, "x_max": 0.2, "z_min": 0.0, "z_max": 0.1}]})
    sim = pisph.Simulation(scene)
    start = sim.fields()
    sim.run()
    end = sim.fields()
    sim.close()
    a, b = np.argsort(start["gid"]), np.argsort(end["gid"])
    fluid = start["kind"][a] == FLUID
    moved = np.hypot(end["x"][b] - start["x"][a], end["z"][b] - start["z"][a])[fluid]
    assert moved.max() < 1e-3 * dx


@pytest.mark.parametrize("h_factor", [1.3, 1.8])
def test_the_skins_reference_is_the_cut_lattices_summation_density(h_factor):
    # A square lattice cut by a surface over its top row: its summation density, row by row below the top, is what
    # `skin_density` takes as the density correction's reference, so the correction sees no density error in a still
    # lattice's skin. Columns far from the block's sides; exact to round-off (1e-12).
    h = h_factor * DX
    gx, gz = np.meshgrid(np.arange(30) * DX, np.arange(12) * DX)
    x, z = gx.ravel(), gz.ravel()
    kind = np.full(x.size, FLUID, np.int8)
    surface = np.isclose(z, z.max())
    nl = build_neighbour_list(x, z, 2.0 * h)
    mass = np.full(x.size, RHO0 * DX * DX)
    rho = predicted_density(nl.offsets, nl.indices, x, z, mass, kind, h, kernel_id("cubic_spline"), x.size, 0.0)
    reference = skin_density(nl.offsets, nl.indices, x, z, kind, surface,
                             truncated_lattice_density(h, DX, kernel_id("cubic_spline")), DX, x.size)
    middle = np.abs(x - 0.145) < 0.06
    interior = middle & (z < 0.05) & (z > 0.03)  # whole supports: the lattice's own density
    skin = middle & (z > 0.11 - 2.0 * h)
    assert reference[interior] == pytest.approx(1.0)
    assert reference[skin].min() < 0.8  # the top row's truncation is in it
    assert np.allclose(reference[skin] * rho[interior].mean(), rho[skin], rtol=1e-12)
