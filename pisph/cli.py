"""Command line: `python -m pisph list | case NAME [key=value ...] | run SCENE.toml [key=value ...] | plot DIR
| stability NAME [key=value ...] | compare DIR DATA_DIR
| study NAME`.

`--out DIR` picks the output folder (default out/<scene name>). Options that
start with a single dash (`-ksp_monitor`, `-log_view`, `-ksp_rtol 1e-6`) go to
PETSc. Errors in the scene or the run end every rank with one line.
"""
from __future__ import annotations

import argparse
import logging
import sys
import tomllib
from pathlib import Path

from .errors import SceneError, SimulationError

log = logging.getLogger("pisph")


def _split_argv(argv: list[str]) -> tuple[list[str], list[str]]:
    """(our arguments, PETSc options): a single-dash word and the plain words after it are PETSc's."""
    ours, petsc = [], []
    in_petsc = False
    for word in argv:
        if word.startswith("-") and not word.startswith("--") and not _is_number(word):
            in_petsc = True
            petsc.append(word)
        elif in_petsc and "=" not in word and not word.startswith("--"):
            petsc.append(word)
        else:
            in_petsc = False
            ours.append(word)
    return ours, petsc


def _is_number(word: str) -> bool:
    try:
        float(word)
        return True
    except ValueError:
        return False


def parse_overrides(words: list[str]) -> dict[str, object]:
    """`key=value` words to a dict; values are read as TOML (numbers, booleans, strings, arrays)."""
    overrides = {}
    for word in words:
        if "=" not in word:
            raise SceneError(f"override {word!r}: expected key=value")
        key, text = word.split("=", 1)
        try:
            value = tomllib.loads(f"v = {text}")["v"]
        except tomllib.TOMLDecodeError:
            value = text
        overrides[key.strip()] = value
    return overrides


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="python -m pisph", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    sub.add_parser("list", help="list the registered cases")
    case = sub.add_parser("case", help="run a registered case")
    case.add_argument("name")
    case.add_argument("overrides", nargs="*", help="key=value scene overrides, e.g. t_end=0.5 dx=0.01")
    case.add_argument("--out", help="output folder (default out/<name>)")
    case.add_argument("--overwrite", action="store_true", help="replace an earlier run in the output folder")
    case.add_argument("--quiet", action="store_true", help="no progress bar or progress lines")
    case.add_argument("--restart", type=Path, metavar="DIR", help="continue the run in DIR from its checkpoint")
    run = sub.add_parser("run", help="run a scene file")
    run.add_argument("scene", type=Path)
    run.add_argument("overrides", nargs="*")
    run.add_argument("--out")
    run.add_argument("--overwrite", action="store_true", help="replace an earlier run in the output folder")
    run.add_argument("--quiet", action="store_true", help="no progress bar or progress lines")
    run.add_argument("--restart", type=Path, metavar="DIR", help="continue the run in DIR from its checkpoint")
    plot = sub.add_parser("plot", help="plot the instruments of a finished run")
    plot.add_argument("directory", type=Path)
    compare = sub.add_parser("compare", help="a finished run's free surface against laboratory profiles")
    compare.add_argument("directory", type=Path)
    compare.add_argument("data", type=Path, help="folder of laboratory eta(x) files (..._t<time>s.csv)")
    study = sub.add_parser("study", help="a named set of runs with its plots and tables (studies.py)")
    study.add_argument("name")
    study.add_argument("--out", help="output folder (default out/study_<name>)")
    study.add_argument("--report", action="store_true",
                       help="write the report from the runs that are done, run nothing")
    study.add_argument("--runs", metavar="PATTERNS",
                       help="only the runs whose label matches one of these comma-separated patterns")
    stability = sub.add_parser("stability", help="does still water stay still under a case's numerics? (one rank)")
    stability.add_argument("name")
    stability.add_argument("overrides", nargs="*")
    return parser


