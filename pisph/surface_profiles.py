"""Free-surface profiles eta(x) of a finished run against lab ones (the laboratory dam breaks of
../shared/validation/).

eta(x) at a snapshot is the water column over x: the fluid particles' area per unit length, smoothed
along x by the gauges' 1-D kernel (`interpolation.column_depth`, normalised by the kernel's share inside
the tank), plus the floor height there. Inside a porous zone that is where the particles' surface is: the
model fills the pores with water particles at full density (METHOD section 1), so it is not the surface
a gauge in the stones would see (docs/validation.md#porous_dam_breaks). A
lab file is a CSV of x_m, eta_m with `#` comment lines, its time in its name (`..._t0.35s.csv`).

    python -m pisph compare RUN_DIR DATA_DIR   ->  RUN_DIR/surface_comparison.{csv,json,png}
"""
from __future__ import annotations

import csv
import json
import re
from pathlib import Path

import numpy as np

from .errors import SceneError
from .interpolation import COLUMN_H_FACTOR, column_depth
from .particles import FLUID

TIME_IN_NAME = re.compile(r"_t(\d+(?:\.\d+)?)s\.csv$")


def lab_profiles(data_dir: str | Path) -> dict[float, np.ndarray]:
    """{time: (k, 2) array of x, eta} of every lab file in `data_dir`."""
    data_dir = Path(data_dir)
    profiles = {}
    for path in sorted(data_dir.glob("*.csv")):
        match = TIME_IN_NAME.search(path.name)
        if not match:
            continue
        rows = [line for line in path.read_text().splitlines() if line and not line.startswith("#")]
        body = np.array([[float(v) for v in row.split(",")] for row in rows[1:]])
        profiles[float(match.group(1))] = body
    if not profiles:
        raise SceneError(f"{data_dir}: no lab profile (files named ..._t<time>s.csv)")
    return profiles


def snapshot_elevation(frame, xs: np.ndarray, dx: float, tank) -> np.ndarray:
    """eta at xs (sorted) from one snapshot group of particles.h5: the column over the share of the 1-D
    kernel that lies inside the tank (within 2h of an end wall the kernel reaches past it), plus the floor."""
    x = np.asarray(frame["x"])
    kind = np.asarray(frame["kind"])
    keep = kind == FLUID
    h = COLUMN_H_FACTOR * dx
    columns = tank.x_min + (np.arange(int(round(tank.length / dx))) + 0.5) * dx
    share = column_depth(xs, columns, np.zeros(columns.size, np.int8), columns.size, dx, h)
    depth = column_depth(xs, x[keep], kind[keep], int(keep.sum()), dx * dx, h)
    return depth / share + tank.floor_at(xs)


def single_valued(data: np.ndarray) -> np.ndarray:
    """The lab points less those at a repeated x: corners of a vertical step in a digitised line (the
    gate at t = 0), where the surface has no single height."""
    xs = data[:, 0]
    _, index, counts = np.unique(xs, return_index=True, return_counts=True)
    return data[np.isin(xs, xs[index[counts == 1]])]


def compare_run(run_dir: str | Path, data_dir: str | Path) -> list[dict]:
    """RMS difference [m] between the run's eta(x) and every lab profile, at the snapshot nearest each
    lab time; writes surface_comparison.csv/.json and a plot beside the run."""
    import h5py

    from .scene import Scene
    run_dir = Path(run_dir)
    info = json.loads((run_dir / "run_info.json").read_text())
    scene = Scene.from_dict(info["scene"])
    lab = lab_profiles(data_dir)
    rows, curves = [], []
    with h5py.File(run_dir / "particles.h5", "r") as h5:
        frames = h5["frames"]
        times = np.array([frames[name].attrs["time"] for name in frames])
        names = list(frames)
        for t, data in sorted(lab.items()):
            k = int(np.argmin(np.abs(times - t)))
            if abs(times[k] - t) > 0.5 * scene.output.interval + 1e-9:
                continue  # the run did not get there
            data = single_valued(data)
            order = np.argsort(data[:, 0])
            xs, eta_lab = data[order, 0], data[order, 1]
            inside = (xs >= scene.tank.x_min) & (xs <= scene.tank.x_max)
            xs, eta_lab = xs[inside], eta_lab[inside]
            eta = snapshot_elevation(frames[names[k]], xs, scene.dx, scene.tank)
            rms = float(np.sqrt(np.mean((eta - eta_lab) ** 2)))
            rows.append({"time": t, "snapshot_time": float(times[k]), "points": int(xs.size), "rms_m": rms,
                         "max_abs_m": float(np.abs(eta - eta_lab).max())})
            dense = np.linspace(scene.tank.x_min, scene.tank.x_max, 400)
            curves.append((t, xs, eta_lab, dense, snapshot_elevation(frames[names[k]], dense, scene.dx, scene.tank)))
    with open(run_dir / "surface_comparison.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=["time", "snapshot_time", "points", "rms_m", "max_abs_m"])
        writer.writeheader()
        writer.writerows(rows)
    (run_dir / "surface_comparison.json").write_text(json.dumps({"data": str(data_dir), "rows": rows}, indent=1))
    _plot(run_dir / "surface_comparison.png", curves, scene)
    return rows


def _plot(path: Path, curves, scene) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    count = max(len(curves), 1)
    cols = 3
    rows = int(np.ceil(count / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 2.6 * rows), squeeze=False, sharex=True, sharey=True)
    for ax, (t, xs, lab, dense, eta) in zip(axes.ravel(), curves):
        for zone in scene.porous.zones:
            x0, x1, z0, z1 = zone.bounds()
            ax.axvspan(x0, x1, color="0.9")
        ax.plot(dense, eta, "b-", lw=1, label="pisph")
        ax.plot(xs, lab, "ko", ms=3, label="laboratory")
        ax.set_title(f"t = {t:g} s", fontsize=9)
    for ax in axes.ravel()[len(curves):]:
        ax.axis("off")
    axes[0, 0].legend(fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("x [m]")
    for ax in axes[:, 0]:
        ax.set_ylabel("eta [m]")
    fig.suptitle(f"{scene.name}: free surface, pisph and laboratory (porous zones shaded)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
