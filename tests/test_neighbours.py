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
