"""Studies: named sets of runs with their plots and tables, in one command.

    python -m pisph study NAME [--out DIR]          (default out/study_NAME; any number of ranks)

Each run goes to DIR/<label>; a run whose summary.json says it reached its t_end without a failure is
not run again, so a study that was stopped resumes; a run stopped part way goes on from its last
checkpoint (every CHECKPOINT_INTERVAL simulated seconds, unless its scene sets its own). Rank 0 then
writes the study's tables (Markdown and JSON) and plots in DIR.

- `porous_bed`: Case I (METHOD section 5) with the interface treatment and without, and over an
  impermeable floor (the numerics' own decay); the crest height H/H_i along the bed against Packwood &
  Peregrine (1980), the pressure pairs P1-P6.
- `porous_dam_breaks`: the two laboratory dam breaks through a rock dam, their free surface against
  the laboratory profiles (`surface_profiles.py`).
- `porous_bed-convergence`: Case I at dx = 0.08, 0.04 and 0.02 m against the theory, with the differences
  between successive resolutions and the observed order.
- `breakwater-convergence`, `breakwater-interface`: Case II (`breakwater_study.py`).
- `tradeoff`: the speed-accuracy trade of both cases (`tradeoff.py`); its runs may fail (a failure is a
  measurement there) and the study goes on.

`--report` writes the report from the runs that are done (a study stopped part way) and runs nothing.
`--runs PATTERNS` (comma-separated shell patterns of labels, e.g. `breakwater/base,porous_bed/*`) keeps
only the runs that match: part of a study, for instance on one rank beside a two-rank study.
"""
from __future__ import annotations

import fnmatch
import json
import logging
import math
import os
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable

import numpy as np

from .cases import load_case
from .errors import SceneError, SimulationError
from .output import read_table

log = logging.getLogger(__name__)

CHECKPOINT_INTERVAL = 0.5  # simulated seconds between a study run's checkpoints (a breakwater at 3.5 mm: 5 minutes)


def validation_dir() -> Path:
    """The laboratory data (../shared/validation beside the repository, or PISPH_VALIDATION)."""
    return Path(os.environ.get("PISPH_VALIDATION", Path(__file__).resolve().parents[2] / "shared" / "validation"))


@dataclass(frozen=True)
class Run:
    label: str
    case: str
    overrides: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Study:
    runs: tuple[Run, ...]
    report: Callable[[Path, tuple[Run, ...]], list[Path]]
    failures_recorded: bool = False  # a failed run is a result (the trade-off), not the end of the study


def _finished(directory: Path) -> bool:
    path = directory / "summary.json"
    if not path.is_file():
        return False
    summary = json.loads(path.read_text())
    info = json.loads((directory / "run_info.json").read_text())
    if summary.get("failure") is not None:
        return bool(summary.get("failure_recorded"))
    return summary["time"] >= info["scene"]["t_end"] - 1e-9


def selected(runs: tuple[Run, ...], patterns: str | None) -> tuple[Run, ...]:
    """The runs whose label matches one of the comma-separated shell patterns (all runs for None)."""
    if patterns is None:
        return runs
    kept = []
    for pattern in (p.strip() for p in patterns.split(",")):
        matches = [run for run in runs if fnmatch.fnmatchcase(run.label, pattern)]
        if not matches:
            raise SceneError(f"--runs: {pattern!r} matches no run; the runs: {', '.join(r.label for r in runs)}")
        kept += [run for run in matches if run not in kept]
    return tuple(run for run in runs if run in kept)


def run_study(name: str, out: Path, comm=None, report_only: bool = False, runs: str | None = None) -> list[Path]:
    """Run the study's runs (those matching `runs`, see `selected`) that are not done yet, then (rank 0)
    write its report on them; the files written."""
    from mpi4py import MPI

    from .progress import Progress
    from .simulation import Simulation
    comm = comm or MPI.COMM_WORLD
    if name not in STUDIES:
        raise SceneError(f"unknown study {name!r}; known studies: {', '.join(sorted(STUDIES))}")
    study = STUDIES[name]
    chosen = selected(study.runs, runs)
    if report_only:
        done = tuple(run for run in chosen if _finished(out / run.label))
        if not done:
            raise SceneError(f"study {name}: no finished run in {out} to report on")
        return study.report(out, done) if comm.rank == 0 else []
    for run in chosen:
        directory = out / run.label
        if comm.bcast(_finished(directory) if comm.rank == 0 else None, root=0):
            log.info("%s: %s is done, not run again", name, directory)
            continue
        scene = load_case(run.case, **run.overrides)
        if scene.output.checkpoint_interval == 0 and scene.output.checkpoint_wall == 0:
            scene = replace(scene, output=replace(scene.output, checkpoint_interval=CHECKPOINT_INTERVAL))
        sim = _resumed(scene, directory, comm)
        if sim is None:  # a folder that holds a run that did not finish, with no checkpoint, is run from the start
            sim = Simulation(scene, output_dir=directory, comm=comm, overwrite=True)
            log.info("%s: running %s into %s", name, run.label, directory)
        else:
            log.info("%s: %s goes on from its checkpoint at t = %.6g s", name, run.label, sim.time)
        progress = Progress(scene.t_end, comm.rank)
        try:
            sim.run(progress=progress)
        except SimulationError as exc:
            if not study.failures_recorded:
                raise SimulationError(f"study {name}: run {run.label} failed: {exc}") from None
            if comm.rank == 0:  # the run's end is part of the measurement: not run again on resuming
                path = directory / "summary.json"
                summary = json.loads(path.read_text())
                summary["failure_recorded"] = True
                path.write_text(json.dumps(summary, indent=2, default=float))
                log.warning("%s: %s failed (recorded): %s", name, run.label, exc)
        finally:
            progress.close()
            sim.close()
    return study.report(out, chosen) if comm.rank == 0 else []


