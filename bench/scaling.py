"""Time per step on 1 and 2 ranks, split by stage, for still-water tanks from ~20 K to ~1 M particles.

    .venv/bin/python bench/scaling.py [--sizes 20000,40000,160000,1000000] [--steps 20] [--ranks 1,2] [--repeats 3]

Starts `mpirun -n R` for each size and rank count (this file is its own worker: `--worker`),
which runs a few warm-up steps, then timed steps (a multiple of 20: the particles are re-sorted and
the AMG set-up remade every 20 steps, so a shorter window may hold no set-up at all and leave its
cost out). The configurations of one size run one after the other, `--repeats` times over
(1 rank, 2 ranks, 2 independent, 1 rank, ...), and each keeps its fastest repeat: this
machine is shared, and the fastest of several interleaved runs is the one least disturbed by
others' load (which hits 2-rank runs harder: they need both cores); all repeats are in the JSON,
`repeats_ms`, and, round by round (runs seconds apart, while the host's load drifts over
minutes), the speed-up, the ceiling and the fraction of it, with their medians, `by_round`.
Prints the time per step, its split
(neighbour search, halo exchange, migration, assembly, AMG set-up, Krylov solve, rest), the
speed-up of 2 ranks over 1, the cost per particle-step and the resident memory per particle,
and writes JSON. A benchmark: it never fails on a time.

For every rank count R > 1 it also runs R independent one-rank tanks at once in one `mpirun -n R`
(each rank its own `Simulation(comm=MPI.COMM_SELF)`, the timed steps started together), each
shaped like a rank's slab (the full depth, 1/R of the length: N/R fluid particles, but side walls
of its own, 0.5-3 % more particles in all): the slab's work with no communication at all, on a
host as busy as the R-rank run makes it. Its speed-up over one rank ("ceiling") is what this host
allows; the ceiling run's time over the R-rank run's ("fraction") shows what the decomposition
itself costs (halos, migration, the distributed matrix and solve, waiting for the slower rank).

It also measures the machine's memory bandwidth on 1 and on 2 ranks at once (numpy
`a = b + c` on 160 MiB a rank for 2 s, before the runs and after them): the stages that stream
the matrix (the Krylov solve, the AMG set-up) can speed up no more than that on 2 ranks.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))


def worker(sizes: list[int], steps: int, warmup: int, out: str, independent: bool = False) -> None:
    from mpi4py import MPI
    import pisph
    from pisph.profiling import STAGES
    from step_cost import scene_for
    comm = MPI.COMM_WORLD
    rows = []
    for n in sizes:
        if independent:  # every rank a tank of its own, shaped like its slab (n / size particles), on its own comm
            sim = pisph.Simulation(scene_for(n // comm.size, aspect=2.0 / comm.size), comm=MPI.COMM_SELF)
        else:
            sim = pisph.Simulation(scene_for(n))
        for _ in range(warmup):
            sim.step()
        sim.timers.reset()
        comm.Barrier()
        t0 = time.perf_counter()
        for _ in range(steps):
            sim.step()
        comm.Barrier()
        total = (time.perf_counter() - t0) / steps
        split = {name: comm.allreduce(1e3 * sim.timers.seconds[name] / steps, op=MPI.MAX) for name in STAGES}
        particles = comm.allreduce(sim.n_owned, op=MPI.SUM)
        rss = comm.allreduce(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024, op=MPI.SUM)
        rows.append({"size": n, "n_particles": int(particles), "ranks": comm.size, "independent": independent,
                     "ms_per_step": 1e3 * total, "split_ms": split,
                     "us_per_particle_step": 1e6 * total / particles, "bytes_per_particle": rss / particles,
                     "gmres_iterations": sim.ppe_iterations})
        sim.close()
    if comm.rank == 0:
        Path(out).write_text(json.dumps(rows))


def bandwidth_worker(out: str, seconds: float = 2.0) -> None:
    """Every rank adds two 53 MiB arrays into a third for `seconds`; the ranks' bandwidths summed."""
    import numpy as np
    from mpi4py import MPI
    comm = MPI.COMM_WORLD
    n = 160 * 2 ** 20 // 24
    a, b, c = np.ones(n), np.ones(n), np.empty(n)
    np.add(a, b, out=c)
    comm.Barrier()
    t0 = time.perf_counter()
    count = 0
    while time.perf_counter() - t0 < seconds:
        np.add(a, b, out=c)
        count += 1
    rate = 24.0 * n * count / (time.perf_counter() - t0) / 1e9
    total = comm.allreduce(rate, op=MPI.SUM)
    if comm.rank == 0:
        Path(out).write_text(json.dumps(total))


