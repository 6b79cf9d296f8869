"""The distributed pressure solve: PETSc AIJ matrix, KSP GMRES + hypre BoomerAMG.

The only module that builds PETSc objects. Each rank hands over the rows of
its owned unknowns, split into PETSc's diagonal and off-diagonal blocks
(`ppe_assembly.assemble_ppe_blocks`); the matrix lives on
`comm` (an mpi4py communicator, the decomposition's; PETSc.COMM_WORLD by default), so the same
call serves one rank and many. Options are read from the PETSc options database after our defaults
are put there, so a command-line option (`-ksp_monitor`, `-ksp_rtol`,
`-pc_hypre_boomeramg_strong_threshold ...`) overrides them.
"""
from __future__ import annotations

from dataclasses import dataclass
from time import perf_counter

import numpy as np
from mpi4py import MPI
from petsc4py import PETSc

from .errors import SimulationError

# PETSc's index dtype, for the numba kernels that write PETSc's arrays (numba takes dtypes from arrays).
INDEX_SAMPLE = np.zeros(0, PETSc.IntType)

# Every BoomerAMG option we rely on, set explicitly (hypre defaults change between versions).
# HMIS coarsening + ext+i interpolation with P_max 4 is hypre's recommended set for 2-D/3-D
# Poisson-like problems in parallel; strong threshold 0.25 suits 2-D. The ext+i interpolation is built in
# hypre's matrix-matrix form ("ext+i-mm"): a cheaper set-up than the row-by-row form for a few more GMRES
# iterations (bench/amg_options.py; docs/validation.md#the-pressure-solve-pisphpressure_solvepy).
HYPRE_DEFAULTS = {
    "pc_hypre_type": "boomeramg",
    "pc_hypre_boomeramg_cycle_type": "V",
    "pc_hypre_boomeramg_max_levels": "25",
    "pc_hypre_boomeramg_max_iter": "1",
    "pc_hypre_boomeramg_tol": "0.0",
    "pc_hypre_boomeramg_coarsen_type": "HMIS",
    "pc_hypre_boomeramg_interp_type": "ext+i-mm",
    "pc_hypre_boomeramg_P_max": "4",
    # Interpolation weights below 0.3 of a row's largest dropped (after P_max): the set-up about a fifth cheaper,
    # the same GMRES iterations in the breakwater, the dam break and the flume (docs/validation.md).
    "pc_hypre_boomeramg_truncfactor": "0.3",
    "pc_hypre_boomeramg_agg_nl": "0",
    "pc_hypre_boomeramg_strong_threshold": "0.25",
    "pc_hypre_boomeramg_max_row_sum": "0.9",
    "pc_hypre_boomeramg_grid_sweeps_all": "1",
    # One forward Gauss-Seidel sweep down, one backward sweep up, in natural order (no C/F
    # split: with it, every half-sweep passes over all rows twice; docs/validation.md).
    "pc_hypre_boomeramg_no_CF": "true",
    "pc_hypre_boomeramg_relax_type_down": "SOR/Jacobi",
    "pc_hypre_boomeramg_relax_type_up": "backward-SOR/Jacobi",
    "pc_hypre_boomeramg_relax_type_coarse": "Gaussian-elimination",
    "pc_hypre_boomeramg_relax_weight_all": "1.0",
    "pc_hypre_boomeramg_measure_type": "local",
    # Coarsening stops at <= 100 rows, solved by Gaussian elimination (on every rank): the levels
    # below (12 and 3 rows at 40 K) cost only messages on many ranks (docs/validation.md).
    "pc_hypre_boomeramg_max_coarse_size": "100",
}


SMOOTHER_OPTIONS = ("pc_hypre_boomeramg_no_CF", "pc_hypre_boomeramg_relax_type_all",
                    "pc_hypre_boomeramg_relax_type_down", "pc_hypre_boomeramg_relax_type_up")


def solver_options(rtol: float, max_it: int) -> dict[str, str]:
    """The PETSc options of pisph's PPE solve (KSP, its tolerances, BoomerAMG); `PressureSolver` explains them."""
    return {"ksp_type": "fgmres", "ksp_gmres_restart": "50", "ksp_rtol": repr(rtol), "ksp_atol": "1e-50",
            "ksp_max_it": str(max_it), "pc_type": "hypre", "mat_no_inode": "true", **HYPRE_DEFAULTS}


