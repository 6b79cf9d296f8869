"""What every benchmark's JSON records of where and when it was measured, and how fast the host was then.

This machine is a shared virtual host: the same run's wall time moves with the host's load within an hour
(docs/validation.md, "The cost of a step"). `probe` times two fixed pieces of work, a particle loop and a memory
copy, so that two benchmark runs can be told apart by the host's speed as well as by the code's.
"""
from __future__ import annotations

import os
import platform
import time

import numpy as np


def stamp() -> dict[str, str]:
    """{"machine": host (CPUs, processor), "date_utc": now}."""
    return {"machine": f"{platform.node()} ({os.cpu_count()} CPUs, {platform.processor() or platform.machine()})",
            "date_utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime())}


def probe(repeats: int = 7) -> dict[str, float]:
    """The host's speed now, the best of `repeats`: `pair_ns`, nanoseconds a pair of pisph's summation density
    (`operators.predicted_density`) over a fixed jittered lattice of 20 000 particles (a seeded 0.2 dx jitter,
    h = 1.3 dx); `copy_gb_s`, GB/s of a 64 MB numpy copy (read and write counted)."""
    from pisph import operators
    from pisph.kernels import CUBIC_SPLINE
    from pisph.neighbours import build_neighbour_list

    dx, h = 0.005, 0.0065
    i, j = np.meshgrid(np.arange(200), np.arange(100), indexing="ij")
    jitter = np.random.default_rng(20261221).uniform(-0.2 * dx, 0.2 * dx, (2, i.size))
    x, z = i.ravel() * dx + jitter[0], j.ravel() * dx + jitter[1]
    nl = build_neighbour_list(x, z, 2.0 * h)
    mass = np.full(x.size, 1000.0 * dx * dx)
    kind = np.zeros(x.size, np.int8)
    best = np.inf
    for _ in range(repeats + 1):  # the first call compiles (or loads the cache)
        t0 = time.perf_counter()
        operators.predicted_density(nl.offsets, nl.indices, x, z, mass, kind, h, CUBIC_SPLINE, x.size, 0.0)
        best = min(best, time.perf_counter() - t0)
    source = np.ones(8 * 1024 * 1024)
    target = np.empty_like(source)
    copy = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        np.copyto(target, source)
        copy = min(copy, time.perf_counter() - t0)
    return {"pair_ns": round(1e9 * best / nl.indices.size, 3), "copy_gb_s": round(2 * source.nbytes / copy / 1e9, 2)}
