"""What a run writes, on rank 0 only, without halo particles:

- `particles.h5`: one group per snapshot, `/frames/NNNNNN`, with attribute `time`
  and datasets x, z, u, w, p, rho, kind, free_surface, gid, zone (sorted by gid);
  flushed after every snapshot so a run that fails keeps what it wrote; free_surface as 0/1 bytes;
  `/zeros` (the third coordinate ParaView wants).
- `particles.xmf`: the XDMF index of those frames (ParaView: File > Open, Xdmf Reader), rewritten
  through a temporary file at every snapshot, so it is valid after a kill.
- `timeseries.csv`: one row per step (time, dt, PPE solves and their GMRES iterations
  together, energies, volume, largest speed, surge front, wall penetration).
- instruments (when the scene has any), rewritten at every snapshot and at the end:
  `gauges.csv` (eta [m] per gauge), `probes.csv` (p and p - p_hydrostatic [Pa] per probe),
  `crest.csv` (max eta and its x), `crest_envelope.csv` (max over time of eta(x)),
  `profiles.csv` (u, w [m/s] along z per profile and time; with a case clock `requested_time` is on
  it), and the same arrays in `particles.h5` under `/instruments`, with the case clock
  (`/instruments/clock`); the windows' particles in `windows.h5` (`/NAME/NNNNNN` a frame, attribute time).
- `summary.json`: totals at the end (or at the failure, with its message).
- `run_info.json`: command, scene, versions, rank count, PETSc options.

`read_table` reads the CSV tables back (plots, studies).
"""
from __future__ import annotations

import csv
import json
import os
import sys
from pathlib import Path
from typing import Any

import numpy as np

from .errors import SceneError
from .particles import FIELDS

FIELD_TYPES = {name: dtype for name, (dtype, _) in FIELDS.items()}
SNAPSHOT_FIELDS = ("x", "z", "u", "w", "p", "rho", "kind", "free_surface", "gid", "zone")
SERIES_COLUMNS = ("step", "time", "dt", "ppe_solves", "ppe_iterations", "kinetic_energy", "potential_energy",
                  "volume", "max_speed", "front_x", "wall_penetration")


EARLIER_RUN = ("summary.json", "particles.h5", "run_info.json")  # a folder holding any of these holds a run


def directory_problem(directory: Path, overwrite: bool) -> str | None:
    """Why `directory` cannot take a run's output (one line), or None: it is (or is under) a file, cannot
    be made or written, or holds an earlier run and `overwrite` is not set."""
    if directory.exists() and not directory.is_dir():
        return f"output folder {directory}: a file of that name is in the way"
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        return f"output folder {directory} cannot be made: {exc.strerror or exc}"
    earlier = [name for name in EARLIER_RUN if (directory / name).exists()]
    if earlier and not overwrite:
        return (f"output folder {directory} holds an earlier run ({', '.join(earlier)}); pass --overwrite to "
                f"replace it, or another --out")
    probe = directory / ".pisph-write-test"
    try:
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        return f"output folder {directory} cannot be written: {exc.strerror or exc}"
    return None


def _xdmf_item(name: str, count: int, frame_path: str) -> str:
    """The XDMF DataItem of snapshot dataset `name` (free_surface is stored as 0/1 bytes)."""
    dtype = np.dtype(FIELD_TYPES[name])
    kind = "Float" if dtype.kind == "f" else ("UChar" if dtype == np.bool_ else "Int")
    size = 1 if dtype == np.bool_ else dtype.itemsize
    return (f'<DataItem Dimensions="{count}" NumberType="{kind}" Precision="{size}" Format="HDF">'
            f'{frame_path}/{name}</DataItem>')


