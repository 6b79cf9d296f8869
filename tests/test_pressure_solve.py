"""The PPE rows of a rank written into PETSc's diagonal and off-diagonal blocks."""
import numpy as np
import pytest

import pisph
from pisph.kernels import CUBIC_SPLINE
from pisph.neighbours import build_neighbour_list
from pisph.particles import FLUID, WALL
from pisph.ppe_assembly import assemble_ppe_blocks
from conftest import csr_matvec, lattice, ppe_rows


def _split(indptr, columns, values, lo, hi):
    """The oracle: each global row's entries, in order, into the diagonal block (columns - lo) and the rest."""
    blocks = ([0], [], []), ([0], [], [])
    for i in range(indptr.size - 1):
        for c, v in zip(columns[indptr[i]:indptr[i + 1]], values[indptr[i]:indptr[i + 1]]):
            ptr, col, val = blocks[0] if lo <= c < hi else blocks[1]
            col.append(c - lo if lo <= c < hi else c)
            val.append(v)
        for ptr, col, _ in blocks:
            ptr.append(len(col))
    return [tuple(np.array(a) for a in block) for block in blocks]


@pytest.mark.parametrize("moment_floor,surface_depth", [(-1.0, 0.0), (0.4, 0.0), (0.4, 0.005)])
def test_rows_assembled_into_blocks_equal_the_split_of_the_global_rows(moment_floor, surface_depth):
    # `assemble_ppe_blocks` writes PETSc's two blocks directly; for a rank owning a middle range of rows
    # (off-diagonal columns on both sides) and the first range they must hold exactly the entries of the
    # same rows of the one-rank matrix (all rows, global columns, each row sorted) split entry by entry
    # (`_split`): a row depends only on its particle, not on which rank assembles it.
    # The scene has what changes a row: walls (whose pressure spreads over fluid columns), surface
    # particles (columns dropped, P = 0 rows; or their surface rows, surface_depth > 0) and the corrected Laplacian.
    rng = np.random.default_rng(5)
    dx, h = 0.01, 0.013
    x, z = lattice(20, dx, jitter=0.15, seed=5)
    n = x.size
    kind = np.where(z < 2.5 * dx, WALL, FLUID).astype(np.int8)
    surface = (kind == FLUID) & (z > 17.5 * dx)
    nl = build_neighbour_list(x, z, 2 * h)
    mass = np.full(n, 1000.0 * dx * dx)
    rho = 1000.0 * (1 + 0.01 * rng.standard_normal(n))
    weight_sum = np.where(kind == FLUID, 0.0, rng.uniform(0.5, 1.5, n))
    wall_constant = rng.standard_normal(n)
    source = rng.standard_normal(n)
    fluid = np.flatnonzero(kind == FLUID)
    row_of = np.full(n, -1, np.int64)
    row_of[fluid] = np.arange(fluid.size)
    known = surface if surface_depth == 0.0 else np.zeros(n, np.bool_)
    common = (nl.offsets, nl.indices, x, z, mass / rho, 1.0 / rho, kind, surface, known, row_of, weight_sum,
              wall_constant, source)
    indptr, columns, values, rhs = ppe_rows(*common, fluid, h, CUBIC_SPLINE, moment_floor=moment_floor,
                                            surface_depth=surface_depth)
    assert np.all(columns >= 0) and columns.dtype == np.int64
    assert all(np.all(np.diff(columns[indptr[i]:indptr[i + 1]]) > 0) for i in range(fluid.size))
    assert np.any(weight_sum > 0)  # walls are in it, and surface rows: P = 0 ones, or wider than a P = 0 row
    surface_rows = np.diff(indptr)[surface[fluid]]
    assert np.all(surface_rows == 1) if surface_depth == 0.0 else np.all(surface_rows > 1)
    for first, count in ((97, 120), (0, 150)):
        rows = slice(indptr[first], indptr[first + count])  # these rows of the one-rank matrix, as CSR
        expected = _split(indptr[first:first + count + 1] - indptr[first], columns[rows], values[rows], first,
                          first + count)
        *blocks, block_rhs, _, _ = assemble_ppe_blocks(*common, fluid[first:first + count], h, CUBIC_SPLINE,
                                                       moment_floor, surface_depth, 0.4, np.zeros(n), np.zeros(n),
                                                       first, np.zeros(0, np.int32))
        assert np.array_equal(block_rhs, rhs[first:first + count])
        for block, block_expected in zip(blocks, expected):
            assert block[0].dtype == np.int32 and block[1].dtype == np.int32
            for a, b in zip(block, block_expected):
                assert np.array_equal(a, b)
        assert blocks[1][1].size > 0  # columns of the other rank's rows


