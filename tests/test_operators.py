"""SPH operators on known fields, in the interior of a particle lattice (METHOD section 3)."""
import numpy as np
import pytest

from pisph import operators
from pisph.kernels import CUBIC_SPLINE, WENDLAND_C2
from pisph.neighbours import build_neighbour_list
from pisph.particles import FLUID
from conftest import csr_matvec, lattice, ppe_rows

RHO0 = 1000.0
DX = 0.01


def _lattice_sum(kernel, h, term):
    """sum over the lattice offsets (i, j) != 0 of dx^2 term(dx_vec, dz_vec, r, dW/dr): numpy, independent of the loops."""
    from pisph.kernels import kernel_derivative
    n = int(np.ceil(2 * h / DX)) + 1
    total = 0.0
    for i in range(-n, n + 1):
        for j in range(-n, n + 1):
            if i == 0 and j == 0:
                continue
            rx, rz = i * DX, j * DX  # r_b - r_a
            r = np.hypot(rx, rz)
            total += DX * DX * term(rx, rz, r, kernel_derivative(r, h, kernel))
    return total


def _setup(kernel, h_factor=1.3, jitter=0.0):
    x, z = lattice(30, DX, jitter=jitter)
    h = h_factor * DX
    nl = build_neighbour_list(x, z, 2 * h)
    mass = np.full(x.size, RHO0 * DX * DX)
    kind = np.full(x.size, FLUID, np.int8)
    interior = (x > 6 * DX) & (x < 24 * DX) & (z > 6 * DX) & (z < 24 * DX)
    return x, z, h, nl, mass, kind, interior


@pytest.mark.parametrize("kernel", [CUBIC_SPLINE, WENDLAND_C2])
@pytest.mark.parametrize("jitter", [0.0, 0.2])
def test_corrected_gradient_is_exact_for_linear_pressure(kernel, jitter):
    # The renormalised gradient reproduces a linear field to round-off, even on a disordered set.
    x, z, h, nl, mass, kind, interior = _setup(kernel, jitter=jitter)
    p = 3000.0 * x - 9810.0 * z + 50.0
    rho = np.full(x.size, RHO0)
    gx, gz = operators.pressure_gradient_corrected(nl.offsets, nl.indices, x, z, p, mass / rho, 1.0 / rho, kind, h, kernel,
                                                   x.size, 0.4)
    assert np.allclose(gx[interior], 3.0, rtol=1e-9)
    assert np.allclose(gz[interior], -9.81, rtol=1e-9)


@pytest.mark.parametrize("kernel", [CUBIC_SPLINE, WENDLAND_C2])
def test_symmetric_gradient_of_linear_pressure_on_a_lattice(kernel):
    # Eq. (17) on a regular lattice returns the exact gradient times the lattice moment
    # m = sum_b V (z_b - z_a)^2 |dW/dr| / r (1 for the continuous kernel); the loop must match
    # that sum to round-off, and the moment must be within 3 % of 1 at h = 1.3 dx
    # (measured: 1.011 cubic spline, 0.974 Wendland C2).
    x, z, h, nl, mass, kind, interior = _setup(kernel)
    p = 1.0e5 - 9810.0 * z
    rho = np.full(x.size, RHO0)
    gx, gz = operators.pressure_gradient(nl.offsets, nl.indices, x, z, p, mass, rho, kind, h, kernel, x.size)
    moment = _lattice_sum(kernel, h, lambda rx, rz, r, dw: -rz * rz * dw / r)
    assert moment == pytest.approx(1.0, abs=0.03)
    assert np.allclose(gz[interior], -9.81 * moment, rtol=1e-9)
    assert np.allclose(gx[interior], 0.0, atol=1e-9)


@pytest.mark.parametrize("kernel", [CUBIC_SPLINE, WENDLAND_C2])
def test_ppe_rows_give_the_laplacian_of_a_quadratic(kernel):
    # Eq. (20) as assembled: row a . P = -lap(P)_a / rho0 for P = x^2 + 2 z^2 (lap = 6).
    # On a lattice the rows give the lattice sum sum_b V 2 (P_b - P_a) |r dW/dr| / (r^2 + eta^2)
    # exactly; that sum is within 5 % of 6 at h = 1.3 dx (measured: 0.3 % cubic spline,
    # -3.7 % Wendland C2, which is the lattice's quadrature error of the kernel).
    x, z, h, nl, mass, kind, interior = _setup(kernel)
    n = x.size
    rho = np.full(n, RHO0)
    surface = np.zeros(n, np.bool_)
    unknown = np.arange(n)
    indptr, cols, vals, rhs = ppe_rows(nl.offsets, nl.indices, x, z, mass / rho, 1.0 / rho, kind, surface, surface, unknown,
                                       np.zeros(n), np.zeros(n), np.zeros(n), unknown, h, kernel)
    p = x ** 2 + 2 * z ** 2
    laplacian = -csr_matvec(indptr, cols, vals, p) * RHO0
    eta2 = (0.1 * h) ** 2
    expected = _lattice_sum(kernel, h, lambda rx, rz, r, dw: 2 * (rx * rx + 2 * rz * rz) * (-r * dw) / (r * r + eta2))
    assert expected == pytest.approx(6.0, rel=0.05)
    assert np.allclose(laplacian[interior], expected, rtol=1e-9)
    # rows sum to zero (a constant pressure has no Laplacian) and the diagonal is positive
    assert np.allclose(csr_matvec(indptr, cols, vals, np.ones(n)), 0.0, atol=1e-9 * abs(vals).max())
    diagonal = np.array([vals[indptr[r]:indptr[r + 1]][cols[indptr[r]:indptr[r + 1]] == r][0] for r in range(n)])
    assert np.all(diagonal > 0)


