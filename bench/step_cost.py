"""Time per step on one rank, split by stage: the cases users run side by side, and still-water tanks of
about 10 K, 40 K and 160 K particles.

    .venv/bin/python bench/step_cost.py [--steps N] [--warmup N] [--cases all|none|NAME,...]
                                        [--rounds N] [--sizes 10000,40000,160000|none] [--json bench/step_cost.json]

Cases (`CASES`, about 20 K fluid particles; the dam break 12.8 K at 80 across): still water under the paper's scheme (the reference every ratio is taken against, in
the same run) and under the default scheme, the flume (`solitary_flat`, its wave being made) and the
dam break (the 2:1 column) under the default scheme and under `impact`, Case I (`porous_bed`) and the same
scene with its bed as clear water (the porous stages' cost). Each
runs `warmup` steps (numba compilation, the first AMG set-up, the flow getting under way), then `rounds`
rounds of `steps` timed steps, the cases in turn; each case's best round is reported, and beside it the median over
the rounds of the case's time over the reference's in the same round (the host's speed moves by half within a
minute here: the best rounds of two cases may come from different speeds, a round's pair from nearly one). Sizes: the still_water case rescaled, twice as long as deep. Prints a table and writes
JSON. This is a benchmark, not a test: it never fails on a time.
"""
from __future__ import annotations

import argparse
import json
import math
import platform
import statistics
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


CASES = {  # name -> scene
    "still_water/gui2015": lambda: pisph.load_case("still_water", scheme="gui2015", dx=0.005),  # 20 K fluid
    "still_water/pisph": lambda: pisph.load_case("still_water", scheme="pisph", dx=0.005),
    "solitary_flat/pisph": lambda: pisph.load_case("solitary_flat", scheme="pisph"),  # 20 K fluid
    "dam_break/pisph": lambda: pisph.load_case("dam_break", scheme="pisph", dx=0.146 / 80),  # 12.8 K fluid
    "dam_break/impact": lambda: pisph.load_case("dam_break", scheme="impact", dx=0.146 / 80),
    # Case I (22 K fluid) and the same scene with its bed as clear water: what the porous stages cost
    "porous_bed/pisph": lambda: pisph.load_case("porous_bed"),
    "porous_bed_no_zones/pisph": lambda: pisph.load_case("porous_bed", **{"porous.zones": []}),
}
REFERENCE = "still_water/gui2015"


def _timed(sim, steps: int) -> dict:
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
    return {"n_particles": n_total, "steps": steps, "t_start": sim.time, "ms_per_step": 1e3 * total / steps,
            "split_ms": split, "us_per_particle_step": 1e6 * total / steps / n_total,
            "mean_gmres_iterations": sum(iterations) / len(iterations)}


def measure(scenes: dict[str, pisph.Scene], steps: int, warmup: int, rounds: int) -> list[dict]:
    """Each scene warmed up, then `rounds` rounds in which every scene runs `steps` timed steps in turn (the
    host's speed drifts over minutes: interleaving puts every case under the same drift); per case the
    round with the least time per particle-step, and the time of every round."""
    sims = {name: pisph.Simulation(scene) for name, scene in scenes.items()}
    for sim in sims.values():
        for _ in range(warmup):
            sim.step()
    by_round = {name: [] for name in sims}
    for _ in range(rounds):
        for name, sim in sims.items():
            by_round[name].append(_timed(sim, steps))
    rows = []
    for name, sim in sims.items():
        best = min(by_round[name], key=lambda r: r["us_per_particle_step"])
        scene = scenes[name]
        rows.append({"case": name, "scene": scene.name, "scheme": scene.numerics.name,
                     "n_fluid": int(sim.diagnostics()["n_fluid"]), "warmup": warmup, **best,
                     "rounds_us_per_particle_step": [r["us_per_particle_step"] for r in by_round[name]]})
        sim.close()
    return rows


def _paired(times: list[float], reference: list[float]) -> float:
    """The median over the rounds of times[i] / reference[i]: each case against the reference of its own round."""
    return float(statistics.median(t / r for t, r in zip(times, reference, strict=True)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--warmup", type=int, default=30)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--cases", default="all")
    parser.add_argument("--sizes", default="10000,40000,160000")
    parser.add_argument("--json", default=str(Path(__file__).with_suffix(".json")))
    args = parser.parse_args()
    names = list(CASES) if args.cases == "all" else [] if args.cases == "none" else args.cases.split(",")
    if names and REFERENCE not in names:
        names.insert(0, REFERENCE)
    rows = measure({name: CASES[name]() for name in names}, args.steps, args.warmup, args.rounds)
    sizes = [] if args.sizes == "none" else [int(n) for n in args.sizes.split(",")]
    rows += measure({f"still_water/{n}": scene_for(n) for n in sizes}, args.steps, min(args.warmup, 3), args.rounds)
    reference = next((r["us_per_particle_step"] for r in rows if r["case"] == REFERENCE), None)
    header = f"{'case':>22} {'fluid':>7} {'all':>7} {'ms/step':>8} " + " ".join(f"{s[:10]:>10}" for s in STAGES) + \
             f" {'us/p-step':>9} {'ratio':>6} {'paired':>6} {'GMRES it':>8}"
    print(header)
    rounds = next((r["rounds_us_per_particle_step"] for r in rows if r["case"] == REFERENCE), None)
    for r in rows:
        r["ratio_to_reference"] = r["us_per_particle_step"] / reference if reference else None
        r["median_paired_ratio"] = _paired(r["rounds_us_per_particle_step"], rounds) if rounds and \
            r["case"] in CASES else None
        ratio = f"{r['ratio_to_reference']:>6.2f}" if reference else f"{'':>6}"
        paired = f"{r['median_paired_ratio']:>6.2f}" if r["median_paired_ratio"] else f"{'':>6}"
        print(f"{r['case']:>22} {r['n_fluid']:>7} {r['n_particles']:>7} {r['ms_per_step']:>8.1f} " +
              " ".join(f"{r['split_ms'][s]:>10.2f}" for s in STAGES) +
              f" {r['us_per_particle_step']:>9.3f} {ratio} {paired} {r['mean_gmres_iterations']:>8.1f}")
    Path(args.json).write_text(json.dumps({"machine": platform.node(), "python": platform.python_version(),
                                           "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
                                           "reference": REFERENCE, "rows": rows}, indent=2))
    print(f"written {args.json}")


if __name__ == "__main__":
    main()
