"""Where a breakwater step's time goes, kernel by kernel: every compiled (numba) loop the step calls from Python,
timed, on one rank.

    .venv/bin/python bench/kernel_cost.py [--dx 0.01] [--t-start 3.0] [--steps 60]
                                          [--json bench/kernel_cost.json]

Runs the breakwater to --t-start (the wave before the block at the default), then times --steps steps with
each compiled loop wrapped by a timer; the rest of a step (PETSc's set-up and solve, numpy, Python) is the
difference to the step's wall time. Prints a table and writes JSON. A benchmark, not a test.
"""
from __future__ import annotations

import argparse
import collections
import json
import sys
import time
from pathlib import Path

from compiled import wrap_compiled
from machine import stamp

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))



def _timer(totals: collections.Counter, calls: collections.Counter):
    """A wrapper factory for `compiled.wrap_compiled`: each call of a loop timed into totals and counted in calls."""
    def make(function):
        name = function.__name__

        def call(*args, **kwargs):
            t0 = time.perf_counter()
            result = function(*args, **kwargs)
            totals[name] += time.perf_counter() - t0
            calls[name] += 1
            return result
        return call
    return make


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dx", type=float, default=0.01)
    parser.add_argument("--t-start", type=float, default=3.0)
    parser.add_argument("--steps", type=int, default=60)
    parser.add_argument("--json", default=str(ROOT / "bench" / "kernel_cost.json"))
    args = parser.parse_args()
    import pisph
    from pisph.studies import breakwater_at
    sim = pisph.Simulation(pisph.load_case("breakwater", t_end=args.t_start + 10.0, **breakwater_at(args.dx)))
    sim.run(t_end=args.t_start)
    totals, calls = collections.Counter(), collections.Counter()
    wrap_compiled(_timer(totals, calls))
    t0 = time.perf_counter()
    for _ in range(args.steps):
        sim.step()
    wall = time.perf_counter() - t0
    per_step = {name: 1e3 * seconds / args.steps for name, seconds in totals.most_common()}
    step_ms = 1e3 * wall / args.steps
    print(f"breakwater dx = {args.dx} m, {sim.n_owned} particles, {args.steps} steps from t = {args.t_start} s: "
          f"{step_ms:.1f} ms a step")
    print(f"{'compiled loop':32s} {'ms/step':>8s} {'calls/step':>10s}")
    for name, ms in per_step.items():
        print(f"{name:32s} {ms:8.2f} {calls[name] / args.steps:10.1f}")
    rest = step_ms - sum(per_step.values())
    print(f"{'(everything else)':32s} {rest:8.2f}")
    result = {**stamp(), "dx": args.dx, "t_start": args.t_start,
              "steps": args.steps, "particles": sim.n_owned, "step_ms": step_ms, "loops_ms_per_step": per_step,
              "calls_per_step": {name: calls[name] / args.steps for name in per_step}, "rest_ms_per_step": rest}
    Path(args.json).write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
