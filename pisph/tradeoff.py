"""The speed-accuracy trade, measured: `python -m pisph study tradeoff` (`studies.py` runs it).

For each of two cases, runs that each change one setting of a base run: the resolution dx, the Courant
number, the PPE tolerance, the kernel, the scheme and its optional stages (shifting, the umbrella surface
test: scheme variants), and the AMG reuse. Each run's wall time (its summary, on the ranks the study was
given) is set against its error:

- `porous_bed` (Case I): RMS of H/H_i - Packwood & Peregrine (1980) over 4-28 m of bed;
- `breakwater` (Case II): RMS difference of eta at WG1 and WG2 from the finest breakwater run of the
  study, over that run's crest height at WG1 (the finest run's own error is not known: it is the
  reference, reads 0 and is marked `reference` in the JSON, the table and the plot).

Writes tradeoff.json (every run: setting, wall time, ranks, steps, error), tradeoff.png (error against
wall time, the Pareto front drawn) and accuracy_vs_cost.md: per case, the run with the least error inside
budgets of 1 minute, 10 minutes and 1 hour of wall time, from the measurements.
"""
from __future__ import annotations

import json
import textwrap
from pathlib import Path

import numpy as np

from .convergence import rms_difference
from .schemes import scheme_variant

BUDGETS = ((60.0, "1 minute"), (600.0, "10 minutes"), (3600.0, "1 hour"))


def settings(case: str, dx: float) -> list[tuple[str, dict]]:
    """(label, overrides) of the runs around the base `case` at `dx`: one setting changed at a time."""
    base = {"dx": dx}
    return [
        (f"{case}/base", base),
        (f"{case}/courant0.1", {**base, "courant": 0.1}),
        (f"{case}/courant0.3", {**base, "courant": 0.3}),
        (f"{case}/courant0.4", {**base, "courant": 0.4}),
        (f"{case}/rtol1e-5", {**base, "solver.ksp_rtol": 1e-5}),
        (f"{case}/correction1e-3", {**base, "solver.correction_rtol": 1e-3}),
        (f"{case}/correction_whole", {**base, "solver.correction_max_it": 500}),
        (f"{case}/wendland", {**base, "kernel": "wendland_c2"}),
        (f"{case}/no_shifting", {**base, **scheme_variant("pisph", shifting_coefficient=None, shifting_max_fraction=None)}),
        (f"{case}/density_surface", {**base, **scheme_variant("pisph", surface_detection="density")}),
        (f"{case}/amg_reuse1", {**base, "solver.amg_reuse": 1}),
        (f"{case}/amg_reuse50", {**base, "solver.amg_reuse": 50}),
        (f"{case}/gui2015", {**base, "scheme": "gui2015"}),
        (f"{case}/no_interface", {**base, "porous.interface_treatment": False}),
    ]


def _porous_bed_error(directory: Path) -> float:
    from .cases import load_case
    from .output import read_table
    from .studies import DISTANCES, packwood_peregrine
    scene = load_case("porous_bed")
    zone = scene.porous.zones[0]
    x0, _, z0, z1 = zone.bounds()
    envelope = read_table(directory / "crest_envelope.csv", required=True)
    H_i = float(np.interp(x0, envelope["x"], envelope["eta_max"]))
    ratio = np.interp(x0 + DISTANCES, envelope["x"], envelope["eta_max"]) / H_i
    theory = packwood_peregrine(DISTANCES, H_i, scene.water_level - z1, z1 - z0, zone.K_p, scene.physics.nu,
                                scene.physics.gravity)
    return float(np.sqrt(np.mean((ratio - theory) ** 2)))


def _gauge_error(directory: Path, reference: Path) -> float:
    """RMS difference of eta at WG1 and WG2 from the reference run, over the reference's crest height at WG1."""
    from .breakwater_study import gauges
    a, b = gauges(directory), gauges(reference)
    parts = [rms_difference(a["time"], a[name], b["time"], b[name]) for name in ("WG1", "WG2")]
    return float(np.sqrt(np.mean(np.square(parts)))) / float(np.nanmax(b["WG1"]))


