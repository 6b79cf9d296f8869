"""Reports of the breakwater studies (Case II, METHOD section 6; `studies.py` runs them).

- `breakwater-convergence`: dx = 0.0065, 0.005 and 0.0035 m; the profiles u(z), w(z) at x = -0.04 and
  0.08 m at t = 2.05 s (case clock) and the gauges overlaid; a table of RMS differences between successive
  resolutions and the observed order of convergence (`convergence.py`).
- `breakwater-interface`: the run without the interface treatment against the default one, profiles at
  x = 0.0 m and t = 1.45 s.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .convergence import observed_order, rms_difference
from .output import read_table

CONVERGENCE_SECTIONS = ("x-4cm", "x8cm")
CONVERGENCE_TIME = 2.05
INTERFACE_SECTION, INTERFACE_TIME = "x0cm", 1.45


def profile(directory: Path, section: str, time: float) -> dict[str, np.ndarray] | None:
    """z, u, w of the profile `section` at requested (case-clock) time `time` in a run's profiles.csv."""
    table = read_table(directory / "profiles.csv", text=("name",))
    if table is None:
        return None
    pick = (table["name"] == section) & np.isclose(table["requested_time"], time)
    if not pick.any():
        return None
    return {key: table[key][pick] for key in ("z", "u", "w")}


def gauges(directory: Path) -> dict[str, np.ndarray]:
    return read_table(directory / "gauges.csv", required=True)


def _summary(directory: Path) -> dict:
    return json.loads((directory / "summary.json").read_text())


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def convergence_report(out: Path, runs) -> list[Path]:
    from .cases import load_case
    plt = _plt()
    dxs = [load_case(r.case, **r.overrides).dx for r in runs]
    order = np.argsort(dxs)[::-1]  # coarse to fine
    runs = [runs[k] for k in order]
    dxs = [dxs[k] for k in order]
    dirs = [out / r.label for r in runs]
    fig, axes = plt.subplots(1, 2 * len(CONVERGENCE_SECTIONS) + 1, figsize=(16, 4))
    quantities: dict[str, list[float]] = {}
    for s, section in enumerate(CONVERGENCE_SECTIONS):
        profiles = [profile(d, section, CONVERGENCE_TIME) for d in dirs]
        for c, component in enumerate(("u", "w")):
            ax = axes[2 * s + c]
            for dx, pf in zip(dxs, profiles):
                if pf is not None:
                    ax.plot(pf[component], pf["z"], label=f"dx = {dx:g} m")
            ax.set_title(f"{component}(z) at {section}, t = {CONVERGENCE_TIME} s", fontsize=9)
            ax.set_xlabel(f"{component} [m/s]")
            ax.set_ylabel("z [m]")
            ax.legend(fontsize=7)
            diffs = []
            for a, b in zip(profiles[:-1], profiles[1:]):
                diffs.append(np.nan if a is None or b is None else
                             rms_difference(a["z"], a[component], b["z"], b[component]))
            quantities[f"{component} at {section} [m/s]"] = diffs
    ax = axes[-1]
    series = [gauges(d) for d in dirs]
    for name in ("WG1", "WG2"):
        diffs = []
        for dx, g in zip(dxs, series):
            ax.plot(g["time"], g[name], lw=1, label=f"{name}, dx = {dx:g}")
        for a, b in zip(series[:-1], series[1:]):
            diffs.append(rms_difference(a["time"], a[name], b["time"], b[name]))
        quantities[f"eta at {name} [m]"] = diffs
    ax.set_xlabel("t [s]")
    ax.set_ylabel("eta [m]")
    ax.legend(fontsize=6)
    fig.tight_layout()
    figure = out / "breakwater_convergence.png"
    fig.savefig(figure, dpi=110)
    plt.close(fig)
    pairs = [f"{a:g} / {b:g}" for a, b in zip(dxs[:-1], dxs[1:])]
    triples = [f"{a:g} / {b:g} / {c:g}" for a, b, c in zip(dxs[:-2], dxs[1:-1], dxs[2:])]
    result = {"dx_m": dxs, "pairs": pairs, "triples": triples, "rms_differences": quantities, "observed_order": {},
              "wall_seconds": {r.label: _summary(d)["wall_seconds"] for r, d in zip(runs, dirs)}}
    lines = ["# breakwater-convergence", "", f"RMS differences between successive resolutions (profiles at "
             f"t = {CONVERGENCE_TIME} s on the case clock; gauges over the run) and the order observed over each "
             "three successive resolutions (- where no order above 0 fits: the differences grow, or shrink by less "
             "than ln(dx1/dx2) / ln(dx2/dx3), what any order gives as it tends to 0).", "",
             "| quantity | " + " | ".join(pairs + [f"order {t}" for t in triples]) + " |",
             "|---|" + "---|" * (len(pairs) + len(triples))]
    for name, diffs in quantities.items():
        orders = [observed_order((dxs[k], dxs[k + 1], dxs[k + 2]), diffs[k], diffs[k + 1])
                  for k in range(len(triples))]
        result["observed_order"][name] = orders
        lines.append(f"| {name} | " + " | ".join([f"{d:.4g}" for d in diffs] +
                                                 ["-" if p is None else f"{p:.2f}" for p in orders]) + " |")
    lines += ["", "| run | dx [m] | wall [s] |", "|---|---|---|"]
    lines += [f"| {r.label} | {dx:g} | {result['wall_seconds'][r.label]:.0f} |" for r, dx in zip(runs, dxs)]
    table = out / "breakwater_convergence.md"
    table.write_text("\n".join(lines) + "\n")
    (out / "breakwater_convergence.json").write_text(json.dumps(result, indent=1))
    return [figure, table, out / "breakwater_convergence.json"]