def _resumed(scene, directory: Path, comm):
    """The run in `directory` continued from its checkpoint, or None when it has none or the checkpoint is of
    another scene (then the run starts again; the reason is logged)."""
    from . import checkpoint
    from .simulation import Simulation
    if not comm.bcast((directory / checkpoint.FILENAME).is_file() if comm.rank == 0 else None, root=0):
        return None
    try:
        return Simulation.restart(scene, directory, comm=comm)
    except SceneError as exc:
        log.warning("%s: not continued from its checkpoint (%s); run from the start", directory, exc)
        return None


# -- porous_bed ---------------------------------------------------------------------------------------
DISTANCES = np.arange(4.0, 28.1, 4.0)  # m over the bed, METHOD section 5


def packwood_peregrine(distance: np.ndarray, H_i: float, h0: float, h_p: float, K_p: float, nu: float,
                       g: float) -> np.ndarray:
    """H/H_i = 1 / (1 + C_s (H_i/h0)(x/h0)), C_s = 0.4 (K_h/C0)(h_p/h0), K_h = K_p g/nu,
    C0 = sqrt(g h0)(1 + H_i/(2 h0)) (Packwood & Peregrine 1980; METHOD section 5)."""
    K_h = K_p * g / nu
    C0 = math.sqrt(g * h0) * (1.0 + H_i / (2.0 * h0))
    C_s = 0.4 * (K_h / C0) * (h_p / h0)
    return 1.0 / (1.0 + C_s * (H_i / h0) * (distance / h0))


