"""What a breakwater run costs and where the time goes: `./run_mpi.sh case breakwater` as a user runs it
(instruments and snapshots on), its stage split and PETSc's -log_view summary, and the numba compilation
a first run pays (a second run reads numba's cache).

    .venv/bin/python bench/breakwater_cost.py [--ranks 2] [--t-end 8.0] [--dx 0.005] [--cold-t-end 0.05]
                                              [--json bench/breakwater_cost.json] [--out DIR] [key=value ...]

key=value: scene overrides of the case (courant=0.3, ...); --out keeps the run's output (gauges, summary) there.

1. Cold and warm start: the case to --cold-t-end twice, the first time with an empty numba cache
   (NUMBA_CACHE_DIR in a fresh folder), the second with the cache it left; the difference is the compilation.
2. The run: the case to --t-end on --ranks ranks with -log_view; wall time, steps, time per step and per
   particle-step, the stage split (`pisph.profiling.STAGES`, summed over the run on rank 0; "other" is what
   the stage timers do not see: output, diagnostics, Python between the stages), and PETSc's event summary
   lines for the solve (KSPSolve, PCSetUp, PCApply, MatMult, the matrix creation).
3. The host's speed just before and just after the run (`machine.probe`, one core and both at once): compare two
   runs' wall times only where their probes agree.

Prints a table and writes JSON. A benchmark, not a test: it never fails on a time.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from machine import probe, stamp

ROOT = Path(__file__).resolve().parent.parent
EVENTS = ("KSPSolve", "KSPSetUp", "PCSetUp", "PCApply", "MatMult", "MatAssemblyBegin", "MatAssemblyEnd", "VecMDot",
          "VecMAXPY")


def _run(ranks: int, overrides: list[str], out: Path, env_extra: dict, petsc: list[str]) -> tuple[float, str]:
    env = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
           "OMPI_MCA_rmaps_base_oversubscribe": "1", "OMPI_MCA_btl_vader_single_copy_mechanism": "none", **env_extra}
    command = ["mpirun", "-n", str(ranks), "--oversubscribe", "--quiet", sys.executable, "-m", "pisph", "case",
               "breakwater", *overrides, "--out", str(out), "--overwrite", "--quiet", *petsc]
    t0 = time.perf_counter()
    result = subprocess.run(command, cwd=ROOT, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if result.returncode != 0:
        lines = result.stderr.strip().splitlines()
        raise SystemExit(f"breakwater run failed: {lines[-1] if lines else 'exit code ' + str(result.returncode)}")
    return wall, result.stdout


def _log_view(text: str) -> dict[str, dict[str, float]]:
    """Event -> {count, max_time_s, ratio} from -log_view's event table."""
    events = {}
    for line in text.splitlines():
        fields = line.split()
        if fields and fields[0] in EVENTS and len(fields) > 4:
            try:
                events[fields[0]] = {"count": float(fields[1]), "max_time_s": float(fields[3]),
                                     "time_ratio": float(fields[4])}
            except ValueError:
                continue
    return events


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--ranks", type=int, default=2)
    parser.add_argument("--t-end", type=float, default=8.0)
    parser.add_argument("--dx", type=float, default=0.005)
    parser.add_argument("--cold-t-end", type=float, default=0.05)
    parser.add_argument("--json", default=str(ROOT / "bench" / "breakwater_cost.json"))
    parser.add_argument("--out", help="keep the run's output in this folder (default: a temporary one)")
    parser.add_argument("overrides", nargs="*", help="key=value scene overrides, e.g. courant=0.3")
    args = parser.parse_args()
    base = [f"dx={args.dx}", *args.overrides]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        cache = {"NUMBA_CACHE_DIR": str(tmp / "numba_cache")}
        cold, _ = _run(args.ranks, [*base, f"t_end={args.cold_t_end}"], tmp / "cold", cache, [])
        warm, _ = _run(args.ranks, [*base, f"t_end={args.cold_t_end}"], tmp / "warm", cache, [])
        run = Path(args.out).resolve() if args.out else tmp / "run"
        host_before = probe()
        wall, stdout = _run(args.ranks, [*base, f"t_end={args.t_end}"], run, cache, ["-log_view"])
        host_after = probe()
        summary = json.loads((run / "summary.json").read_text())
    steps, particles = summary["steps"], summary["n_particles"]
    stages = {k: 1e3 * v / steps for k, v in summary["stage_seconds"].items()}
    stages["other"] = stages.get("other", 0.0) + 1e3 * summary["wall_seconds"] / steps - sum(stages.values())
    result = {
        **stamp(),
        "ranks": args.ranks, "dx": args.dx, "overrides": args.overrides, "t_end": args.t_end, "particles": particles,
        "steps": steps,
        "wall_seconds_command": wall, "wall_seconds_run": summary["wall_seconds"],
        "ms_per_step": 1e3 * summary["wall_seconds"] / steps,
        "us_per_particle_step": 1e6 * summary["wall_seconds"] / steps / particles,
        "mean_ppe_iterations_per_step": summary["mean_ppe_iterations"],
        "stage_ms_per_step": stages,
        "petsc_log_view": _log_view(stdout),
        "cold_start": {"t_end": args.cold_t_end, "first_run_s": cold, "second_run_s": warm,
                       "compilation_s": cold - warm},
        "transmission": summary.get("transmission"),
        "host_probe": {"before": host_before, "after": host_after},
    }
    print(f"breakwater dx = {args.dx} m, {particles} particles, {args.ranks} ranks, t_end {args.t_end} s: "
          f"{steps} steps, {summary['wall_seconds']:.1f} s wall ({wall:.1f} s with start-up), "
          f"{result['ms_per_step']:.1f} ms a step, {result['us_per_particle_step']:.2f} us a particle-step")
    print(f"{'stage':16s} {'ms/step':>9s} {'share':>7s}")
    total = sum(stages.values())
    for name, ms in sorted(stages.items(), key=lambda kv: -kv[1]):
        print(f"{name:16s} {ms:9.2f} {ms / total:7.1%}")
    print(f"{'PETSc event':16s} {'count':>8s} {'max s':>9s}")
    for name, event in result["petsc_log_view"].items():
        print(f"{name:16s} {event['count']:8.0f} {event['max_time_s']:9.3f}")
    print(f"first run to t = {args.cold_t_end} s: {cold:.1f} s (empty numba cache), second: {warm:.1f} s; "
          f"compilation {cold - warm:.1f} s")
    print(f"host (bench/machine.py probe) before / after: {host_before['pair_ns']} / {host_after['pair_ns']} ns a pair "
          f"(two cores at once: {host_before['pair_ns_two']} / {host_after['pair_ns_two']}), "
          f"{host_before['copy_gb_s']} / {host_after['copy_gb_s']} GB/s")
    Path(args.json).write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