def interface_report(out: Path, runs) -> list[Path]:
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(9, 4))
    profiles = {r.label: profile(out / r.label, INTERFACE_SECTION, INTERFACE_TIME) for r in runs}
    for c, component in enumerate(("u", "w")):
        for label, pf in profiles.items():
            if pf is not None:
                axes[c].plot(pf[component], pf["z"], label=label)
        axes[c].axhline(0.065, color="0.5", lw=0.8, ls="--")  # the block's top
        axes[c].set_xlabel(f"{component} [m/s]")
        axes[c].set_ylabel("z [m]")
        axes[c].set_title(f"{component}(z) at x = 0.0 m, t = {INTERFACE_TIME} s", fontsize=9)
        axes[c].legend(fontsize=8)
    fig.tight_layout()
    figure = out / "breakwater_interface.png"
    fig.savefig(figure, dpi=110)
    plt.close(fig)
    result: dict[str, dict[str, float]] = {}
    pair = [profiles[r.label] for r in runs]
    if len(pair) == 2 and all(pf is not None for pf in pair):
        on, off = pair
        for component in ("u", "w"):
            result[component] = {}
            for name, band in (("in the block (z < 0.065 m)", on["z"] < 0.065), ("above it", on["z"] >= 0.065)):
                result[component][name] = rms_difference(on["z"][band], on[component][band], off["z"], off[component])
    coefficients = {r.label: _summary(out / r.label).get("transmission") for r in runs}
    lines = ["# breakwater-interface", "", f"The run without the interface treatment against the default, at x = 0.0 m, "
             f"t = {INTERFACE_TIME} s (case clock): RMS difference of the profiles [m/s].", ""]
    if result:
        lines += ["| component | " + " | ".join(result["u"]) + " |", "|---|---|---|"]
        lines += [f"| {c} | " + " | ".join(f"{v:.4f}" for v in result[c].values()) + " |" for c in ("u", "w")]
    else:
        lines.append("(both runs' profiles at that time are needed: " + ", ".join(
            f"{label}: {'there' if pf is not None else 'missing'}" for label, pf in profiles.items()) + ")")
    lines += ["", "| run | K_t | K_r | dissipated energy |", "|---|---|---|---|"]
    for label, k in coefficients.items():
        cells = [k.get(key) if k else None for key in ("transmission", "reflection", "dissipated_energy")]
        lines.append(f"| {label} | " + " | ".join("-" if v is None else f"{v:.3f}" for v in cells) + " |")
    table = out / "breakwater_interface.md"
    table.write_text("\n".join(lines) + "\n")
    (out / "breakwater_interface.json").write_text(json.dumps({"rms_difference": result,
                                                               "coefficients": coefficients}, indent=1))
    return [figure, table, out / "breakwater_interface.json"]
