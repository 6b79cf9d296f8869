"""Free-surface flags: the density rule, and droplets whose PPE block would be singular."""
import numpy as np

from pisph.free_surface import unanchored_clusters
from pisph.neighbours import build_neighbour_list
from pisph.particles import FLUID, WALL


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