def report(out: Path, runs) -> list[Path]:
    from .cases import load_case
    rows = []
    for run in runs:
        directory = out / run.label
        summary = json.loads((directory / "summary.json").read_text())
        scene = load_case(run.case, **run.overrides)
        rows.append({"label": run.label, "case": run.case, "dx": scene.dx, "courant": scene.courant,
                     "kernel": scene.kernel, "scheme": scene.numerics.name, "ksp_rtol": scene.numerics.ksp_rtol,
                     "correction_rtol": scene.numerics.correction_rtol,
                     "correction_max_it": scene.numerics.correction_max_it,
                     "amg_reuse": scene.numerics.amg_reuse, "wall_seconds": summary["wall_seconds"],
                     "ranks": summary["ranks"], "steps": summary["steps"], "particles": summary["n_particles"],
                     "failure": summary["failure"], "ppe_iterations": summary.get("mean_ppe_iterations"),
                     "volume_change": _volume_change(summary)})
    breakwater = [(r, run) for r, run in zip(rows, runs) if r["case"] == "breakwater"]
    finished = [pair for pair in breakwater if pair[0]["failure"] is None]
    if finished:  # the reference: the finest run that reached its end
        finest = min(finished, key=lambda pair: (pair[0]["dx"], pair[0]["courant"]))
        for r, run in breakwater:
            r["error"] = _gauge_error(out / run.label, out / finest[1].label)
            r["reference"] = run is finest[1]
            r["error_measure"] = f"RMS of eta at WG1, WG2 against {finest[1].label}, over its crest at WG1"
    for r, run in zip(rows, runs):
        if r["case"] == "porous_bed":
            r["error"] = _porous_bed_error(out / run.label)
            r["error_measure"] = "RMS of H/H_i - Packwood & Peregrine (1980), 4-28 m"
    (out / "tradeoff.json").write_text(json.dumps(rows, indent=1))
    return [out / "tradeoff.json", _pareto_plot(out, rows), _budget_table(out, rows)]


def _volume_change(summary: dict) -> float | None:
    """Relative change of the fluid volume over the run (the compression the projection let through)."""
    if "volume_initial" not in summary:
        return None
    return summary["volume_final"] / summary["volume_initial"] - 1.0


def _pareto(points: list[dict]) -> list[dict]:
    front, best = [], np.inf
    for r in sorted(points, key=lambda r: r["wall_seconds"]):
        if r["error"] < best:
            front.append(r)
            best = r["error"]
    return front


def _pareto_plot(out: Path, rows: list[dict]) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    cases = sorted({r["case"] for r in rows})
    fig, axes = plt.subplots(1, len(cases), figsize=(6 * len(cases), 4.5), squeeze=False)
    for ax, case in zip(axes[0], cases):
        finished = [r for r in rows if r["case"] == case and r["failure"] is None]
        points = [r for r in finished if not r.get("reference")]
        for r in points:
            ax.scatter(r["wall_seconds"], r["error"], s=18)
            ax.annotate(r["label"].split("/", 1)[1], (r["wall_seconds"], r["error"]), fontsize=7)
        for r in finished:
            if r.get("reference"):  # its own error is not known: a line at its cost, not a point
                ax.axvline(r["wall_seconds"], color="grey", lw=0.8)
                ax.annotate(f"reference: {r['label'].split('/', 1)[1]}", (r["wall_seconds"], 0.5),
                            xycoords=("data", "axes fraction"), rotation=90, fontsize=7, ha="right")
        front = _pareto(points)
        ax.plot([r["wall_seconds"] for r in front], [r["error"] for r in front], "k--", lw=0.8)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(f"wall time [s] ({points[0]['ranks'] if points else '?'} ranks)")
        ax.set_ylabel(textwrap.fill(points[0]["error_measure"], 45) if points else "error", fontsize=8)
        ax.set_title(case)
        ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    path = out / "tradeoff.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _value(value, spec: str = "g") -> str:
    return "-" if value is None else format(value, spec)


def _pick(r: dict) -> str:
    if r.get("reference"):
        return f"{r['label']} (the reference: its own error is not known, {r['wall_seconds']:.0f} s)"
    return f"{r['label']} (error {r['error']:.4f}, {r['wall_seconds']:.0f} s)"


def _budget_table(out: Path, rows: list[dict]) -> Path:
    lines = ["# Accuracy against cost (measured)", ""]
    for case in sorted({r["case"] for r in rows}):
        points = [r for r in rows if r["case"] == case]
        lines += [f"## {case}", "", f"Error: {points[0].get('error_measure', '-')}.", "",
                  "| run | dx [m] | courant | kernel | scheme | ksp_rtol | correction_rtol | correction_max_it | amg_reuse | "
                  "ranks | steps | "
                  "PPE it/step | volume | wall [s] | error |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in sorted(points, key=lambda r: r["wall_seconds"]):
            error = "failed" if r["failure"] else "reference" if r.get("reference") else f"{r['error']:.4f}"
            lines.append(f"| {r['label']} | {r['dx']:g} | {r['courant']:g} | {r['kernel']} | {r['scheme']} | "
                         f"{r['ksp_rtol']:g} | {_value(r.get('correction_rtol'))} | "
                         f"{_value(r.get('correction_max_it'))} | {r['amg_reuse']} | {r['ranks']} | "
                         f"{r['steps']} | {_value(r.get('ppe_iterations'), '.1f')} | "
                         f"{_value(r.get('volume_change'), '+.2%')} | {r['wall_seconds']:.0f} | {error} |")
        lines += ["", "| budget | least error inside it |", "|---|---|"]
        good = [r for r in points if r["failure"] is None]
        for seconds, name in BUDGETS:
            inside = [r for r in good if r["wall_seconds"] <= seconds]
            pick = min(inside, key=lambda r: r["error"]) if inside else None
            lines.append(f"| {name} | " + (_pick(pick) if pick else "nothing measured fits") + " |")
        lines.append("")
    path = out / "accuracy_vs_cost.md"
    path.write_text("\n".join(lines))
    return path