class UsageError(Exception):
    """A command line argparse cannot read."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, not argparse's usage block and exit
        raise UsageError(message)


_handler: logging.Handler | None = None  # the one handler main() installs (called again, it replaces it)


def _configure_logging(rank: int, size: int) -> None:
    global _handler
    root = logging.getLogger()
    if _handler is not None:
        root.removeHandler(_handler)
    _handler = logging.StreamHandler(sys.stderr)
    _handler.setFormatter(logging.Formatter(f"%(asctime)s [rank {rank}/{size}] %(levelname)s %(name)s: %(message)s",
                                            "%H:%M:%S"))
    root.addHandler(_handler)
    root.setLevel(logging.INFO if rank == 0 else logging.WARNING)


def _plot(directory: Path) -> None:
    """Plots of the instruments beside the output; a missing matplotlib or a bad file is a warning."""
    try:
        from .plots import plot_run
        for path in plot_run(directory):
            log.info("wrote %s", path)
    except Exception as exc:  # noqa: BLE001 - plots must not turn a finished run into a failure
        log.warning("no plots for %s: %s", directory, exc)


def _compare(directory: Path, data: Path) -> None:
    from .surface_profiles import compare_run
    for row in compare_run(directory, data):
        print(f"t = {row['time']:5.2f} s: RMS {row['rms_m'] * 1000:6.1f} mm, max {row['max_abs_m'] * 1000:6.1f} mm "
              f"over {row['points']} points")
    print(f"wrote {directory / 'surface_comparison.csv'} and {directory / 'surface_comparison.png'}")


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    ours, petsc_options = _split_argv(argv)
    try:
        args = _parser().parse_args(ours)
    except UsageError as exc:
        print(f"pisph: {exc} (python -m pisph -h for help)", file=sys.stderr)
        return 2
    import petsc4py
    petsc4py.init([sys.argv[0], *petsc_options])
    from mpi4py import MPI
    rank, size = MPI.COMM_WORLD.Get_rank(), MPI.COMM_WORLD.Get_size()
    _configure_logging(rank, size)

    from . import cases
    from .scene import Scene
    try:
        if args.command == "list":
            if rank == 0:
                for name in cases.list_cases():
                    print(name)
            return 0
        if args.command == "plot":
            if rank == 0:
                _plot(args.directory)
            return 0
        if args.command == "compare":
            if rank == 0:
                _compare(args.directory, args.data)
            return 0
        if args.command == "study":
            from .studies import run_study
            out = Path(args.out) if args.out else Path(f"out/study_{args.name}")
            try:
                written = run_study(args.name, out, report_only=args.report, runs=args.runs)
            except SimulationError as exc:
                if rank == 0:
                    print(f"pisph: study {args.name} failed: {exc}", file=sys.stderr)
                return 1
            for path in written:
                print(f"wrote {path}")
            return 0
        overrides = parse_overrides(args.overrides)
        if args.command in ("case", "stability"):
            scene = cases.load_case(args.name, **overrides)
        else:
            scene = Scene.from_toml(args.scene)
            scene = scene.with_overrides(overrides) if overrides else scene
    except SceneError as exc:
        if rank == 0:
            print(f"pisph: scene error: {exc}", file=sys.stderr)
        return 2

    if args.command == "stability":
        return _stability(scene, rank, size)
    from .progress import Progress
    from .simulation import Simulation
    out = Path(args.out) if args.out else Path(scene.output.directory or f"out/{scene.name}")
    if args.restart is not None:
        out = args.restart
    try:
        if args.restart is not None:
            sim = Simulation.restart(scene, args.restart)
            log.info("%s: restarted from %s at t = %.6g s, step %d", scene.name, out, sim.time, sim.step_count)
        else:
            sim = Simulation(scene, output_dir=out, overwrite=args.overwrite)
    except (SceneError, SimulationError) as exc:  # before anything ran: nothing to plot
        if rank == 0:
            print(f"pisph: {scene.name}: {exc}", file=sys.stderr)
        return 2
    try:
        total = sim.decomposition.sum(sim.n_owned)  # collective: every rank calls it
        log.info("%s: %d particles on %d ranks, t_end %g s, output in %s", scene.name, total, size, scene.t_end, out)
        progress = Progress(scene.t_end, rank, quiet=args.quiet)
        try:
            summary = sim.run(progress=progress)
        finally:
            progress.close()
    except (SceneError, SimulationError) as exc:
        if rank == 0:
            print(f"pisph: {scene.name} failed: {exc}", file=sys.stderr)
            _plot(out)  # what the instruments read up to the failure
        return 1
    if rank == 0:
        _plot(out)
        print(f"{scene.name}: t = {summary['time']:.4g} s in {summary['steps']} steps, "
              f"{summary['wall_seconds']:.1f} s wall, PPE iterations {summary['mean_ppe_iterations']:.1f} a step; "
              f"volume {summary['volume_final'] / summary['volume_initial'] - 1:+.2%}; output in {out}")
    sim.close()
    return 0


# Growth per step of a surface mode worth a warning: x1.2 per second at dt = 5 ms. The still tanks of
# tests/test_wave_damping.py stay still at 2e-4 per step (h = 1.25 dx, courant 0.1) and grow at 0.0128.
SURFACE_GROWTH_NOTICE = 1e-3


def _stability(scene, rank: int, size: int) -> int:
    """Print the largest modes of one step about still water under the scene's numerics."""
    if size > 1:
        if rank == 0:
            print("pisph: stability runs on one rank (a dense Jacobian of a small tank)", file=sys.stderr)
        return 2
    from .stability import still_surface_modes, surface_growth
    try:
        modes, dt = still_surface_modes(scene)
    except (SceneError, SimulationError, ValueError) as exc:
        print(f"pisph: stability of {scene.name} failed: {exc}", file=sys.stderr)
        return 1
    print(f"{scene.name}: still water 10 x 20 particles, periodic, at dx = {scene.dx:g} m, h = {scene.h_factor:g} dx, "
          f"{scene.kernel}, courant {scene.courant:g}: dt = {dt:.4g} s")
    print(" |eigenvalue|   kind        top layer  2nd layer  deeper   in positions")
    for m in modes[:6]:
        kind = "oscillating" if m.oscillating else "monotone"
        print(f"  {m.modulus:10.5f}   {kind:11s} {m.layer_energy[0]:9.2f}  {m.layer_energy[1]:9.2f}  "
              f"{m.layer_energy[2:].sum():6.2f}   {m.variable_energy['x'] + m.variable_energy['z']:6.2f}")
    growth = surface_growth(modes)
    if growth > SURFACE_GROWTH_NOTICE:
        print(f"a surface mode grows by {growth:.2%} per step (x{(1 + growth) ** (1.0 / dt):.3g} per second at this dt): "
              f"still water will not stay still; see README, known limits")
    else:
        print(f"no surface mode grows by more than {SURFACE_GROWTH_NOTICE:.1%} per step (largest {growth:.3%})")
    return 0