def measure_bandwidth(ranks: list[int], env: dict) -> dict[int, float]:
    result = {}
    for r in ranks:
        out = HERE / f".bandwidth_{r}.json"
        subprocess.run(["mpirun", "-n", str(r), "--oversubscribe", "--quiet", sys.executable, __file__,
                        "--bandwidth-worker", str(out)], check=True, env=env)
        result[r] = json.loads(out.read_text())
        out.unlink()
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="20000,40000,160000,1000000")
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--warmup", type=int, default=2)
    parser.add_argument("--ranks", default="1,2")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", default=str(HERE / "scaling.json"))
    parser.add_argument("--worker", metavar="OUT")
    parser.add_argument("--independent", action="store_true", help="worker: every rank a tank of its own")
    parser.add_argument("--bandwidth-worker", metavar="OUT")
    args = parser.parse_args()
    if args.bandwidth_worker:
        bandwidth_worker(args.bandwidth_worker)
        return
    sizes = [int(s) for s in args.sizes.split(",")]
    if args.worker:
        worker(sizes, args.steps, args.warmup, args.worker, args.independent)
        return
    from pisph.simulation import REORDER_EVERY
    if args.steps % REORDER_EVERY:
        print(f"note: --steps {args.steps} is not a multiple of {REORDER_EVERY}: the AMG set-ups (one per re-sort) "
              "are not counted in proportion")
    env = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}
    rank_counts = [int(r) for r in args.ranks.split(",")]
    bandwidth = [measure_bandwidth(rank_counts, env)]
    results = []
    # (ranks, independent): the R-rank run, and R independent one-rank runs of N/R particles at once
    configurations = [(r, False) for r in rank_counts] + [(r, True) for r in rank_counts if r > 1]
    for size in sizes:
        runs: dict[tuple[int, bool], list[dict]] = {}
        for _ in range(max(args.repeats, 1)):
            for ranks, independent in configurations:
                out = HERE / f".scaling_{ranks}.json"
                subprocess.run(["mpirun", "-n", str(ranks), "--oversubscribe", "--quiet", sys.executable, __file__,
                                "--worker", str(out), "--sizes", str(size), "--steps", str(args.steps),
                                "--warmup", str(args.warmup)] + (["--independent"] if independent else []),
                               check=True, env=env)
                runs.setdefault((ranks, independent), []).extend(json.loads(out.read_text()))
                out.unlink()
        for rows in runs.values():
            best = min(rows, key=lambda r: r["ms_per_step"])
            results.append({**best, "repeats_ms": [r["ms_per_step"] for r in rows]})
    bandwidth.append(measure_bandwidth(rank_counts, env))
    results.sort(key=lambda r: (r["independent"], r["ranks"], r["size"]))
    best_of = {(r["size"], r["ranks"], r["independent"]): r for r in results}
    stages = list(results[0]["split_ms"])
    print(f"{'particles':>10} {'ranks':>7} {'ms/step':>9} {'speed-up':>8} {'us/p-step':>9} {'B/particle':>10} " +
          " ".join(f"{s[:9]:>9}" for s in stages))
    for r in results:
        one = best_of.get((r["size"], 1, False))
        speedup = (one["ms_per_step"] if one else float("nan")) / r["ms_per_step"]
        label = f"{r['ranks']}{' ind' if r['independent'] else ''}"
        print(f"{r['n_particles']:>10} {label:>7} {r['ms_per_step']:>9.1f} {speedup:>8.2f} "
              f"{r['us_per_particle_step']:>9.3f} {r['bytes_per_particle']:>10.0f} " +
              " ".join(f"{r['split_ms'][s]:>9.2f}" for s in stages))
    print("'R ind': R independent one-rank tanks shaped like the slabs, at once (no communication): their speed-up "
          "is the host's ceiling")
    for (size, ranks, independent), r in best_of.items():
        if independent and (size, ranks, False) in best_of:
            many = best_of[(size, ranks, False)]["ms_per_step"]
            print(f"{size} particles, {ranks} ranks, best of each: {r['ms_per_step'] / many:.2f} of the ceiling "
                  f"(the decomposition costs {many - r['ms_per_step']:.1f} ms a step)")
    for when, rates in zip(("before", "after"), bandwidth):
        print(f"memory bandwidth {when} the runs (GB/s, all ranks): " + ", ".join(
            f"{r} rank{'s' if r > 1 else ''} {rate:.1f} (x{rate / rates[rank_counts[0]]:.2f})"
            for r, rate in rates.items()))
    print("repeats (ms/step): " + "; ".join(f"{r['n_particles']} x{r['ranks']}{' ind' if r['independent'] else ''}: "
                                              + ", ".join(f"{m:.1f}" for m in r["repeats_ms"]) for r in results))
    # The ratio within each round (1 rank, then R ranks, then R independent, seconds apart) is less
    # exposed to the host's drift over the whole run than the best of each, which may pair a 1-rank
    # repeat from a quiet minute with R-rank repeats from a loaded one.
    by_round = []
    for size in sizes:
        one = best_of.get((size, 1, False))
        for ranks in (r for r in rank_counts if r > 1):
            many, apart = best_of.get((size, ranks, False)), best_of.get((size, ranks, True))
            if not (one and many and apart):
                continue
            series = {"speedup": [a / b for a, b in zip(one["repeats_ms"], many["repeats_ms"], strict=True)],
                      "ceiling": [a / b for a, b in zip(one["repeats_ms"], apart["repeats_ms"], strict=True)],
                      "fraction": [a / b for a, b in zip(apart["repeats_ms"], many["repeats_ms"], strict=True)]}
            row = {"size": size, "ranks": ranks}
            for name, values in series.items():
                row[name], row[f"{name}_median"] = values, statistics.median(values)
            by_round.append(row)
            print(f"{size} particles, {ranks} ranks, round by round: " + "; ".join(
                f"{name} " + ", ".join(f"{q:.2f}" for q in values) + f" (median {row[name + '_median']:.2f})"
                for name, values in series.items()))
    Path(args.json).write_text(json.dumps({"runs": results, "by_round": by_round, "memory_bandwidth_gb_s": {
        "before": {f"{r} ranks": v for r, v in bandwidth[0].items()},
        "after": {f"{r} ranks": v for r, v in bandwidth[1].items()}}}, indent=2))
    print(f"written {args.json}")


if __name__ == "__main__":
    main()