def _porous_bed_report(out: Path, runs: tuple[Run, ...]) -> list[Path]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scene = load_case(runs[0].case, **runs[0].overrides)
    zone = scene.porous.zones[0]
    start = zone.bounds()[0]
    h0 = scene.water_level - zone.bounds()[3]
    h_p = zone.bounds()[3] - zone.bounds()[2]
    result = {"distance_m": DISTANCES.tolist(), "runs": {}}
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4))
    for run in runs:
        envelope = read_table(out / run.label / "crest_envelope.csv", required=True)
        H_i = float(np.interp(start, envelope["x"], envelope["eta_max"]))
        ratio = np.interp(start + DISTANCES, envelope["x"], envelope["eta_max"]) / H_i
        theory = packwood_peregrine(DISTANCES, H_i, h0, h_p, zone.K_p, scene.physics.nu, scene.physics.gravity)
        result["runs"][run.label] = {"H_i_m": H_i, "H_over_H_i": ratio.tolist(), "theory": theory.tolist(),
                                     "rms_difference": float(np.sqrt(np.mean((ratio - theory) ** 2)))}
        along = (envelope["x"] >= start) & (envelope["x"] <= start + DISTANCES[-1])
        ax.plot(envelope["x"][along] - start, envelope["eta_max"][along] / H_i, label=f"pisph, {run.label}")
        pairs = result["runs"][run.label]["pressure_pairs"] = {}
        if not (out / run.label / "probes.csv").is_file():
            continue
        probes = read_table(out / run.label / "probes.csv", required=True)
        for above, below in (("P1", "P2"), ("P3", "P4"), ("P5", "P6")):
            a, b = probes[f"{above}_p_dynamic"][1:], probes[f"{below}_p_dynamic"][1:]  # t = 0 has no pressure yet
            pairs[f"{above}/{below}"] = {"max_dynamic_Pa": float(np.nanmax(np.abs(a))),
                                         "max_difference_Pa": float(np.nanmax(np.abs(a - b)))}
            style = "-" if run is runs[0] else ":"
            bx.plot(probes["time"][1:], a, style, lw=1, label=f"{above} ({run.label})")
            bx.plot(probes["time"][1:], b, style, lw=1, label=f"{below} ({run.label})")
    theory_dense = packwood_peregrine(np.linspace(0, DISTANCES[-1], 100), result["runs"][runs[0].label]["H_i_m"],
                                      h0, h_p, zone.K_p, scene.physics.nu, scene.physics.gravity)
    ax.plot(np.linspace(0, DISTANCES[-1], 100), theory_dense, "k--", label="Packwood & Peregrine (1980)")
    ax.set_xlabel("distance over the bed [m]")
    ax.set_ylabel("H / H_i")
    ax.legend(fontsize=8)
    bx.set_xlabel("t [s]")
    bx.set_ylabel("dynamic pressure [Pa]")
    bx.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    figure = out / "porous_bed.png"
    fig.savefig(figure, dpi=110)
    plt.close(fig)
    (out / "porous_bed.json").write_text(json.dumps(result, indent=1))
    dxs = sorted({load_case(r.case, **r.overrides).dx for r in runs}, reverse=True)
    resolution = f"dx = {dxs[0]:g} m" if len(dxs) == 1 else "dx = " + ", ".join(f"{dx:g}" for dx in dxs) + " m"
    # the theory's decay depends on H_i: the column is for the first run's, each run's RMS for its own
    lines = [f"# porous_bed: crest decay over the bed ({resolution})", "",
             f"| distance [m] | Packwood & Peregrine (H_i of {runs[0].label}) | " + " | ".join(r.label for r in runs)
             + " |", "|---|---|" + "---|" * len(runs)]
    first = result["runs"][runs[0].label]
    for k, d in enumerate(DISTANCES):
        lines.append(f"| {d:g} | {first['theory'][k]:.4f} | "
                     + " | ".join(f"{result['runs'][r.label]['H_over_H_i'][k]:.4f}" for r in runs) + " |")
    if any(r.label == "impermeable" for r in runs):
        lines += ["", "(`impermeable`: the same wave over a solid floor at the bed's top, the decay of the numerics "
                  "alone; its column is not a theory comparison)"]
    lines += ["", "| run | H_i [m] | RMS of H/H_i - theory | P1/P2, P3/P4, P5/P6: max difference / max dynamic "
              "pressure [Pa] |", "|---|---|---|---|"]
    for r in runs:
        rr = result["runs"][r.label]
        pairs = ", ".join(f"{v['max_difference_Pa']:.1f}/{v['max_dynamic_Pa']:.0f}"
                          for v in rr["pressure_pairs"].values()) or "-"
        lines.append(f"| {r.label} | {rr['H_i_m']:.4f} | {rr['rms_difference']:.4f} | {pairs} |")
    table = out / "porous_bed.md"
    table.write_text("\n".join(lines) + "\n")
    return [figure, table, out / "porous_bed.json"]


# -- porous_dam_breaks --------------------------------------------------------------------------------
def _dam_break_report(out: Path, runs: tuple[Run, ...]) -> list[Path]:
    from .surface_profiles import compare_run
    lines = ["# Porous dam breaks: free surface against the laboratory profiles", "",
             "| case | t [s] | RMS [mm] | max [mm] |", "|---|---|---|---|"]
    written = []
    for run in runs:
        rows = compare_run(out / run.label, validation_dir() / run.case)
        written.append(out / run.label / "surface_comparison.png")
        for row in rows:
            lines.append(f"| {run.case} | {row['time']:g} | {row['rms_m'] * 1000:.1f} | {row['max_abs_m'] * 1000:.1f} |")
    table = out / "porous_dam_breaks.md"
    table.write_text("\n".join(lines) + "\n")
    return written + [table]


def _porous_bed_convergence_report(out: Path, runs: tuple[Run, ...]) -> list[Path]:
    """The porous_bed report over the resolutions, and the convergence table (`convergence.py`)."""
    from .convergence import observed_order
    written = _porous_bed_report(out, runs)
    result = json.loads((out / "porous_bed.json").read_text())["runs"]
    dxs = [load_case(r.case, **r.overrides).dx for r in runs]
    ratios = [np.array(result[r.label]["H_over_H_i"]) for r in runs]
    diffs = [float(np.sqrt(np.mean((a - b) ** 2))) for a, b in zip(ratios[:-1], ratios[1:])]
    order = observed_order(tuple(dxs), *diffs) if len(dxs) == 3 else None
    lines = ["", "## Convergence", "", "| dx [m] | RMS of H/H_i - theory | wall [s] |", "|---|---|---|"]
    for r, dx in zip(runs, dxs):
        summary = json.loads((out / r.label / "summary.json").read_text())
        lines.append(f"| {dx:g} | {result[r.label]['rms_difference']:.4f} | {summary['wall_seconds']:.0f} |")
    lines += ["", "| dx pair [m] | RMS of the H/H_i difference |", "|---|---|"]
    lines += [f"| {a:g} / {b:g} | {d:.4f} |" for a, b, d in zip(dxs[:-1], dxs[1:], diffs)]
    lines += ["", f"Observed order: {'-' if order is None else f'{order:.2f}'}"]
    table = out / "porous_bed.md"
    table.write_text(table.read_text() + "\n".join(lines) + "\n")
    return written


