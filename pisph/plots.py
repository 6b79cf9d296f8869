"""Plots of what the instruments read, written beside a run's output (matplotlib, no display).

- `gauges.png`: eta(t) at every gauge;
- `crest.png`: the crest envelope max_t eta(x) along the flume, over the wave amplitude A,
  against distance in still-water depths (1 = the crest height the wave maker asked for);
- `probes.png`: dynamic pressure at every probe;
- velocity profiles and pictures of the windows (`flow_plots.py`).

Also `python -m pisph plot DIR` for a finished run.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .output import read_table


def plot_run(directory: str | Path) -> list[Path]:
    """Write the plots of the run in `directory`; returns the files written."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    directory = Path(directory)
    written = []
    info_path = directory / "run_info.json"
    info = json.loads(info_path.read_text()) if info_path.is_file() else {}
    maker = info.get("wave_maker") or {}
    amplitude = (info.get("scene", {}).get("wave_maker") or {}).get("amplitude")
    depth = maker.get("depth")

    gauges = read_table(directory / "gauges.csv")
    if gauges:
        series = {name: values for name, values in gauges.items() if name != "time"}
        written.append(_time_series(plt, gauges["time"], series, "eta [m]", "free-surface elevation at the gauges",
                                    directory / "gauges.png"))

    envelope = read_table(directory / "crest_envelope.csv")
    if envelope:
        fig, ax = plt.subplots(figsize=(9, 4))
        x, eta = envelope["x"], envelope["eta_max"]
        if amplitude and depth:
            ax.plot(x / depth, eta / amplitude, lw=1.5, label="pisph")
            ax.axhline(1.0, color="k", lw=0.8, ls="--", label="A (wave maker)")
            ax.set_xlabel("x / d")
            ax.set_ylabel("crest height / A")
        else:
            ax.plot(x, eta, lw=1.5)
            ax.set_xlabel("x [m]")
            ax.set_ylabel("max eta [m]")
        ax.set_title("crest height along the flume")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        written.append(_save(fig, directory / "crest.png"))

    probes = read_table(directory / "probes.csv")
    if probes:
        suffix = "_p_dynamic"
        series = {name[: -len(suffix)]: values for name, values in probes.items() if name.endswith(suffix)}
        written.append(_time_series(plt, probes["time"], series, "p - rho0 g (d - z) [Pa]",
                                    "dynamic pressure at the probes", directory / "probes.png"))
    from .flow_plots import plot_flow
    written.extend(plot_flow(directory, plt))
    return written


def _time_series(plt, time: np.ndarray, series: dict[str, np.ndarray], ylabel: str, title: str, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(9, 4))
    for name, values in series.items():
        ax.plot(time, values, label=name, lw=1)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    import matplotlib.pyplot as plt
    plt.close(fig)
    return path
