"""Fickian particle shifting (Lind et al. 2012), off unless a scene asks for it."""
import numpy as np

import pisph
from conftest import scheme_variant
from pisph.kernels import CUBIC_SPLINE
from pisph.neighbours import build_neighbour_list
from pisph.particles import FLUID
from pisph.shifting import shift_particles
from conftest import lattice

DX = 0.01


def _shift(x, z, u, w, surface=None):
    h = 1.3 * DX
    nl = build_neighbour_list(x, z, 2 * h)
    n = x.size
    surface = np.zeros(n, np.bool_) if surface is None else surface
    return shift_particles(nl.offsets, nl.indices, x, z, u, w, np.full(n, 1000 * DX * DX), np.full(n, 1000.0),
                           np.full(n, FLUID, np.int8), surface, h, CUBIC_SPLINE, DX, 2.0, 1e-3, 0.2 * DX, n)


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


def test_shifting_is_a_stage_only_when_asked():
    plain = pisph.Simulation(pisph.load_case("dam_break", dx=0.0146, t_end=0.05))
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
