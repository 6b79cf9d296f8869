"""Time per step on one rank, split by stage, for still-water tanks of about 10 K, 40 K and 160 K particles.

    .venv/bin/python bench/step_cost.py [--steps N] [--sizes 10000,40000,160000] [--json bench/step_cost.json]

Each size runs a few warm-up steps (numba compilation, first AMG set-up), then N timed
steps. The tank is twice as long as deep; the scene is the still_water case rescaled.
Prints a table and writes JSON. This is a benchmark, not a test: it never fails on a time.
"""
from __future__ import annotations

import argparse
import json
import math
import platform
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import pisph  # noqa: E402
from pisph.profiling import STAGES  # noqa: E402


def scene_for(n_fluid: int, dx: float = 0.01, aspect: float = 2.0) -> pisph.Scene:
    """Still water of n_fluid particles, `aspect` times as long as deep, at spacing dx."""
    depth_cells = max(int(round(math.sqrt(n_fluid / aspect))), 8)
    depth, length = depth_cells * dx, round(aspect * depth_cells) * dx
    return pisph.load_case("still_water", dx=dx, **{"tank.length": length, "tank.height": 1.2 * depth,
                                                    "fluid": [{"x_min": 0.0, "x_max": length, "z_min": 0.0,
                                                               "z_max": depth}]})


def measure(n_fluid: int, steps: int, warmup: int) -> dict:
    sim = pisph.Simulation(scene_for(n_fluid))
    for _ in range(warmup):
        sim.step()
    sim.timers.reset()
    iterations = []
    t0 = time.perf_counter()
    for _ in range(steps):
        sim.step()
        iterations.append(sim.ppe_iterations)
    total = time.perf_counter() - t0
    split = {name: 1e3 * sim.timers.seconds[name] / steps for name in STAGES}
    split["other"] += 1e3 * total / steps - sum(split.values())  # what the stage timers did not see
    n_total = len(sim.particles)
    sim.close()
    return {"n_fluid": int(sim.diagnostics()["n_fluid"]), "n_particles": n_total, "steps": steps,
            "ms_per_step": 1e3 * total / steps, "split_ms": split,
            "us_per_particle_step": 1e6 * total / steps / n_total,
            "mean_gmres_iterations": sum(iterations) / len(iterations)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--warmup", type=int, default=3)
    parser.add_argument("--sizes", default="10000,40000,160000")
    parser.add_argument("--json", default=str(Path(__file__).with_suffix(".json")))
    args = parser.parse_args()
    rows = [measure(int(n), args.steps, args.warmup) for n in args.sizes.split(",")]
    header = f"{'fluid':>8} {'all':>8} {'ms/step':>8} " + " ".join(f"{s[:10]:>10}" for s in STAGES) + \
             f" {'us/p-step':>9} {'GMRES it':>8}"
    print(header)
    for r in rows:
        print(f"{r['n_fluid']:>8} {r['n_particles']:>8} {r['ms_per_step']:>8.1f} " +
              " ".join(f"{r['split_ms'][s]:>10.2f}" for s in STAGES) +
              f" {r['us_per_particle_step']:>9.3f} {r['mean_gmres_iterations']:>8.1f}")
    Path(args.json).write_text(json.dumps({"machine": platform.node(), "python": platform.python_version(),
                                           "rows": rows}, indent=2))
    print(f"written {args.json}")


if __name__ == "__main__":
    main()