@pytest.mark.parametrize("scheme,solves", [("gui2015", 1), ("pisph", 2)])
def test_the_history_counts_every_ppe_solve_of_a_step(scheme, solves):
    # The paper's scheme solves one PPE a step; the divergence-free one two (the second moves the
    # particles back to rho0). A step's row holds all of them, and the rows add up to every
    # iteration the solver made; each solve takes at least one iteration on settling water.
    sim = pisph.Simulation(pisph.load_case("still_water", dx=0.02, scheme=scheme))
    for _ in range(3):
        sim.step()
    assert [row["ppe_solves"] for row in sim.history] == [solves] * 3
    assert sum(row["ppe_iterations"] for row in sim.history) == sim.projection.solve_iterations
    assert all(row["ppe_iterations"] >= solves for row in sim.history)
    assert sim.ppe_iterations == sim.history[-1]["ppe_iterations"]


def test_dam_break_iterations_stay_flat_through_the_impact():
    # The surge reaches the wall at T = 3 (t = 0.26 s). Rows change between P = 0 and PPE rows every step
    # there; a hierarchy built before the change held an identity where the matrix has a Laplacian row, and
    # the lagged set-up took 15-20 iterations a solve at 20 across, 57 at 40 (docs/validation.md). With a new
    # set-up at every such change: 7 a solve all through (measured 6.8-7.4). Bound 10: above what a fresh
    # hierarchy needs, below what the stale one took. Both solves of a step to the same tolerance (the density
    # correction's own, 1e-5 and at most 2 iterations, would hide a stale hierarchy in the mean).
    sim = pisph.Simulation(pisph.load_case("dam_break", t_end=0.35, **{"solver.correction_rtol": 1e-8,
                                                                       "solver.correction_max_it": 500}))
    sim.run()
    sim.close()
    late = [row for row in sim.history if row["time"] > 0.2]
    assert sum(r["ppe_iterations"] for r in late) / sum(r["ppe_solves"] for r in late) < 10


def _dam_break_density(solver: dict, courant: float):
    """(interior density error rms over the steps, volume change, GMRES iterations a step) of the dam break
    at 20 across to t = 0.4 s (past the wall impact at 0.26 s), with the solver overrides `solver`."""
    errors = []
    sim = pisph.Simulation(pisph.load_case("dam_break", t_end=0.4, courant=courant,
                                           **{f"solver.{key}": value for key, value in solver.items()}))
    while sim.time < sim.scene.t_end - 1e-12:
        sim.step()
        fields = sim.fields()
        interior = (fields["kind"] == FLUID) & ~fields["free_surface"].astype(bool)
        errors.append(np.sqrt(np.mean((fields["rho"][interior] / sim.scene.physics.rho0 - 1.0) ** 2)))
    volume = sim.diagnostics()["volume"] / sim.initial_diagnostics["volume"] - 1.0
    iterations = sum(row["ppe_iterations"] for row in sim.history) / len(sim.history)
    sim.close()
    return float(np.mean(errors)), volume, iterations


def test_a_loose_density_correction_keeps_the_density():
    # The density correction (the second solve of a divergence-free step) stops at correction_rtol = 1e-5 or after
    # correction_max_it = 2 iterations, far short of the PPE's accuracy: what it leaves of the density error, the
    # next step's correction takes. Past the impact the dam break is chaotic: two runs that differ only in the
    # correction differ by up to 8 % in their mean interior density error (20 across, to 0.4 s, the scheme's
    # against a correction solved to 1e-8, courant 0.18 / 0.19 / 0.2 / 0.21 / 0.22: +1.1 / -4.5 / +7.1 / +1.6 /
    # +7.8 %; docs/validation.md#the-pressure-solve), so the runs are compared over five Courant numbers, which keeps
    # the correction's effect and averages the scatter: 0.00754 against 0.00735 (+2.6 %), iterations 58 % of the
    # tight runs'. (Over the three of 0.18, 0.2 and 0.22 alone: +5.4 %; with the source at r* instead of the PPE's
    # positions, -2.5 %.) Without the correction the run blows up at t = 0.35 s.
    # Bounds: the density error within 5 % of the tight runs' (the scatter of one pair, which the mean of five
    # divides by about 2), the volume within 0.2 % of it (single pairs differ by 0.02-0.24 %), and at most 90 %
    # of its iterations (the saving is real). Why not looser: docs/validation.md#the-pressure-solve.
    courants = (0.18, 0.19, 0.2, 0.21, 0.22)
    loose, tight = ([_dam_break_density(solver, courant) for courant in courants]
                    for solver in ({}, {"correction_rtol": 1e-8, "correction_max_it": 500}))
    loose, tight = np.mean(loose, axis=0), np.mean(tight, axis=0)
    assert loose[0] == pytest.approx(tight[0], rel=0.05)
    assert abs(loose[1] - tight[1]) < 2e-3
    assert loose[2] < 0.90 * tight[2]