class OutputWriter:
    def __init__(self, directory: str | Path, decomposition, overwrite: bool = False, resume: dict | None = None) -> None:
        self.directory = Path(directory)
        self.decomposition = decomposition
        self.root = decomposition.rank == 0
        self._h5 = None
        self._series = None
        self._writer = None
        self.frames = 0
        self._xdmf_frames: list[tuple[int, float, int]] = []  # (frame, time, particles) for particles.xmf
        problem = directory_problem(self.directory, overwrite) if self.root else None
        problem = decomposition.agree_on_failure(problem)  # every rank refuses, none hangs
        if problem:
            raise SceneError(problem)
        if resume is not None:  # a restart: the frames after the checkpoint go, the rest stays
            self.frames, self._xdmf_frames = resume["frames"], list(resume["xdmf_frames"])
        if self.root:
            import h5py
            self._h5 = h5py.File(self.directory / "particles.h5", "a" if resume is not None else "w")
            if resume is not None:
                for name in [name for name in self._h5.get("frames", {}) if int(name) >= self.frames]:
                    del self._h5[f"frames/{name}"]
                self._write_xdmf()
            self._series = open(self.directory / "timeseries.csv", "w", newline="")
            self._writer = csv.writer(self._series)
            self._writer.writerow(SERIES_COLUMNS)

    def state(self) -> dict:
        """The frames written so far (`checkpoint.py`)."""
        return {"frames": self.frames, "xdmf_frames": list(self._xdmf_frames)}

    def rewrite_series(self, history: list[dict[str, float]]) -> None:
        """timeseries.csv from a restart's history (the rows of the killed run past its checkpoint go)."""
        for row in history:
            self.series_row(row)
        if self.root:
            self._series.flush()

    def write_run_info(self, scene_dict: dict[str, Any], extra: dict[str, Any]) -> None:
        if not self.root:
            return
        import h5py
        import numba
        from petsc4py import PETSc
        info = {
            "command": sys.argv,
            "ranks": self.decomposition.size,
            "scene": scene_dict,
            "versions": {"python": sys.version.split()[0], "numpy": np.__version__, "numba": numba.__version__,
                         "h5py": h5py.__version__, "petsc": ".".join(map(str, PETSc.Sys.getVersion()))},
            "petsc_options": PETSc.Options().getAll(),
            **extra,
        }
        (self.directory / "run_info.json").write_text(json.dumps(info, indent=2, default=str))
        self._h5.attrs["scene"] = json.dumps(scene_dict)

    def snapshot(self, time: float, step: int, owned: dict[str, np.ndarray]) -> None:
        """Write one frame; `owned` holds this rank's owned particles (collective)."""
        data = self.decomposition.gather({name: owned[name] for name in SNAPSHOT_FIELDS})
        if not self.root:
            return
        order = np.argsort(data["gid"], kind="stable")
        group = self._h5.create_group(f"frames/{self.frames:06d}")
        group.attrs["time"] = time
        group.attrs["step"] = step
        for name in SNAPSHOT_FIELDS:
            values = data[name][order]
            group.create_dataset(name, data=values.astype(np.uint8) if values.dtype == np.bool_ else values,
                                 compression="gzip", compression_opts=1)
        count = int(order.size)
        if "zeros" not in self._h5 or self._h5["zeros"].shape[0] != count:
            if "zeros" in self._h5:
                del self._h5["zeros"]
            self._h5.create_dataset("zeros", data=np.zeros(count), compression="gzip", compression_opts=1)
        self._h5.flush()
        self._series.flush()
        self._xdmf_frames.append((self.frames, float(time), count))
        self._write_xdmf()
        self.frames += 1

    def _write_xdmf(self) -> None:
        """`particles.xmf`: the frames as a temporal collection of point sets (ParaView's Xdmf reader); x
        as X, z as Y, so the 2-D flume lies in ParaView's x-y plane. Written whole to a temporary name and
        renamed, so a killed run leaves a valid index of the frames it wrote."""
        grids = []
        for frame, time, count in self._xdmf_frames:
            path = f"particles.h5:/frames/{frame:06d}"
            item = {name: _xdmf_item(name, count, path) for name in SNAPSHOT_FIELDS}
            attributes = "".join(f'<Attribute Name="{name}" AttributeType="Scalar" Center="Node">{item[name]}'
                                 f'</Attribute>' for name in SNAPSHOT_FIELDS if name not in ("x", "z"))
            grids.append(f'<Grid Name="frame{frame:06d}" GridType="Uniform"><Time Value="{time!r}"/>'
                         f'<Topology TopologyType="Polyvertex" NumberOfElements="{count}"/>'
                         f'<Geometry GeometryType="X_Y_Z">{item["x"]}{item["z"]}'
                         f'<DataItem Dimensions="{count}" NumberType="Float" Precision="8" Format="HDF">'
                         f'particles.h5:/zeros</DataItem></Geometry>{attributes}</Grid>')
        text = ('<?xml version="1.0" ?>\n<Xdmf Version="3.0"><Domain>'
                '<Grid Name="particles" GridType="Collection" CollectionType="Temporal">'
                + "\n".join(grids) + "</Grid></Domain></Xdmf>\n")
        temporary = self.directory / "particles.xmf.tmp"
        temporary.write_text(text)
        os.replace(temporary, self.directory / "particles.xmf")

    def instruments(self, records: dict) -> None:
        """Write what the instruments read so far (rank 0; `records` from `InstrumentSet.records`)."""
        if not self.root:
            return
        time = records["time"]
        gauges, probes = records["gauges"], records["probes"]
        if gauges:
            self._table("gauges.csv", ["time", *gauges], [time, *gauges.values()])
        if probes:
            names = [f"{name}_{part}" for name in probes for part in ("p", "p_dynamic")]
            self._table("probes.csv", ["time", *names], [time, *(v[:, k] for v in probes.values() for k in (0, 1))])
        crest = records.get("crest")
        if crest is not None:
            self._table("crest.csv", ["time", "eta_max", "x_of_max"], [time, crest["eta_max"], crest["x_of_max"]])
            self._table("crest_envelope.csv", ["x", "eta_max"], [crest["x"], crest["envelope"]])
        rows = [(name, rec["requested_time"], rec["time"], z, u, w)
                for name, recs in records["profiles"].items() for rec in recs
                for z, u, w in zip(rec["z"], rec["u"], rec["w"])]
        if records["profiles"]:
            self._table("profiles.csv", ["name", "requested_time", "time", "z", "u", "w"], list(zip(*rows)))
        if "instruments" in self._h5:
            del self._h5["instruments"]
        group = self._h5.create_group("instruments")
        group.create_dataset("time", data=time)
        for name, values in gauges.items():
            group.create_dataset(f"gauges/{name}", data=values)
        for name, values in probes.items():
            group.create_dataset(f"probes/{name}/p", data=values[:, 0])
            group.create_dataset(f"probes/{name}/p_dynamic", data=values[:, 1])
        if crest is not None:
            for key, values in crest.items():
                group.create_dataset(f"crest/{key}", data=values)
        for name, recs in records["profiles"].items():
            for k, rec in enumerate(recs):
                sub = group.create_group(f"profiles/{name}/{k:03d}")
                sub.attrs["time"], sub.attrs["requested_time"] = rec["time"], rec["requested_time"]
                for key in ("z", "u", "w", "fluid_weight"):
                    sub.create_dataset(key, data=rec[key])
        if any(records.get("windows", {}).values()):
            self._windows(records["windows"])
        clock = records.get("clock")
        if clock is not None:
            sub = group.create_group("clock")
            sub.create_dataset("eta", data=clock["eta"])
            for key in ("crest_at", "time"):
                sub.attrs[key] = clock[key]
            sub.attrs["crest_passage"] = np.nan if clock["crest_passage"] is None else clock["crest_passage"]
        self._h5.flush()

    def _windows(self, windows: dict) -> None:
        """windows.h5, /NAME/NNNNNN per frame (attribute time), written whole to a temporary file and renamed:
        rewriting frames inside particles.h5 at every snapshot left its space behind (HDF5 does not reclaim it)."""
        import h5py
        temporary = self.directory / "windows.h5.tmp"
        with h5py.File(temporary, "w") as h5:
            for name, frames in windows.items():
                for k, frame in enumerate(frames):
                    sub = h5.create_group(f"{name}/{k:06d}")
                    sub.attrs["time"] = frame["time"]
                    for key, values in frame.items():
                        if key != "time":
                            sub.create_dataset(key, data=values)
        os.replace(temporary, self.directory / "windows.h5")

    def _table(self, filename: str, header: list[str], columns: list[np.ndarray]) -> None:
        temporary = self.directory / (filename + ".tmp")  # renamed when whole: a kill leaves the last one
        with open(temporary, "w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(header)
            writer.writerows(zip(*(np.asarray(c).tolist() for c in columns)))
        os.replace(temporary, self.directory / filename)

    def series_row(self, row: dict[str, float]) -> None:
        if self.root:
            self._writer.writerow([row[c] for c in SERIES_COLUMNS])

    def finish(self, summary: dict[str, Any]) -> None:
        if not self.root:
            return
        (self.directory / "summary.json").write_text(json.dumps(summary, indent=2, default=float))
        self.close()

    def close(self) -> None:
        if self._h5 is not None:
            self._h5.close()
            self._h5 = None
        if self._series is not None:
            self._series.close()
            self._series = None


def read_table(path: str | Path, text: tuple[str, ...] = (),
               required: bool = False) -> dict[str, np.ndarray] | None:
    """The columns of a CSV table a run wrote, by header name: the columns named in `text` as strings (a
    profile's name), the others as floats; None when the file is missing or has no row (`required`: a
    FileNotFoundError naming the file)."""
    path = Path(path)
    rows = []
    if path.is_file():
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
    if len(rows) < 2:
        if required:
            raise FileNotFoundError(f"{path}: no such table, or no row in it")
        return None
    body = np.array(rows[1:], dtype=str)
    columns = {}
    for k, name in enumerate(rows[0]):
        columns[name] = body[:, k] if name in text else body[:, k].astype(float)
    return columns
