"""Plots of what the instruments measured, written beside a run's output (matplotlib, no display).

- `gauges.png`: eta(t) at every gauge;
- `crest.png`: the crest envelope max_t eta(x) along the flume, over the wave amplitude A,
  against distance in still-water depths (1 = the crest height the wave maker asked for);
- `probes.png`: dynamic pressure at every probe.

Also `python -m pisph plot DIR` for a finished run.
"""
from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np


def _table(path: Path) -> dict[str, np.ndarray] | None:
    if not path.is_file():
        return None
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if len(rows) < 2:
        return None
    header, body = rows[0], np.array(rows[1:], dtype=float)
    return {name: body[:, k] for k, name in enumerate(header)}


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

    gauges = _table(directory / "gauges.csv")
    if gauges:
        fig, ax = plt.subplots(figsize=(9, 4))
        for name, values in gauges.items():
            if name != "time":
                ax.plot(gauges["time"], values, label=name, lw=1)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("eta [m]")
        ax.set_title("free-surface elevation at the gauges")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        written.append(_save(fig, directory / "gauges.png"))

    envelope = _table(directory / "crest_envelope.csv")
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

    probes = _table(directory / "probes.csv")
    if probes:
        fig, ax = plt.subplots(figsize=(9, 4))
        for name, values in probes.items():
            if name.endswith("_p_dynamic"):
                ax.plot(probes["time"], values, label=name[: -len("_p_dynamic")], lw=1)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("p - rho0 g (d - z) [Pa]")
        ax.set_title("dynamic pressure at the probes")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        written.append(_save(fig, directory / "probes.png"))
    return written


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    import matplotlib.pyplot as plt
    plt.close(fig)
    return path