def _laplacian(n: int, fixed: np.ndarray):
    """A 1-D Poisson matrix of n rows, Dirichlet (identity) rows where `fixed`, as the solver's diagonal
    block (every row sorted, PETSc's index type)."""
    from pisph.pressure_solve import INDEX_SAMPLE
    indptr, columns, values = [0], [], []
    for i in range(n):
        if fixed[i]:
            columns.append(i), values.append(1.0)
        else:
            for j, v in ((i - 1, -1.0), (i, 2.0), (i + 1, -1.0)):
                if 0 <= j < n:
                    columns.append(j), values.append(v)
        indptr.append(len(columns))
    dtype = INDEX_SAMPLE.dtype
    return np.array(indptr, dtype), np.array(columns, dtype), np.array(values)


def test_the_amg_hierarchy_is_rebuilt_for_the_reasons_it_gives():
    # One rank, a 1-D Laplacian: the first solve builds the hierarchy ("start"); the same matrix again
    # reuses it; a follower solve never builds; a few Dirichlet rows changed (ROW_CHANGES or fewer) keep it,
    # more rebuild it ("dirichlet_rows"); renumbered unknowns and a new number of unknowns rebuild it.
    from pisph.pressure_solve import PressureSolver
    solver = PressureSolver(rtol=1e-10, max_it=200, reuse_setup=1000)
    n = 200
    fixed = np.zeros(n, bool)
    fixed[[0, -1]] = True

    def solve(fixed, follow=False, size=n):
        diagonal = _laplacian(size, fixed)
        solver.solve(diagonal, None, np.ones(size), np.zeros(size), fixed=fixed, follow=follow)
        return dict(solver.setups)

    assert solve(fixed) == {"start": 1}
    assert solve(fixed) == {"start": 1}
    assert solve(fixed, follow=True) == {"start": 1}
    few = fixed.copy()
    few[1:1 + PressureSolver.ROW_CHANGES] = True
    assert solve(few) == {"start": 1}
    many = fixed.copy()
    many[1:2 + PressureSolver.ROW_CHANGES] = True
    assert solve(many) == {"start": 1, "dirichlet_rows": 1}
    solver.invalidate()
    assert solve(many) == {"start": 1, "dirichlet_rows": 1, "renumbered": 1}
    smaller = many[:-10].copy()
    smaller[-1] = True
    assert solve(smaller, size=n - 10)["unknowns"] == 1
    solver.destroy()


def _one_dimensional_problem(n: int = 200):
    """(solver, n, fixed, rhs, exact): a solver to 1e-10, and the 1-D Poisson problem with P = 0 at both ends and
    the source 1 (`_laplacian`), whose solution is P_i = i (n - 1 - i) / 2."""
    from pisph.pressure_solve import PressureSolver
    fixed = np.zeros(n, bool)
    fixed[[0, -1]] = True
    exact = np.arange(n) * (n - 1 - np.arange(n)) / 2.0
    return (PressureSolver(rtol=1e-10, max_it=200, reuse_setup=1000), n, fixed, np.where(fixed, 0.0, 1.0), exact)


def test_a_second_right_hand_side_is_solved_with_the_same_matrix_and_hierarchy():
    # The density correction solves the step's PPE matrix again (`PressureSolver.solve_again`): the answer must be
    # that matrix's solution for the new right-hand side, found without a new AMG set-up. A 1-D Laplacian with
    # P = 0 at both ends and the source 1: P_i = i (n - 1 - i) / 2 exactly; solved to 1e-10 (GMRES + AMG on 200
    # rows converges to that, far below the bound 1e-6 of the largest value, 9900).
    solver, n, fixed, rhs, exact = _one_dimensional_problem()
    first, _ = solver.solve(_laplacian(n, fixed), None, 2.0 * rhs, np.zeros(n), fixed=fixed)
    again, stats = solver.solve_again(rhs, np.zeros(n))
    assert np.abs(again - exact).max() < 1e-6 * exact.max()
    assert np.abs(first - 2.0 * exact).max() < 2e-6 * exact.max()  # the first solve was not overwritten
    assert solver.setups == {"start": 1} and stats.iterations > 0
    solver.destroy()


