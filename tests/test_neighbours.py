"""The cell-linked-list neighbour search equals brute force."""
import numpy as np
import pytest

from pisph.neighbours import build_neighbour_list, within


def _brute(x, z, radius):
    d = np.hypot(x[:, None] - x[None, :], z[:, None] - z[None, :])
    return [set(np.flatnonzero((d[a] < radius) & (np.arange(x.size) != a))) for a in range(x.size)]


@pytest.mark.parametrize("seed,n,radius", [(0, 400, 0.05), (1, 1000, 0.021), (2, 50, 2.0)])
def test_neighbour_list_equals_brute_force(seed, n, radius):
    rng = np.random.default_rng(seed)
    x = rng.uniform(-0.3, 0.7, n)
    z = rng.uniform(0.0, 0.4, n)
    x[:5] = x[5]  # coincident points are neighbours of each other
    z[:5] = z[5]
    nl = build_neighbour_list(x, z, radius)
    expected = _brute(x, z, radius)
    for a in range(n):
        found = nl.indices[nl.offsets[a]:nl.offsets[a + 1]]
        assert len(found) == len(set(found)), "duplicate neighbour"
        assert set(found) == expected[a]


def test_empty_and_invalid():
    nl = build_neighbour_list(np.zeros(0), np.zeros(0), 0.1)
    assert nl.offsets.tolist() == [0] and nl.indices.size == 0
    with pytest.raises(ValueError):
        build_neighbour_list(np.zeros(3), np.zeros(3), 0.0)


def _cell_order(x, z, radius):
    """The lists in the order the search promises (every assembly and operator sums in it, so a change of
    order changes results in the last bits): cells column by column (i, then j), within a cell by index."""
    i = ((x - x.min()) / radius).astype(int)
    j = ((z - z.min()) / radius).astype(int)
    lists = []
    for a in range(x.size):
        found = []
        for ci in range(i[a] - 1, i[a] + 2):
            for cj in range(j[a] - 1, j[a] + 2):
                for b in np.flatnonzero((i == ci) & (j == cj)):
                    if b != a and (x[a] - x[b]) ** 2 + (z[a] - z[b]) ** 2 < radius * radius:
                        found.append(b)
        lists.append(found)
    return lists


def test_neighbour_lists_come_in_cell_order():
    rng = np.random.default_rng(3)
    x = rng.uniform(-0.3, 0.7, 600)
    z = rng.uniform(0.0, 0.4, 600)
    nl = build_neighbour_list(x, z, 0.05)
    for a, expected in enumerate(_cell_order(x, z, 0.05)):
        assert nl.indices[nl.offsets[a]:nl.offsets[a + 1]].tolist() == expected


def test_within_cuts_a_skinned_list_at_moved_positions_in_its_order():
    # A list with a skin, searched at r0, cut at positions moved by less than half the skin: the pairs closer
    # than the support there (brute force), in the skinned list's order (the loops' sums keep their order).
    rng = np.random.default_rng(3)
    x0, z0 = rng.uniform(0.0, 1.0, 800), rng.uniform(0.0, 0.5, 800)
    support, skin = 0.04, 0.02
    nl = build_neighbour_list(x0, z0, support + skin)
    x, z = x0 + rng.uniform(-0.007, 0.007, 800), z0 + rng.uniform(-0.007, 0.007, 800)
    near = within(nl, x, z, support)
    expected = _brute(x, z, support)
    for a in range(800):
        full = nl.indices[nl.offsets[a]:nl.offsets[a + 1]]
        kept = near.indices[near.offsets[a]:near.offsets[a + 1]]
        assert set(kept) == expected[a]
        assert kept.tolist() == [b for b in full if b in expected[a]]
    with pytest.raises(ValueError, match="cannot give"):
        within(nl, x, z, support + 2 * skin)


