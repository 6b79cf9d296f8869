"""How far a run is, on rank 0: a progress bar (tqdm) when stderr is a terminal, otherwise a log line every
`every` seconds of wall time; nothing with `quiet`.

Each report gives the simulated time against t_end, the step, dt, the PPE iterations of the last step and
the time left at the pace so far.
"""
from __future__ import annotations

import logging
import sys
from time import perf_counter

log = logging.getLogger("pisph")


class Progress:
    def __init__(self, t_end: float, rank: int = 0, quiet: bool = False, every: float = 10.0,
                 terminal: bool | None = None) -> None:
        self.t_end = t_end
        self.active = rank == 0 and not quiet
        self.every = every
        self._bar = None
        self._start = perf_counter()
        self._last = self._start
        self._t0 = None
        if self.active and (sys.stderr.isatty() if terminal is None else terminal):
            from tqdm import tqdm
            self._bar = tqdm(total=t_end, unit="s sim", file=sys.stderr, dynamic_ncols=True,
                             bar_format="{l_bar}{bar}| {n:.3g}/{total:.3g} s [{elapsed}<{remaining}{postfix}]")

    def update(self, time: float, step: int, dt: float, iterations: int) -> None:
        if not self.active:
            return
        if self._t0 is None:
            self._t0 = time - dt  # where this run (or restart) began
        if self._bar is not None:
            self._bar.n = min(time, self.t_end)
            self._bar.set_postfix_str(f"step {step}, dt {dt:.3g} s, PPE {iterations} it", refresh=False)
            self._bar.refresh()
            return
        now = perf_counter()
        if now - self._last < self.every and time < self.t_end:
            return
        self._last = now
        log.info("t = %.4g / %.4g s (%.0f %%), step %d, dt %.3g s, PPE %d it; %s elapsed, %s left", time,
                 self.t_end, 100.0 * time / self.t_end, step, dt, iterations, _clock(now - self._start),
                 _clock(self.remaining(time, now)))

    def remaining(self, time: float, now: float) -> float:
        done = time - (self._t0 or 0.0)
        return (now - self._start) * (self.t_end - time) / done if done > 0 else float("nan")

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def _clock(seconds: float) -> str:
    if seconds != seconds:  # nan
        return "?"
    seconds = int(round(seconds))
    return f"{seconds // 3600}:{seconds // 60 % 60:02d}:{seconds % 60:02d}" if seconds >= 3600 else \
        f"{seconds // 60}:{seconds % 60:02d}"
