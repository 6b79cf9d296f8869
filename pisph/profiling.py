"""Stage timing: wall-clock accumulators plus PETSc log events, so `-log_view` shows our stages."""
from __future__ import annotations

from contextlib import contextmanager
from time import perf_counter

from petsc4py import PETSc

STAGES = ("neighbours", "halo_exchange", "migration", "operators", "ppe_assembly", "amg_setup", "krylov_solve",
          "instruments", "other")


class StageTimers:
    def __init__(self) -> None:
        self.seconds = {name: 0.0 for name in STAGES}
        self._events = {name: PETSc.Log.Event(f"pisph_{name}") for name in STAGES}

    @contextmanager
    def stage(self, name: str):
        event = self._events[name]
        event.begin()
        t0 = perf_counter()
        try:
            yield
        finally:
            self.seconds[name] += perf_counter() - t0
            event.end()

    def add(self, name: str, seconds: float) -> None:
        self.seconds[name] += seconds

    def reset(self) -> None:
        for name in self.seconds:
            self.seconds[name] = 0.0