def _breakwater_convergence(out, runs):
    from .breakwater_study import convergence_report
    return convergence_report(out, runs)


def _breakwater_interface(out, runs):
    from .breakwater_study import interface_report
    return interface_report(out, runs)


def _tradeoff(out, runs):
    from .tradeoff import report
    return report(out, runs)


def porous_bed_at(dx: float) -> dict:
    """Overrides that run `porous_bed` at dx: where 3 m (the bed's start) is not a whole number of dx, the
    piston stands upstream by less than dx so that it is, and the tank ends on the lattice past 46 m (the
    bed runs to the end wall)."""
    scene = load_case("porous_bed")
    start, end = 3.0, scene.tank.x_max
    x_min = round(start - math.ceil(start / dx - 1e-9) * dx, 12)
    if abs(x_min) < 1e-9 * dx:
        return {"dx": dx}
    length = round(math.ceil((end - x_min) / dx - 1e-9) * dx, 12)
    x_max = x_min + length
    bed = scene.porous.zones[0]
    _, _, z_min, z_max = bed.bounds()
    zones = [{"name": bed.name, "x_min": start, "x_max": x_max, "z_min": z_min, "z_max": z_max,
              "porosity": bed.porosity, "d50": bed.d50}]
    solid, bed_floor = scene.tank.floor_pieces
    return {"dx": dx, "tank.x_min": x_min, "tank.length": length,
            "tank.floor": [{"x_max": start, "z": solid.z}, {"x_max": x_max, "z": bed_floor.z}], "porous.zones": zones}


def breakwater_at(dx: float) -> dict:
    """Overrides that run `breakwater` at dx: where its 8 m are not a whole number of dx (0.0065, 0.0035 m),
    the tank runs on to the next lattice point past x = +4 m (by less than dx, at the absorbing end)."""
    length = load_case("breakwater").tank.length
    cells = length / dx
    if abs(cells - round(cells)) < 1e-9 * cells:
        return {"dx": dx}
    return {"dx": dx, "tank.length": round(math.ceil(cells) * dx, 12)}


def _tradeoff_runs() -> tuple[Run, ...]:
    from .tradeoff import settings
    runs = [Run(label, case, {**overrides, **(porous_bed_at(dx) if case == "porous_bed" else {})})
            for case, dx in (("porous_bed", 0.08), ("breakwater", 0.01))
            for label, overrides in settings(case, dx)]
    finer = [Run("breakwater/dx0.005", "breakwater", breakwater_at(0.005)),
             Run("breakwater/dx0.0065", "breakwater", breakwater_at(0.0065))]
    # the breakwater's reference and the resolution runs straight after its base and Courant runs: the
    # other settings' errors are measured against the finest run
    at = [r.label for r in runs].index("breakwater/rtol1e-5")
    return tuple(runs[:at] + finer + runs[at:] + [Run("porous_bed/dx0.04", "porous_bed", {"dx": 0.04})])


STUDIES: dict[str, Study] = {
    "porous_bed": Study((Run("interface_on", "porous_bed"),
                         Run("interface_off", "porous_bed", {"porous.interface_treatment": False}),
                         # the control: the same wave over an impermeable floor at the bed's top, the decay the
                         # numerics alone make at this dx
                         Run("impermeable", "porous_bed", {"porous.zones": [], "tank.floor": [{"x_max": 46.0, "z": 0.0}],
                                                           "instruments.probes": []})),
                        _porous_bed_report),
    "porous_dam_breaks": Study((Run("liu1999", "porous_dam_break_liu1999"),
                                Run("lin1998", "porous_dam_break_lin1998")), _dam_break_report),
    "porous_bed-convergence": Study(tuple(Run(f"dx{dx:g}", "porous_bed", porous_bed_at(dx)) for dx in (0.08, 0.04, 0.02)),
                                    _porous_bed_convergence_report),
    "breakwater-convergence": Study(tuple(Run(f"dx{dx:g}", "breakwater", breakwater_at(dx))
                                          for dx in (0.01, 0.0065, 0.005, 0.0035)),
                                    _breakwater_convergence),
    "breakwater-interface": Study((Run("interface_on", "breakwater"),
                                   Run("interface_off", "breakwater", {"porous.interface_treatment": False})),
                                  _breakwater_interface),
    "tradeoff": Study(_tradeoff_runs(), _tradeoff, failures_recorded=True),
}
