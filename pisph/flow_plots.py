"""Pictures of the flow around a structure, from a finished run's `particles.h5` (matplotlib, no display).

- `profiles_u.png`, `profiles_w.png`: at every requested profile time a panel with each section's u(z) (w(z))
  drawn at its section, x + s u (s m per m/s, the same on every panel), over the porous zones and blocks
  of the scene (the layout of a PIV figure);
- `window_NAME_tT.png`: for every requested profile time, the window's frame nearest it (`windows.h5`; its
  own time in the title): particles coloured by pressure, velocity arrows, the zones' outlines.

Times are on the case clock when the scene has one (the profile's requested times).
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .particles import FLUID

ARROWS = 250  # velocity arrows in a window picture
ARROW_LENGTH = 0.03  # m, the fastest one


def _outlines(scene: dict) -> list[np.ndarray]:
    """Closed outlines (k x 2) of the scene's porous zones and solid blocks, from its dictionary."""
    shapes = []
    for region in [*(scene.get("porous") or {}).get("zones", []), *scene.get("blocks", [])]:
        if region.get("vertices"):
            v = np.asarray(region["vertices"], float)
        else:
            v = np.array([[region["x_min"], region["z_min"]], [region["x_max"], region["z_min"]],
                          [region["x_max"], region["z_max"]], [region["x_min"], region["z_max"]]], float)
        shapes.append(np.vstack([v, v[:1]]))
    return shapes


def _profiles(group) -> dict[float, list]:
    """requested time -> [(profile name, its HDF5 group with z, u, w)] over the sections (NaN where dry)."""
    by_time: dict[float, list] = {}
    for name in group:
        for key in group[name]:
            rec = group[name][key]
            t = round(float(rec.attrs["requested_time"]), 9)
            by_time.setdefault(t, []).append((name, rec))
    return by_time


def plot_flow(directory: str | Path, plt) -> list[Path]:
    """The pictures of the module docstring for the run in `directory` (those its instruments allow)."""
    import h5py

    directory = Path(directory)
    path = directory / "particles.h5"
    if not path.is_file():
        return []
    written = []
    with h5py.File(path, "r") as h5:
        scene = json.loads(h5.attrs["scene"]) if "scene" in h5.attrs else {}
        if "instruments" not in h5:
            return []
        group = h5["instruments"]
        sections = {pf["name"]: pf["x"] for pf in (scene.get("instruments") or {}).get("profiles", [])}
        outlines = _outlines(scene)
        times = []
        if "profiles" in group and sections:
            by_time = _profiles(group["profiles"])
            times = sorted(by_time)
            for component in ("u", "w"):
                written.append(_profile_figure(plt, by_time, sections, outlines, component,
                                               directory / f"profiles_{component}.png"))
        offset = _clock_offset(group)
    if (directory / "windows.h5").is_file() and times:
        with h5py.File(directory / "windows.h5", "r") as windows:
            for name in windows:
                frames = windows[name]
                keys = list(frames)
                frame_times = np.array([frames[k].attrs["time"] for k in keys])
                for t in times if frame_times.size else ():
                    k = int(np.argmin(np.abs(frame_times - (t + offset))))
                    written.append(_window_figure(plt, frames[keys[k]], outlines, t, frame_times[k] - offset,
                                                  directory / f"window_{name}_t{t:.2f}.png"))
    return written


def _clock_offset(group) -> float:
    """Simulated time less case-clock time (0 without a clock or before the crest passed)."""
    if "clock" not in group:
        return 0.0
    attrs = group["clock"].attrs
    passage = float(attrs["crest_passage"])
    return passage - float(attrs["time"]) if np.isfinite(passage) else 0.0


def _profile_figure(plt, by_time, sections, outlines, component, path: Path) -> Path:
    times = sorted(by_time)
    fig, axes = plt.subplots(len(times), 1, figsize=(9, 2.2 * len(times)), sharex=True, squeeze=False)
    xs = sorted(sections.values())
    spacing = min(np.diff(xs)) if len(xs) > 1 else 0.05
    peak = max((np.nanmax(np.abs(rec[component][()])) for t in times for _, rec in by_time[t]), default=1.0)
    scale = 0.9 * spacing / peak if peak > 0 else 1.0  # the largest value spans 0.9 of the closest sections
    for ax, t in zip(axes[:, 0], times):
        for outline in outlines:
            ax.fill(outline[:, 0], outline[:, 1], color="0.85", zorder=0)
        for name, rec in by_time[t]:
            x = sections.get(name)
            if x is None:
                continue
            z, value = rec["z"][()], rec[component][()]
            ax.axvline(x, color="0.6", lw=0.5)
            ax.plot(x + scale * value, z, lw=1.2, color="C0")
        ax.set_ylabel("z [m]")
        ax.set_title(f"{component}(z) at t = {t:.2f} s ({scale:.3g} m per m/s)", fontsize=9)
    axes[-1, 0].set_xlabel("x [m]")
    return _save(plt, fig, path)


def _window_figure(plt, frame, outlines, t: float, frame_t: float, path: Path) -> Path:
    x, z, u, w, p, kind = (frame[key][()] for key in ("x", "z", "u", "w", "p", "kind"))
    fluid = kind == FLUID
    fig, ax = plt.subplots(figsize=(9, 4))
    points = ax.scatter(x[fluid], z[fluid], c=p[fluid], s=4, cmap="viridis", lw=0)
    ax.scatter(x[~fluid], z[~fluid], s=3, color="0.4", lw=0)
    pick = np.flatnonzero(fluid)[::max(1, int(fluid.sum()) // ARROWS)]
    speed = float(np.max(np.hypot(u[pick], w[pick]))) if pick.size else 0.0
    scale = speed / ARROW_LENGTH if speed > 0 else 1.0  # the fastest arrow ARROW_LENGTH m long
    ax.quiver(x[pick], z[pick], u[pick], w[pick], angles="xy", scale_units="xy", scale=scale, width=0.0025)
    for outline in outlines:
        ax.plot(outline[:, 0], outline[:, 1], color="r", lw=1.0)
    ax.set_xlim(x.min(), x.max())
    ax.set_ylim(0.0, z.max() + ARROW_LENGTH)
    fig.colorbar(points, ax=ax, label="p [Pa]")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.set_title(f"t = {t:.2f} s (frame at {frame_t:.3f} s); the longest arrow {speed:.2f} m/s", fontsize=9)
    return _save(plt, fig, path)


def _save(plt, fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