def test_a_per_particle_skin_keeps_the_pairs_within_the_core_and_both_skins_in_cell_order():
    # pairs closer than core + s_a + s_b (brute force), in the order of the cells of the list's radius, which the
    # uniform list of that radius has: a cut of either at positions each particle left by less than its own skin
    # is the same list, in the same order (the step's sums do not change by a bit)
    rng = np.random.default_rng(4)
    n, core = 900, 0.04
    x0, z0 = rng.uniform(0.0, 1.0, n), rng.uniform(0.0, 0.5, n)
    skin = rng.uniform(0.0, 0.01, n)
    skin[::50] = 0.02  # a few fast particles: the cells are theirs
    radius = core + 2 * 0.02
    nl = build_neighbour_list(x0, z0, radius, skin, core)
    uniform = build_neighbour_list(x0, z0, radius)
    d = np.hypot(x0[:, None] - x0[None, :], z0[:, None] - z0[None, :])
    reach = core + skin[:, None] + skin[None, :]
    for a in range(n):
        found = nl.indices[nl.offsets[a]:nl.offsets[a + 1]]
        assert set(found) == set(np.flatnonzero((d[a] < reach[a]) & (np.arange(n) != a)))
        full = uniform.indices[uniform.offsets[a]:uniform.offsets[a + 1]]
        assert found.tolist() == [b for b in full if b in set(found)]
    angle = rng.uniform(0.0, 2 * np.pi, n)
    step = 0.999 * skin * rng.uniform(0.0, 1.0, n)
    x, z = x0 + step * np.cos(angle), z0 + step * np.sin(angle)
    near, near_uniform = within(nl, x, z, core), within(uniform, x, z, core)
    assert near.offsets.tolist() == near_uniform.offsets.tolist()
    assert near.indices.tolist() == near_uniform.indices.tolist()
    assert sum(map(len, _brute(x, z, core))) == near.indices.size


def test_a_skin_wider_than_the_cells_is_refused():
    x = np.linspace(0.0, 1.0, 10)
    with pytest.raises(ValueError, match="exceeds the cell size"):
        build_neighbour_list(x, x, 0.1, np.full(10, 0.04), 0.05)


def test_a_particle_beyond_its_own_skin_makes_the_step_search_again():
    # the step's list takes each particle's own reach (`Projection.skins`); one particle moved past it must make
    # `cover` give a list that holds every pair within the support at the new positions
    import pisph
    from pisph.particles import FLUID

    sim = pisph.Simulation(pisph.load_case("still_water"))
    proj, p = sim.projection, sim.particles
    dt = 1e-3
    skin = proj.skins(p, 0.0, dt)
    nl = build_neighbour_list(p.x, p.z, proj.list_radius(0.0, dt), skin, proj.support)
    anchor = (p.x.copy(), p.z.copy())
    assert proj.cover(nl, anchor, p.x + 0.9 * skin, p.z) is nl  # everyone inside their own skins
    x = p.x.copy()
    fluid = np.flatnonzero(p.kind == FLUID)
    mover = fluid[fluid.size // 2]
    x[mover] += 0.3 * proj.support  # far beyond its skin (about 0.1 mm at rest: 0.01 dx and gravity's terms)
    assert skin[mover] < 0.01 * proj.support
    covered = proj.cover(nl, anchor, x, p.z)
    assert covered is not nl and proj.rebuilds == 1
    near = within(covered, x, p.z, proj.support)
    d = np.hypot(x - x[mover], p.z - p.z[mover])
    expected = set(np.flatnonzero((d < proj.support) & (np.arange(x.size) != mover)))
    assert set(near.indices[near.offsets[mover]:near.offsets[mover + 1]]) == expected


def test_the_list_a_step_hands_on_holds_every_pair_within_the_support_at_its_end():
    # `Projection.advance` hands the shift the density correction's cut (CORRECTION_ROOM beyond the support at the
    # positions before the correction) when the correction moved no particle more than half the room, else the
    # step's list; either must hold every pair within the support at r_{n+1}. The collapsing column moves fast.
    import pisph
    from pisph import projection

    sim = pisph.Simulation(pisph.load_case("dam_break", dx=0.146 / 10))
    seen, cuts = [], []
    correct_density = sim.projection.correct_density

    def keep(p, nl, *args):  # the list the correction reads is its cut
        cuts[:] = [nl]
        return correct_density(p, nl, *args)

    sim.projection.correct_density = keep

    def check(nl, dt):
        p, support = sim.particles, sim.projection.support
        fresh = within(build_neighbour_list(p.x, p.z, 1.01 * support), p.x, p.z, support)
        handed = within(nl, p.x, p.z, support)
        assert handed.offsets.tolist() == fresh.offsets.tolist()
        for a in range(len(p)):
            rows = (set(l.indices[l.offsets[a]:l.offsets[a + 1]].tolist()) for l in (handed, fresh))
            assert next(rows) == next(rows), a
        seen.append(nl is cuts[0])  # the correction's cut, not the step's list

    sim._post_stages.insert(0, check)
    for _ in range(40):
        sim.step()
    assert any(seen)  # the cut was handed on
    room = projection.CORRECTION_ROOM
    try:  # no room at all: every step falls back to the step's list, which must hold too
        projection.CORRECTION_ROOM = 0.0
        seen.clear()
        for _ in range(10):
            sim.step()
        assert not any(seen)
    finally:
        projection.CORRECTION_ROOM = room
