"""How often the free-surface flags flip, by test, over a run: the flicker that makes the AMG hierarchy stale.

    .venv/bin/python bench/surface_flips.py [--case breakwater] [--dx 0.01] [--t-end 8.0]
                                            [--json bench/surface_flips.json]

One rank. Each step, the density test (rho < ratio rho0) and the umbrella test (`free_surface.open_umbrella`)
are read apart where the step takes them (`Projection.density_pass`), and a flag counts as flipped when the particle (by gid) is
flagged this step and was not the step before, or the reverse. Printed per second of the run: flips a step
of the union (what the PPE's Dirichlet rows see) and of each test; where the flips are (x in 0.5 m bins,
z percentiles, at r_n); the run's AMG set-ups by reason and GMRES iterations a step. The scheme's own surface test
decides the run; this only counts. A diagnostic benchmark: it never fails on a number.
"""
from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import pisph  # noqa: E402
from pisph import projection  # noqa: E402
from pisph.free_surface import detect_free_surface  # noqa: E402


class FlipCounter:
    """Wraps `Projection.free_surface` to count, per step, the flags of each test that changed."""

    def __init__(self) -> None:
        self.previous: dict[str, set] | None = None
        self.rows: list[dict] = []  # per step: time, flips of each test, flagged count
        self.where: list[tuple[float, float]] = []  # (x, z) of every flip of the union
        self.time = 0.0

    def wrap(self, original):
        counter = self

        def free_surface(proj, p, rho, umbrella_open, n):
            surface = original(proj, p, rho, umbrella_open, n)
            rho0 = proj.scene.physics.rho0
            density = detect_free_surface(rho, p.kind[:n], rho0, proj.scheme.free_surface_ratio)
            umbrella = np.zeros(n, np.bool_) | umbrella_open  # the scheme's umbrella test (none: all False)
            gid = p.gid[:n]
            flags = {"union": surface[:n], "density": density, "umbrella": umbrella}
            now = {key: set(gid[value].tolist()) for key, value in flags.items()}
            if counter.previous is not None:
                changed = now["union"] ^ counter.previous["union"]
                counter.rows.append({"time": counter.time, "flagged": len(now["union"]),
                                     **{key: len(now[key] ^ counter.previous[key]) for key in now}})
                mask = np.isin(gid, np.fromiter(changed, np.int64, len(changed)))
                counter.where.extend(zip(p.x[:n][mask].tolist(), p.z[:n][mask].tolist()))  # at r_n
            counter.previous = now
            return surface

        return free_surface


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", default="breakwater")
    parser.add_argument("--dx", type=float, default=0.01)
    parser.add_argument("--t-end", type=float, default=8.0)
    parser.add_argument("--json", default=str(HERE / "surface_flips.json"))
    args = parser.parse_args()

    counter = FlipCounter()
    projection.Projection.free_surface = counter.wrap(projection.Projection.free_surface)
    sim = pisph.Simulation(pisph.load_case(args.case, dx=args.dx, t_end=args.t_end))
    t0 = time.perf_counter()
    while sim.time < args.t_end * (1 - 1e-12):
        counter.time = sim.time
        sim.step(args.t_end - sim.time)
    wall = time.perf_counter() - t0

    times = np.array([row["time"] for row in counter.rows])
    per_second = []
    for second in range(int(np.ceil(args.t_end))):
        window = [row for row, t in zip(counter.rows, times) if second <= t < second + 1]
        if window:
            per_second.append({"from": second, "to": second + 1, "steps": len(window),
                               **{key: round(float(np.mean([row[key] for row in window])), 2)
                                  for key in ("union", "density", "umbrella", "flagged")}})
    where = np.array(counter.where) if counter.where else np.zeros((0, 2))
    x0 = sim.scene.tank.x_min
    bins = np.arange(x0, x0 + sim.scene.tank.length + 0.5, 0.5)
    result = {
        "machine": f"{platform.node()} ({platform.machine()})", "date_utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime()),
        "case": args.case, "dx": args.dx, "t_end": args.t_end, "steps": sim.step_count, "wall_seconds": round(wall, 1),
        "ppe_iterations_per_step": round(sim.projection.solve_iterations / max(sim.step_count, 1), 2),
        "amg_setups": dict(sim.projection.solver.setups),
        "flips_per_step": {key: round(float(np.mean([row[key] for row in counter.rows])), 2)
                           for key in ("union", "density", "umbrella")},
        "per_second": per_second,
        "flips_by_x": {"bin_edges": bins.round(3).tolist(), "counts": np.histogram(where[:, 0], bins)[0].tolist()},
        "flip_z_percentiles_10_50_90": np.percentile(where[:, 1], [10, 50, 90]).round(4).tolist() if len(where) else None,
    }
    print(f"{args.case}, dx = {args.dx} m, to t = {args.t_end} s: {sim.step_count} steps, {wall:.0f} s, "
          f"{result['ppe_iterations_per_step']} GMRES iterations a step, AMG set-ups {result['amg_setups']}")
    print(f"{'t (s)':>8} {'steps':>6} {'union':>8} {'density':>8} {'umbrella':>9} {'flagged':>8}   (flips a step)")
    for row in per_second:
        print(f"{row['from']:>3}-{row['to']:<4} {row['steps']:>6} {row['union']:>8} {row['density']:>8} "
              f"{row['umbrella']:>9} {row['flagged']:>8}")
    print("flips by x:", dict(zip(bins[:-1].round(2).tolist(), result["flips_by_x"]["counts"])))
    print("z of the flips, percentiles 10/50/90:", result["flip_z_percentiles_10_50_90"])
    Path(args.json).write_text(json.dumps(result, indent=1) + "\n")


if __name__ == "__main__":
    main()