# Options this module put in the PETSc database (not the user's): a later solver may replace them.
_OWN_OPTIONS: set[str] = set()


class _NotConverged(Exception):
    """KSP stopped without converging (its reason < 0)."""


@dataclass
class SolveStats:
    iterations: int
    residual_norm: float
    setup_seconds: float
    solve_seconds: float
    matrix_seconds: float = 0.0  # building the PETSc matrix from the rows


class PressureSolver:
    """GMRES + BoomerAMG for one PPE per step; owns its PETSc handles."""

    # A hierarchy stays while at most this many rows, over all ranks, changed between a Dirichlet row and a PPE
    # row since it was built: each is a rank-one change of the operator, worth at most about one more GMRES
    # iteration, and a set-up costs about 17 (docs/validation.md#breakwater).
    ROW_CHANGES = 4
    # What a set-up costs in GMRES iterations (17 at dx = 0.01 m, 18 at 0.0065 m in the breakwater): a hierarchy is
    # rebuilt once the solves since its set-up took that many iterations more than the first solves after it (a
    # partial solve, `solve_again(iterations=...)`, takes its fixed count and adds nothing).
    SETUP_ITERATIONS = 17

    def __init__(self, rtol: float, max_it: int, reuse_setup: int, comm=None) -> None:
        self.comm = PETSc.Comm(comm) if comm is not None else PETSc.COMM_WORLD
        opts = PETSc.Options()
        # Flexible GMRES, preconditioned on the right: it tests the true residual (a lagged AMG
        # hierarchy made left-preconditioned GMRES look converged on a diverging dam break), and
        # it tolerates a preconditioner that is not exactly the same operator at every application
        # (plain right-preconditioned GMRES stopped on "recursion residual far from computed").
        # mat_no_inode: PETSc looks for runs of rows with equal columns (I-nodes) at every assembly; SPH rows
        # have none ("not using I-node routines"), and the search costs milliseconds (docs/validation.md).
        defaults = solver_options(rtol, max_it)
        # The smoother options act together: PETSc applies relax_type_all before down/up, so a user's
        # relax_type_all (or any one of the group) leaves the whole group to the user.
        user_smoother = any(opts.hasName(key) and key not in _OWN_OPTIONS for key in SMOOTHER_OPTIONS)
        for key, value in defaults.items():
            if key in SMOOTHER_OPTIONS and user_smoother:
                continue
            if key in _OWN_OPTIONS or not opts.hasName(key):  # never override the command line
                opts.setValue(key, value)
                _OWN_OPTIONS.add(key)
        self.ksp = self._make_ksp()
        self.matrix = None
        self._arrays = None  # the arrays behind self.matrix (PETSc uses them in place)
        self._vectors = None  # (b, x) of the matrix's layout, kept while the number of rows stays (`_run`)
        self.rtol, _, _, self.max_it = self.ksp.getTolerances()  # the scene's, or the command line's
        self._rtol, self._max_it = self.rtol, self.max_it  # the present solve's
        self._partial = False  # the present solve may end at _max_it iterations (`solve_again`)
        # The AMG hierarchy of one step preconditions the next ones well (particles move little): it is rebuilt
        # every `reuse_setup` solves (`solver.amg_reuse`), when the unknowns change or are renumbered, when more
        # than ROW_CHANGES rows changed between a Dirichlet row (P = 0) and a PPE row since the last rebuild (the
        # old hierarchy then holds an identity where the matrix has a Laplacian, or the reverse: a stale hierarchy
        # took 60 iterations where a fresh one takes 7 in the dam break; docs/validation.md), when the iterations
        # lost to its age reach SETUP_ITERATIONS, or when a solve fails.
        self.reuse_setup = max(int(reuse_setup), 1)
        self._since_setup = 0
        self._base = [None, None]  # iterations of each kind of solve (first, follower) right after the set-up
        self._excess = 0  # iterations beyond those since the set-up
        self._setup_fixed: np.ndarray | None = None  # the Dirichlet rows at the last rebuild
        self._fixed: np.ndarray | None = None  # those of the current solve
        # a reason the hierarchy is stale whatever the rows: "start", "renumbered", "follower"
        self._stale: str | None = "start"
        self.setups: dict[str, int] = {}  # AMG set-ups by reason (`_rebuild_reason`; "retry": after a failure)

    def solve(self, diagonal: tuple, off: tuple, rhs: np.ndarray, guess: np.ndarray,
              fixed: np.ndarray | None = None, follow: bool = False,
              rtol: float | None = None) -> tuple[np.ndarray, SolveStats]:
        """Solve A p = rhs for this rank's rows, given as PETSc's two blocks: the diagonal block (columns
        local to this rank's rows) and the off-diagonal block (global columns), each (indptr, columns,
        values) with indices of PETSc.IntType and every row sorted (`ppe_assembly.assemble_ppe_blocks`);
        `guess` is the previous pressure; `fixed` marks the Dirichlet rows (P = 0); `follow`: a solve that
        follows the last one with a matrix close to it (the density correction of the same step), which takes
        the last one's AMG hierarchy (its iterations count towards that hierarchy's age, `SETUP_ITERATIONS`);
        `rtol`: this solve's relative tolerance, if not the solver's.
        PETSc takes the arrays as they are (MatCreateMPIAIJWithSplitArrays; on one rank
        MatCreateSeqAIJWithArrays, the diagonal block alone) and uses them in place, renumbering the off-diagonal columns: they are kept with the
        matrix and must never be reused. (Inserting the rows one by one, or splitting global rows afterwards, cost
        far more: docs/validation.md#the-pressure-solve-pisphpressure_solvepy.)"""
        n_local = rhs.shape[0]
        # every rank takes the same decisions below (PETSc's reset and hypre's set-up are collective)
        resized = self._any(self.matrix is None or self.matrix.getLocalSize()[0] != n_local)
        if self.matrix is not None:
            if resized:
                self.ksp.reset()  # the number of unknowns changed: drop the old preconditioner
            self.matrix.destroy()
        t0 = perf_counter()
        self._arrays = (diagonal, off)
        self.matrix = PETSc.Mat().createAIJWithArrays(size=((n_local, None), (n_local, None)), comm=self.comm,
                                                      csr=diagonal if self.comm.getSize() == 1 else self._arrays)
        matrix_seconds = perf_counter() - t0
        return self._run(rhs, guess, fixed, follow, rtol, resized, matrix_seconds)

    def solve_again(self, rhs: np.ndarray, guess: np.ndarray, rtol: float | None = None,
                    iterations: int | None = None) -> tuple[np.ndarray, SolveStats]:
        """Solve the last solve's matrix again for another right-hand side (the density correction of the same step,
        `projection.correct_density`): a follower of that solve (`solve`), with its AMG hierarchy; `rtol` as there;
        `iterations`: GMRES stops after that many iterations, converged or not (a partial solve, not a failure)."""
        if self.matrix is None:
            raise RuntimeError("solve_again before any solve")
        return self._run(rhs, guess, self._fixed, True, rtol, False, 0.0, iterations)

    def _run(self, rhs, guess, fixed, follow, rtol, resized, matrix_seconds,
             iterations=None) -> tuple[np.ndarray, SolveStats]:
        """KSP on self.matrix for `rhs` from `guess`, with the rebuild decision and the retry of `solve`."""
        # The right-hand side and solution vectors are kept from solve to solve while the rows' layout stays:
        # creating a parallel vector is a collective call, a point where one rank waits for the other.
        if resized or self._vectors is None:
            self._destroy_vectors()
            self._vectors = (self.matrix.createVecLeft(), self.matrix.createVecRight())
        b, x = self._vectors
        b.array[:] = rhs
        x.array[:] = guess
        self._fixed = fixed
        self._rtol = self.rtol if rtol is None else rtol
        self._max_it = self.max_it if iterations is None else iterations
        self._partial = iterations is not None
        reason = self._rebuild_reason(resized, follow, fixed)
        rebuild = reason is not None
        if rebuild:
            self.setups[reason] = self.setups.get(reason, 0) + 1
        try:
            setup, solve = self._solve(b, x, rebuild, follow)
        except (PETSc.Error, _NotConverged):
            if rebuild:
                raise self._failure() from None
            # A lagged preconditioner may be too stale: once more with a fresh one, and a fresh KSP
            # (PETSc leaves a KSP whose solve raised unusable).
            x.array[:] = guess
            self.setups["retry"] = self.setups.get("retry", 0) + 1
            self.ksp.destroy()
            self.ksp = self._make_ksp()
            try:
                setup, solve = self._solve(b, x, True, follow)
            except (PETSc.Error, _NotConverged):
                raise self._failure() from None
        result = x.array.copy()
        stats = SolveStats(self.ksp.getIterationNumber(), self.ksp.getResidualNorm(), setup, solve, matrix_seconds)
        kind = int(follow)
        if self._base[kind] is None:
            self._base[kind] = stats.iterations
        self._excess += max(stats.iterations - self._base[kind], 0)
        return result, stats

    def _destroy_vectors(self) -> None:
        if self._vectors is not None:
            for vector in self._vectors:
                vector.destroy()
            self._vectors = None

    def _rebuild_reason(self, resized: bool, follow: bool, fixed: np.ndarray | None) -> str | None:
        """Why this solve builds a new AMG hierarchy (None: it reuses the last one); see `__init__`. The same
        on every rank: each input is global (`resized`, `_stale`, the iteration counts) or reduced here."""
        if follow:
            return "unknowns" if resized else None
        if self._stale is not None:
            return self._stale
        if resized:
            return "unknowns"
        if self._since_setup >= self.reuse_setup:
            return "interval"
        if self._rows_changed(fixed):
            return "dirichlet_rows"
        if self._excess >= self.SETUP_ITERATIONS:
            return "iterations"
        return None

    def _rows_changed(self, fixed: np.ndarray | None) -> bool:
        """Whether more than `ROW_CHANGES` rows, over all ranks, differ between a Dirichlet row and a PPE row
        from those at the last rebuild (collective)."""
        if fixed is None:
            return False
        if self._setup_fixed is None or self._setup_fixed.shape != fixed.shape:
            mine = self.ROW_CHANGES + 1
        else:
            mine = int(np.count_nonzero(self._setup_fixed != fixed))
        changed = self.comm.tompi4py().allreduce(mine) if self.comm.getSize() > 1 else mine
        return changed > self.ROW_CHANGES

    def _any(self, flag: bool) -> bool:
        """Whether `flag` holds on any rank (collective)."""
        return bool(self.comm.tompi4py().allreduce(int(flag), op=MPI.MAX)) if self.comm.getSize() > 1 else flag

    def _make_ksp(self):
        ksp = PETSc.KSP().create(comm=self.comm)
        ksp.setFromOptions()
        ksp.setInitialGuessNonzero(True)
        # Not KSPSetErrorIfNotConverged: an error raised out of KSPSolve leaves PETSc 3.18's static solve-nesting
        # counter one up, and from then on it lets "diverged: iteration limit" pass in every later solve of the
        # process (a second Simulation after a failed one ran on unconverged). The reason is checked in _solve.
        return ksp

    def reset(self) -> None:
        """A fresh KSP, and a new preconditioner at the next solve: what a restarted run starts with."""
        self.ksp.destroy()
        self.ksp = self._make_ksp()
        self._setup_fixed = None
        self.invalidate("start")

    def invalidate(self, reason: str = "renumbered") -> None:
        """The unknowns were renumbered (or the run starts again): the next solve builds a new preconditioner."""
        self._stale = reason

    def _solve(self, b, x, rebuild: bool, follow: bool = False) -> tuple[float, float]:
        self.ksp.getPC().setReusePreconditioner(not rebuild)
        self.ksp.setTolerances(rtol=self._rtol, max_it=self._max_it)
        t0 = perf_counter()
        self.ksp.setOperators(self.matrix)
        self.ksp.setUp()
        t1 = perf_counter()
        self.ksp.solve(b, x)
        t2 = perf_counter()
        reason = self.ksp.getConvergedReason()
        if reason < 0 and not (self._partial and reason == PETSc.KSP.ConvergedReason.DIVERGED_MAX_IT):
            raise _NotConverged()
        if rebuild and not follow:
            self._since_setup = 0
            self._base = [None, None]
            self._excess = 0
            self._setup_fixed = None if self._fixed is None else self._fixed.copy()
            self._stale = None
        if rebuild and follow:
            self._stale = "follower"  # the hierarchy is the follower's: the next solve makes its own
        if not follow:
            self._since_setup += 1
        return t1 - t0, t2 - t1

    def _failure(self) -> SimulationError:
        return SimulationError(
            f"pressure Poisson solve did not converge (KSP reason {self.ksp.getConvergedReason()}, "
            f"{self.ksp.getIterationNumber()} iterations, residual {self.ksp.getResidualNorm():.3e}, "
            f"rtol {self._rtol:g})")

    def destroy(self) -> None:
        if self.matrix is not None:
            self.matrix.destroy()
            self.matrix = None
        self._destroy_vectors()
        self.ksp.destroy()
