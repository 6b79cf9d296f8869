"""What sharing one BoomerAMG set-up over several solves saves: time per step, its AMG set-up and
Krylov parts, PPE solves per step and GMRES iterations per solve, for `solver.amg_reuse` values, on one rank.

    .venv/bin/python bench/amg_reuse.py [--reuse 10,20] [--steps 40] [--repeats 2] [--scenes a,b]
                                        [--json bench/amg_reuse.json]

Scenes: the still-water tank of bench/step_cost.py at 160 K particles (one solve a step),
`solitary_flat` and `dam_break` (two solves a step: the divergence-free one and the density
correction; the dam break is violent, its growing iterations trigger set-ups). A set-up is also made
after every spatial re-sort (every 20 steps): with one solve a step, any amg_reuse >= 20 is the same.
The values run one after the other, `--repeats` times over; each keeps its fastest repeat (the
iterations do not depend on the machine). A benchmark: it never fails on a time.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

import pisph  # noqa: E402
from step_cost import scene_for  # noqa: E402

SCENES = {
    "still_water_160k": lambda: scene_for(160000),
    "solitary_flat": lambda: pisph.load_case("solitary_flat"),
    "dam_break": lambda: pisph.load_case("dam_break"),
}


def measure(name: str, reuse: int, steps: int, warmup: int = 3) -> dict:
    sim = pisph.Simulation(SCENES[name]().with_overrides({"solver.amg_reuse": reuse}))
    for _ in range(warmup):
        sim.step()
    sim.timers.reset()
    t0 = time.perf_counter()
    for _ in range(steps):
        sim.step()
    total = time.perf_counter() - t0
    solves = sum(row["ppe_solves"] for row in sim.history[-steps:])
    iterations = sum(row["ppe_iterations"] for row in sim.history[-steps:])
    seconds = dict(sim.timers.seconds)
    sim.close()
    return {"scene": name, "amg_reuse": reuse, "ms_per_step": 1e3 * total / steps,
            "amg_setup_ms": 1e3 * seconds["amg_setup"] / steps, "krylov_ms": 1e3 * seconds["krylov_solve"] / steps,
            "solves_per_step": solves / steps, "iterations_per_solve": iterations / max(solves, 1)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reuse", default="10,20")
    parser.add_argument("--steps", type=int, default=40)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--scenes", default=",".join(SCENES))
    parser.add_argument("--json", default=str(HERE / "amg_reuse.json"))
    args = parser.parse_args()
    rows = []
    for name in args.scenes.split(","):
        best: dict[int, dict] = {}
        for _ in range(max(args.repeats, 1)):
            for reuse in (int(r) for r in args.reuse.split(",")):
                row = measure(name, reuse, args.steps)
                if reuse not in best or row["ms_per_step"] < best[reuse]["ms_per_step"]:
                    best[reuse] = row
        rows.extend(best.values())
    print(f"{'scene':>18} {'reuse':>5} {'ms/step':>8} {'AMG set-up':>10} {'Krylov':>8} {'solves/step':>11} "
          f"{'it/solve':>8}")
    for r in rows:
        print(f"{r['scene']:>18} {r['amg_reuse']:>5} {r['ms_per_step']:>8.1f} {r['amg_setup_ms']:>10.2f} "
              f"{r['krylov_ms']:>8.2f} {r['solves_per_step']:>11.2f} {r['iterations_per_solve']:>8.2f}")
    Path(args.json).write_text(json.dumps(rows, indent=2))
    print(f"written {args.json}")


if __name__ == "__main__":
    main()
