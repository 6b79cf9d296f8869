"""Checkpoints of a run and the restart from one (`python -m pisph case NAME --restart DIR`).

`DIR/checkpoint.h5` holds the complete state a step reads: every owned particle with every field of
`particles.FIELDS`, in each rank's order, with the rank counts and the slab cuts; and, pickled, the
simulation's clock and counters (time, step, dt, the per-step history, the PPE counters, the next
snapshot), the moving bodies, the instruments' buffers and the output writer's frame list. It is written
to a temporary name and renamed, so a kill leaves the previous checkpoint whole.

At a checkpoint the PPE solver starts afresh (a new KSP, a new AMG hierarchy at the next solve) in the
run that goes on, as it must in a run restarted from it: on the same number of ranks the restarted run
then repeats the uninterrupted one bit for bit. On another number of ranks the particles are cut into
new slabs, and the runs differ by the PPE tolerance.

A restart refuses a checkpoint of another pisph version or of another scene (any key but `t_end` and
`output.*`), naming the difference.
"""
from __future__ import annotations

import json
import os
import pickle
from importlib import metadata
from pathlib import Path

import numpy as np

from .errors import SceneError
from .particles import FIELDS, Particles

FILENAME = "checkpoint.h5"
FREE_KEYS = ("t_end", "output")  # a restart may change these (run on further, checkpoint or write elsewhere)


def pisph_version() -> str:
    try:
        return metadata.version("pisph")
    except metadata.PackageNotFoundError:
        return "unknown"


def write(sim, directory: Path) -> Path:
    """Write the checkpoint of `sim` into `directory` (collective; rank 0 writes)."""
    import h5py
    decomposition = sim.decomposition
    owned = {name: array[:sim.n_owned] for name, array in sim.particles.arrays().items()}
    counts = decomposition.allgather(sim.n_owned)
    data = decomposition.gather(owned)
    state = pickle.dumps(sim.checkpoint_state())
    path = directory / FILENAME
    if decomposition.rank == 0:
        temporary = directory / (FILENAME + ".tmp")
        with h5py.File(temporary, "w") as h5:
            h5.attrs["version"] = pisph_version()
            h5.attrs["scene"] = json.dumps(sim.scene.to_dict(), default=str)
            h5.attrs["ranks"] = decomposition.size
            h5.attrs["time"] = sim.time
            h5.attrs["step"] = sim.step_count
            h5.create_dataset("counts", data=np.array(counts, np.int64))
            h5.create_dataset("cuts", data=decomposition.cuts)
            for name in FIELDS:
                h5.create_dataset(f"particles/{name}", data=data[name])
            h5.create_dataset("state", data=np.void(state))
        os.replace(temporary, path)
    sim.projection.solver.reset()  # as a restarted run's solver starts
    return path


def _differences(saved: dict, current: dict, prefix: str = "") -> list[str]:
    keys = []
    for key in sorted(set(saved) | set(current)):
        if not prefix and key in FREE_KEYS:
            continue
        a, b = saved.get(key), current.get(key)
        if isinstance(a, dict) and isinstance(b, dict):
            keys += _differences(a, b, f"{prefix}{key}.")
        elif a != b:
            keys.append(f"{prefix}{key} ({a!r} there, {b!r} here)")
    return keys


def read(directory: Path, scene, decomposition) -> tuple[Particles, np.ndarray | None, dict]:
    """(this rank's particles, the slab cuts if the rank count is the checkpoint's, the state) of the
    checkpoint in `directory` for `scene`; a SceneError on every rank if it cannot be used."""
    import h5py
    path = directory / FILENAME
    problem, payload = None, None
    if decomposition.rank == 0:
        if not path.is_file():
            problem = f"--restart {directory}: no {FILENAME} there (was the run made with output.checkpoint_interval?)"
        else:
            with h5py.File(path, "r") as h5:
                version = h5.attrs["version"]
                if version != pisph_version():
                    problem = f"--restart {directory}: the checkpoint is of pisph {version}, this is {pisph_version()}"
                else:
                    saved = json.loads(h5.attrs["scene"])
                    current = json.loads(json.dumps(scene.to_dict(), default=str))
                    differs = _differences(saved, current)
                    missing = [name for name in FIELDS if f"particles/{name}" not in h5]
                    if differs:
                        problem = (f"--restart {directory}: the checkpoint is of another scene: "
                                   f"{'; '.join(differs[:3])}{' ...' if len(differs) > 3 else ''}")
                    elif missing:
                        problem = f"--restart {directory}: the checkpoint has no particle field {', '.join(missing)}"
                    else:
                        payload = {"counts": h5["counts"][()], "cuts": h5["cuts"][()],
                                   "particles": {name: h5[f"particles/{name}"][()] for name in FIELDS},
                                   "state": pickle.loads(h5["state"][()].tobytes())}
    problem = decomposition.agree_on_failure(problem)
    if problem:
        raise SceneError(problem)
    payload = payload if decomposition.serial else decomposition.comm.bcast(payload, root=0)
    counts = payload["counts"]
    everything = Particles(**payload["particles"])
    if counts.size == decomposition.size:  # the same slabs, each rank its own particles in their order
        start = int(counts[:decomposition.rank].sum())
        mine = np.arange(start, start + int(counts[decomposition.rank]))
        return everything.take(mine), payload["cuts"], payload["state"]
    return decomposition.distribute(everything), None, payload["state"]
