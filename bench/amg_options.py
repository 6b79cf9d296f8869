"""BoomerAMG options on a real PPE matrix: set-up time, solve time and GMRES iterations of each variant.

    .venv/bin/python bench/amg_options.py [--case breakwater] [--dx 0.005] [--t 2.3] [--repeats 9]
                                          [--variants base,ext+i,...] [--json bench/amg_options.json]
    mpirun -n 2 .venv/bin/python bench/amg_options.py ...      (the matrix on the run's own slabs)

The case runs to --t; the last PPE solve's matrix, right-hand side and initial guess are kept, and every
variant (`VARIANTS`: pisph's options, `pressure_solve.solver_options`, with one change) builds a fresh
KSP + BoomerAMG on that matrix and solves to the scheme's tolerance, in interleaved rounds; each keeps its
fastest round (the iterations do not depend on the machine). A benchmark: it never fails on a time.
"""
from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from petsc4py import PETSc  # noqa: E402

import pisph  # noqa: E402
from pisph import pressure_solve  # noqa: E402

B = "pc_hypre_boomeramg_"
VARIANTS = {
    "base": {},
    "ext+i": {B + "interp_type": "ext+i"},  # the same interpolation row by row (the default before 2026-12-20)
    "ext-mm": {B + "interp_type": "ext-mm"},
    "FF1": {B + "interp_type": "FF1"},
    "classical": {B + "interp_type": "classical"},
    "P_max 2": {B + "P_max": "2"},
    "agg_nl 1": {B + "agg_nl": "1"},
    "strong 0.5": {B + "strong_threshold": "0.5"},
    "coarse 500": {B + "max_coarse_size": "500"},
    "coarse 2000": {B + "max_coarse_size": "2000"},
    "gmres right": {"ksp_type": "gmres", "ksp_pc_side": "right"},
    "l1-GS": {B + "relax_type_down": "l1-Gauss-Seidel", B + "relax_type_up": "backward-l1-Gauss-Seidel"},
    "trunc 0.5": {B + "truncfactor": "0.5"},
}


def capture(case: str, dx: float, t: float):
    """(matrix, rhs, guess, rtol) of the last PPE solve (not a density correction) of `case` run to `t`."""
    kept = {}
    original = pressure_solve.PressureSolver.solve

    def solve(self, diagonal, off, rhs, guess, fixed=None, follow=False, rtol=None):
        result = original(self, diagonal, off, rhs, guess, fixed=fixed, follow=follow, rtol=rtol)
        if not follow:
            if "matrix" in kept:
                kept["matrix"].destroy()
            kept.update(matrix=self.matrix.duplicate(copy=True), rhs=rhs.copy(), guess=guess.copy(), rtol=self.rtol)
        return result

    pressure_solve.PressureSolver.solve = solve
    try:
        sim = pisph.Simulation(pisph.load_case(case, dx=dx, t_end=t))
        sim.run()
    finally:
        pressure_solve.PressureSolver.solve = original
    sim.projection.destroy()
    return kept["matrix"], kept["rhs"], kept["guess"], kept["rtol"]


def time_variant(options: dict, matrix, rhs, guess, rtol: float) -> tuple[float, float, int]:
    db = PETSc.Options()
    settings = {**pressure_solve.solver_options(rtol, 500), **options}
    for key, value in settings.items():
        db.setValue(key, value)
    ksp = PETSc.KSP().create(comm=matrix.getComm())
    ksp.setFromOptions()
    ksp.setInitialGuessNonzero(True)
    ksp.setOperators(matrix)
    b = matrix.createVecLeft()
    b.array[:] = rhs
    x = matrix.createVecRight()
    x.array[:] = guess
    comm = matrix.getComm().tompi4py()
    comm.Barrier()
    t0 = time.perf_counter()
    ksp.setUp()
    comm.Barrier()
    t1 = time.perf_counter()
    ksp.solve(b, x)
    comm.Barrier()
    t2 = time.perf_counter()
    iterations = ksp.getIterationNumber()
    for key in settings:
        db.delValue(key)
    ksp.destroy()
    b.destroy()
    x.destroy()
    return t1 - t0, t2 - t1, iterations


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", default="breakwater")
    parser.add_argument("--dx", type=float, default=0.005)
    parser.add_argument("--t", type=float, default=2.3)
    parser.add_argument("--repeats", type=int, default=9)
    parser.add_argument("--variants", default=",".join(VARIANTS))
    parser.add_argument("--json", default=str(HERE / "amg_options.json"))
    args = parser.parse_args()
    names = args.variants.split(",")
    unknown = [name for name in names if name not in VARIANTS]
    if unknown:
        raise SystemExit(f"--variants: unknown {', '.join(unknown)}; known: {', '.join(VARIANTS)}")

    matrix, rhs, guess, rtol = capture(args.case, args.dx, args.t)
    best = {name: [float("inf"), float("inf"), 0] for name in names}
    for _ in range(args.repeats):
        for name in names:
            setup, solve, iterations = time_variant(VARIANTS[name], matrix, rhs, guess, rtol)
            best[name] = [min(best[name][0], setup), min(best[name][1], solve), iterations]
    rows, nonzeros = matrix.getSize()[0], matrix.getInfo()["nz_used"]
    if PETSc.COMM_WORLD.getRank() != 0:
        return
    print(f"{args.case}, dx = {args.dx} m, the PPE at t = {args.t} s: {rows} rows, {nonzeros:.0f} entries, "
          f"{PETSc.COMM_WORLD.getSize()} rank(s), best of {args.repeats}")
    print(f"{'variant':<12} {'set-up ms':>10} {'solve ms':>9} {'iterations':>11}")
    for name in names:
        setup, solve, iterations = best[name]
        print(f"{name:<12} {1e3 * setup:>10.2f} {1e3 * solve:>9.2f} {iterations:>11d}")
    result = {"machine": f"{platform.node()} ({platform.machine()})",
              "date_utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime()), "case": args.case, "dx": args.dx,
              "t": args.t, "ranks": PETSc.COMM_WORLD.getSize(), "rows": rows, "entries": nonzeros,
              "repeats": args.repeats, "rtol": rtol,
              "variants": {name: {"options": VARIANTS[name], "setup_ms": round(1e3 * best[name][0], 3),
                                  "solve_ms": round(1e3 * best[name][1], 3), "iterations": best[name][2]}
                           for name in names}}
    Path(args.json).write_text(json.dumps(result, indent=1) + "\n")


if __name__ == "__main__":
    main()
