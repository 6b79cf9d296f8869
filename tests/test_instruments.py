"""Instruments read what the particles hold: gauges, probes, profiles and the crest tracker."""
import numpy as np
import pytest

from pisph.decomposition import Decomposition
from pisph.geometry import build_particles
from pisph.instruments import InstrumentSet
from pisph.particles import FLUID
from pisph.scene import Crest, FluidBlock, Gauge, Instruments, Probe, Profile, Scene, Tank

DX, DEPTH = 0.01, 0.1


def _scene(blocks=((0.0, 2.0, 0.0, DEPTH),), **instruments):
    spec = dict(gauges=(Gauge("col", 1.0), Gauge("near", 1.0, "nearest_surface"), Gauge("col_off", 0.7333)),
                probes=(Probe("mid", 1.0, 0.05), Probe("floor", 1.3, 0.001)),
                profiles=(Profile("line", 1.004, (0.0,), points=31, z_max=0.15),), crest=Crest(0.2, 1.8))
    spec.update(instruments)
    return Scene(name="flume", dx=DX, t_end=0.1, tank=Tank(2.0, 0.3), fluid=tuple(FluidBlock(*b) for b in blocks),
                 instruments=Instruments(**spec))


def _sample(scene, fill=None):
    p = build_particles(scene)
    if fill is not None:
        fill(p)
    instruments = InstrumentSet(scene, Decomposition())
    instruments.sample(0.0, p, len(p), force=True)
    return instruments.records()


def test_gauges_read_the_still_level_on_a_lattice():
    def top_row_is_surface(p):  # what the first step's free-surface detection flags
        p.free_surface[:] = (p.kind == FLUID) & (p.z > DEPTH - DX)

    records = _sample(_scene(), top_row_is_surface)
    # Column: sum_b dx^2 W1 with h1 = 2 dx is exact on the lattice (a cubic B-spline's partition of
    # unity), at a column centre (1.0 - dx/2 is a column; 1.0 lies between two) and off-lattice alike.
    assert abs(records["gauges"]["col"][0]) < 1e-12
    assert abs(records["gauges"]["col_off"][0]) < 1e-12
    # Nearest surface particles: top row at d - dx/2, plus dx/2.
    assert abs(records["gauges"]["near"][0]) < 1e-12
    crest = records["crest"]
    assert np.abs(crest["envelope"]).max() < 1e-12


def test_crest_tracker_finds_a_raised_block():
    # a block 2 dx high and 20 dx wide on top of the still water around x = 1.0 m
    records = _sample(_scene(blocks=((0.0, 2.0, 0.0, DEPTH), (0.9, 1.1, DEPTH, DEPTH + 2 * DX))))
    crest = records["crest"]
    # inside the block, 4 dx from its edges, the column is whole: exactly 2 dx
    assert crest["eta_max"][0] == pytest.approx(2 * DX, abs=1e-12)
    assert 0.9 + 4 * DX <= crest["x_of_max"][0] <= 1.1 - 4 * DX
    assert records["gauges"]["col"][0] == pytest.approx(2 * DX, abs=1e-12)


def test_pressure_probe_and_velocity_profile_interpolate_known_fields():
    rho0, g = 1000.0, 9.81
    slope = 0.3  # u = slope z [1/s], w = -slope x

    def fill(p):
        fluid = p.kind == FLUID
        p.p[:] = rho0 * g * (DEPTH - p.z)  # hydrostatic everywhere, solids included
        p.u[:] = np.where(fluid, slope * p.z, 0.0)
        p.w[:] = np.where(fluid, -slope * p.x, 0.0)

    records = _sample(_scene(), fill)
    p_mid, dyn_mid = records["probes"]["mid"][0]
    # A linear field is reproduced by Shepard interpolation where the support is symmetric (the mid
    # probe sits at a lattice node); round-off only.
    assert p_mid == pytest.approx(rho0 * g * (DEPTH - 0.05), rel=1e-12)
    assert abs(dyn_mid) < 1e-9
    # At 1 mm above the floor the support holds the wall and dummy particles with their (here
    # hydrostatic) pressures; an asymmetric support costs at most the field change over dx.
    p_floor, dyn_floor = records["probes"]["floor"][0]
    assert abs(dyn_floor) < rho0 * g * DX
    profile = records["profiles"]["line"][0]
    z, u, w = profile["z"], profile["u"], profile["w"]
    interior = (z > 2.6 * DX) & (z < DEPTH - 2.6 * DX)  # full fluid support, no wall or surface
    assert interior.sum() >= 8
    # Off-node points (x = 1.004): the first moment of the weights is not zero, so a linear field is
    # off by at most its change over dx times the moment; 2 % of slope dx bounds what we measured.
    assert np.abs(u[interior] - slope * z[interior]).max() < 0.02 * slope * DX
    assert np.abs(w[interior] + slope * 1.004).max() < 0.02 * slope * DX
    dry = z > DEPTH + 2 * 1.3 * DX  # beyond the kernel reach of the top row
    assert np.isnan(u[dry]).all() and np.isnan(w[dry]).all()
    assert profile["requested_time"] == 0.0


def test_sampling_interval_and_profile_times():
    scene = _scene(interval=0.1, profiles=(Profile("line", 1.0, (0.05, 0.25), points=5),))
    p = build_particles(scene)
    instruments = InstrumentSet(scene, Decomposition())
    for t in np.arange(0.0, 0.31, 0.02):
        instruments.sample(float(t), p, len(p))
    records = instruments.records()
    # samples at the first step at or after 0, 0.1, 0.2, 0.3
    assert np.allclose(records["time"], [0.0, 0.1, 0.2, 0.3], atol=0.021)
    # each profile at the first step at or after its requested time
    times = [rec["time"] for rec in records["profiles"]["line"]]
    assert times == pytest.approx([0.06, 0.26])