def _rows(x, z, h, nl, mass, kind, kernel, moment_floor):
    n = x.size
    unknown = np.arange(n)
    return ppe_rows(nl.offsets, nl.indices, x, z, mass / RHO0, np.full(n, 1.0 / RHO0), kind, np.zeros(n, np.bool_),
                    np.zeros(n, np.bool_), unknown,
                    np.zeros(n), np.zeros(n), np.zeros(n), unknown, h, kernel, moment_floor=moment_floor)


@pytest.mark.parametrize("kernel", [CUBIC_SPLINE, WENDLAND_C2])
def test_corrected_laplacian_is_exact_for_a_linear_pressure_on_disordered_particles(kernel):
    # The hydrostatic field must satisfy the interior rows (lap P = 0) whatever the arrangement. With
    # 0.2 dx of jitter Eq. (20) reads a linear P as a Laplacian of up to 0.45 (cubic) / 0.66 (Wendland)
    # times |grad P| / dx (measured); the corrected rows give 2.5e-14 of it (round-off; the bound
    # 1e-6 only says "round-off, not first order in the disorder").
    x, z, h, nl, mass, kind, interior = _setup(kernel, jitter=0.2)
    p = 3000.0 * x - 9810.0 * z + 50.0
    standard = csr_matvec(*_rows(x, z, h, nl, mass, kind, kernel, -1.0)[:3], p) * RHO0
    corrected = csr_matvec(*_rows(x, z, h, nl, mass, kind, kernel, 0.4)[:3], p) * RHO0
    scale = 9810.0 / DX
    assert np.abs(standard[interior]).max() > 0.05 * scale  # the error the correction removes is there
    assert np.abs(corrected[interior]).max() < 1e-6 * scale
    # on a lattice the correction vanishes (m_a = 0 by symmetry): the same rows as Eq. (20)
    x, z, h, nl, mass, kind, interior = _setup(kernel)
    quadratic = x ** 2 + 2 * z ** 2
    a, b = (csr_matvec(*_rows(x, z, h, nl, mass, kind, kernel, f)[:3], quadratic) for f in (-1.0, 0.4))
    assert np.allclose(a[interior], b[interior], rtol=1e-9, atol=0.0)


def test_divergence_of_linear_velocity():
    # Difference form: exact zero for uniform flow; a linear field to the lattice moment
    # (sum_b V (x_b - x_a)^2 |dW/dr| / r = 1.011 for the cubic spline at h = 1.3 dx).
    x, z, h, nl, mass, kind, interior = _setup(CUBIC_SPLINE)
    rho = np.full(x.size, RHO0)
    uniform = operators.velocity_divergence(nl.offsets, nl.indices, x, z, np.full(x.size, 2.0), np.full(x.size, -1.0),
                                            mass, rho, kind, h, CUBIC_SPLINE, x.size)
    assert np.abs(uniform).max() < 1e-9
    div = operators.velocity_divergence(nl.offsets, nl.indices, x, z, 0.5 * x, 1.5 * z, mass, rho, kind, h,
                                        CUBIC_SPLINE, x.size)
    moment = _lattice_sum(CUBIC_SPLINE, h, lambda rx, rz, r, dw: -rx * rx * dw / r)
    assert moment == pytest.approx(1.0, abs=0.03)
    assert np.allclose(div[interior], 2.0 * moment, rtol=1e-9)


def test_viscous_term_of_a_quadratic_profile():
    # Eq. (19) for u = z^2: nu lap u = 2 nu. Morris' operator is second order on a lattice (2 %).
    x, z, h, nl, mass, kind, interior = _setup(CUBIC_SPLINE)
    rho = np.full(x.size, RHO0)
    nu = 1.0e-3
    ax, az = operators.viscous_acceleration(nl.offsets, nl.indices, x, z, z ** 2, np.zeros(x.size), mass, rho, kind,
                                            nu, h, CUBIC_SPLINE, x.size)
    assert np.allclose(ax[interior], 2 * nu, rtol=0.02)
    assert np.allclose(az[interior], 0.0, atol=1e-12)


def test_summation_density_of_the_lattice_is_rho0():
    from pisph.geometry import lattice_mass
    from pisph.scene import FluidBlock, Scene, Tank
    scene = Scene(name="s", dx=DX, t_end=1.0, h_factor=1.3, tank=Tank(0.3, 0.3), fluid=(FluidBlock(0.0, 0.3, 0.0, 0.3),))
    x, z, h, nl, _, kind, interior = _setup(CUBIC_SPLINE)
    mass = np.full(x.size, lattice_mass(scene))
    rho = operators.predicted_density(nl.offsets, nl.indices, x, z, mass, kind, h, CUBIC_SPLINE, x.size, 0.0)
    assert np.allclose(rho[interior], RHO0, rtol=1e-12)
