"""What every benchmark's JSON records of where and when it was measured, and how fast the host was then.

This machine is a shared virtual host: the same run's wall time moves with the host's load within an hour
(docs/validation.md, "The cost of a step"). `probe` times two fixed pieces of work, a particle loop and a memory
copy, so that two benchmark runs can be told apart by the host's speed as well as by the code's.
"""
from __future__ import annotations

import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np


def stamp() -> dict[str, str]:
    """{"machine": host (CPUs, processor), "date_utc": now}."""
    return {"machine": f"{platform.node()} ({os.cpu_count()} CPUs, {platform.processor() or platform.machine()})",
            "date_utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime())}


def _lattice():
    """A fixed jittered lattice of 20 000 particles (a seeded 0.2 dx jitter, h = 1.3 dx) and its neighbour list."""
    from pisph.neighbours import build_neighbour_list
    dx, h = 0.005, 0.0065
    i, j = np.meshgrid(np.arange(200), np.arange(100), indexing="ij")
    jitter = np.random.default_rng(20261221).uniform(-0.2 * dx, 0.2 * dx, (2, i.size))
    x, z = i.ravel() * dx + jitter[0], j.ravel() * dx + jitter[1]
    return x, z, build_neighbour_list(x, z, 2.0 * h), h


def _pair_times(start: float | None, seconds: float, repeats: int) -> list[float]:
    """Seconds a pair of each call of pisph's summation density (`operators.predicted_density`) over `_lattice`:
    `repeats` calls, or as many as `seconds` holds from the wall-clock time `start` on (waited for)."""
    from pisph import operators
    from pisph.kernels import CUBIC_SPLINE
    x, z, nl, h = _lattice()
    mass = np.full(x.size, 1000.0 * 0.005 ** 2)
    kind = np.zeros(x.size, np.int8)
    call = lambda: operators.predicted_density(nl.offsets, nl.indices, x, z, mass, kind, h, CUBIC_SPLINE,  # noqa: E731
                                               x.size, 0.0)
    call()  # compiled (or read from the cache)
    times = []
    if start is not None:
        time.sleep(max(start - time.time(), 0.0))
    end = time.time() + seconds
    while len(times) < repeats or (start is not None and time.time() < end):
        t0 = time.perf_counter()
        call()
        times.append((time.perf_counter() - t0) / nl.indices.size)
    return times


def probe(repeats: int = 7) -> dict[str, float]:
    """The host's speed now: `pair_ns`, nanoseconds a pair of pisph's summation density over a fixed jittered
    lattice of 20 000 particles, the best of `repeats` calls; `pair_ns_two`, the same loop's median on two cores at
    once (this process and a second one, for a second), one value a core: a run on two ranks goes at the pace of
    the slower; `copy_gb_s`, GB/s of a 64 MB numpy copy (read and write counted)."""
    best = min(_pair_times(None, 0.0, repeats))
    start = time.time() + 3.0  # the second process's imports and cache reads done by then
    code = (f"import sys; sys.path[:0] = {[str(Path(__file__).parent), str(Path(__file__).parent.parent)]!r}; "
            f"import machine, numpy; print(numpy.median(machine._pair_times({start!r}, 1.0, 1)))")
    other = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    mine = float(np.median(_pair_times(start, 1.0, 1)))
    theirs = float(other.communicate()[0].split()[-1])
    source = np.ones(8 * 1024 * 1024)
    target = np.empty_like(source)
    copy = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        np.copyto(target, source)
        copy = min(copy, time.perf_counter() - t0)
    return {"pair_ns": round(1e9 * best, 3), "pair_ns_two": [round(1e9 * mine, 3), round(1e9 * theirs, 3)],
            "copy_gb_s": round(2 * source.nbytes / copy / 1e9, 2)}