def test_a_partial_solve_stops_at_its_iterations_and_leaves_the_next_solve_whole():
    # The density correction may stop after a few GMRES iterations (`Scheme.correction_max_it`): the iteration
    # limit then ends the solve, it is not a failure, and the limit does not carry over to the next solve. The 1-D
    # problem of the test above (exact solution known; GMRES + AMG takes 7 iterations to 1e-10): after 1 and 2
    # iterations the largest error is 0.098 and 6.5e-5 of the largest value (measured), so bounds of 0.3 and 1e-3
    # tell a partial solve from a whole one (1.8e-14) and from no solve at all (error 1), and each iteration must
    # gain (the bound of 1 iteration over that of 2).
    solver, n, fixed, rhs, exact = _one_dimensional_problem()
    solver.solve(_laplacian(n, fixed), None, rhs, np.zeros(n), fixed=fixed)
    errors = []
    for iterations in (1, 2):
        partial, stats = solver.solve_again(rhs, np.zeros(n), iterations=iterations)
        assert stats.iterations == iterations
        errors.append(np.abs(partial - exact).max() / exact.max())
    assert 1e-6 < errors[1] < 1e-3 < errors[0] < 0.3
    whole, stats = solver.solve_again(rhs, np.zeros(n))
    assert stats.iterations > 2 and np.abs(whole - exact).max() < 1e-6 * exact.max()
    solver.destroy()


@pytest.mark.parametrize("jitter,given", [(0.0, False), (0.1, True)])
def test_a_surface_row_puts_a_linear_pressure_to_zero_half_a_spacing_out(jitter, given):
    # The surface row is P_a + d n_a . G_a(P) = 0 times c_a / (d h), G_a the corrected gradient: exact for a linear
    # pressure P = P0 + g . r wherever L_a is the plain inverse (gradient_floor 0.1, below the top rows' moment
    # eigenvalues here), so row a applied to it must give c_a / (d h) (P_a + d n_a . g) to round-off (1e-9 of
    # the terms). n_a is the given outward direction, or (none given) the kernel's, which on a lattice's top row
    # away from its ends is e_z.
    dx, h = 0.01, 0.013
    depth = 0.5 * dx
    x, z = lattice(16, dx, jitter=jitter, seed=3)
    n = x.size
    kind = np.full(n, FLUID, np.int8)
    surface = z > 13.5 * dx
    nl = build_neighbour_list(x, z, 2 * h)
    mass = np.full(n, 1000.0 * dx * dx)
    rho = np.full(n, 1000.0)
    unknown = np.arange(n)
    rng = np.random.default_rng(7)
    angle = rng.uniform(0.0, 2.0 * np.pi, n)
    outward = (np.cos(angle), np.sin(angle)) if given else (np.zeros(n), np.zeros(n))
    indptr, cols, vals, rhs = ppe_rows(nl.offsets, nl.indices, x, z, mass / rho, 1.0 / rho, kind, surface,
                                       np.zeros(n, np.bool_), unknown, np.zeros(n), np.zeros(n), np.zeros(n),
                                       unknown, h, CUBIC_SPLINE, moment_floor=0.1, surface_depth=depth,
                                       gradient_floor=0.1, outward=outward)
    gx, gz = 300.0, -9810.0
    pressure = 50.0 + gx * x + gz * z
    rows = csr_matvec(indptr, cols, vals, pressure)
    nx, nz = outward if given else (np.zeros(n), np.ones(n))
    expected = (1.0 / rho) / (depth * h) * (pressure + depth * (nx * gx + nz * gz))
    check = surface & ((x > 3 * dx) & (x < 13 * dx) & (z > 14.5 * dx) if not given else True)
    assert check.sum() >= 10 and np.all(rhs[surface] == 0.0)
    scale = (1.0 / rho) / (depth * h) * np.abs(pressure)
    assert np.allclose(rows[check], expected[check], rtol=0.0, atol=1e-9 * scale.max())
