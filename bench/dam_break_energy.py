"""The 2:1 dam break's energy under a scheme or a variant of it: the largest (kinetic + potential) energy over the
initial, where it peaks, what is left, the largest speed, and whether the run reached T = t sqrt(2 g / a) = 8.

    .venv/bin/python bench/dam_break_energy.py [--scheme pisph] [--across 20] [--courant 0.2] [--t-end 8]
                                               [--json bench/dam_break_energy.json] [choice=value ...]

choice=value: a change of the scheme's choices (`schemes.scheme_variant`), e.g. laplacian=standard,
gradient_floor=1.0, noise_damping=none. On one rank 20 across takes about a minute; under `mpirun -n 2` rank 0
reports. The issue asks the default scheme for no energy above the initial at 20, 40 and 80 across to T = 8. A
diagnostic: it never fails on a number.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from machine import stamp

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
GRAVITY = 9.81


def _value(text: str):
    """A choice's value from the command line: none, a number or a string."""
    if text.lower() == "none":
        return None
    for number in (int, float):
        try:
            return number(text)
        except ValueError:
            pass
    return text


def _work_by_T(series, history, start: float, scale: float, groups) -> list[dict]:
    """The energy and the pressure's work by group, over the initial energy, at each whole T."""
    rows, next_T = [], 1.0
    for step, row in enumerate(history[:len(series)]):
        T = row["time"] * scale
        if T + 1e-9 >= next_T or step == len(series) - 1:
            work = dict(zip(groups, (float(v) / start for v in series[step])))
            rows.append({"T": T, "energy": (row["kinetic_energy"] + row["potential_energy"]) / start, **work,
                         "sum": sum(work.values())})
            next_T = math.floor(T + 1e-9) + 1.0
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scheme", default="pisph")
    parser.add_argument("--across", type=int, default=20, help="particles across the column's width a")
    parser.add_argument("--courant", type=float, default=0.2)
    parser.add_argument("--t-end", type=float, default=8.0, help="in T = t sqrt(2 g / a)")
    parser.add_argument("--json", default=str(ROOT / "bench" / "dam_break_energy.json"))
    parser.add_argument("--work", action="store_true",
                        help="also the pressure's work by group of particles (bench/pressure_work.py), by T")
    parser.add_argument("changes", nargs="*", help="choice=value changes of the scheme")
    args = parser.parse_args()
    import pisph
    from pressure_work import GROUPS, PressureWork  # after the path: this checkout's pisph
    from pisph.errors import SimulationError
    from pisph.schemes import scheme_variant
    changes = {key: _value(value) for key, value in (c.split("=", 1) for c in args.changes)}
    scheme = scheme_variant(args.scheme, **changes) if changes else {"scheme": args.scheme}
    block = pisph.load_case("dam_break").fluid[0]
    column = block.x_max - block.x_min  # a
    scale = math.sqrt(2 * GRAVITY / column)  # T = t scale
    scene = pisph.load_case("dam_break", dx=column / args.across, t_end=args.t_end / scale, courant=args.courant,
                            **scheme)
    sim = pisph.Simulation(scene)
    work = PressureWork(sim) if args.work else None
    failure = None
    try:
        sim.run()
    except SimulationError as exc:
        failure = str(exc)
    start = sim.initial_diagnostics["potential_energy"]
    energy = [(row["kinetic_energy"] + row["potential_energy"]) / start for row in sim.history]
    peak = max(range(len(energy)), key=energy.__getitem__)
    result = {**stamp(), "scheme": args.scheme, "changes": changes, "across": args.across, "courant": args.courant,
              "T_reached": sim.time * scale, "steps": sim.step_count, "peak_energy": energy[peak],
              "peak_T": sim.history[peak]["time"] * scale, "final_energy": energy[-1],
              "max_speed": max(row["max_speed"] for row in sim.history), "failure": failure}
    if work is not None:
        result["work"] = _work_by_T(work.series_sums(), sim.history, start, scale, GROUPS)
    if sim.decomposition.rank != 0:
        return
    label = args.scheme + (f" {changes}" if changes else "")
    print(f"{label}, {args.across} across, courant {args.courant}: reached T = "
          f"{result['T_reached']:.2f} in {sim.step_count} steps; energy at most {result['peak_energy']:.4f} of the "
          f"initial (T = {result['peak_T']:.2f}), {result['final_energy']:.4f} at the end; largest speed "
          f"{result['max_speed']:.2f} m/s" + (f"; {failure}" if failure else ""))
    for row in result.get("work", []):
        print(f"T {row['T']:4.1f}  energy {row['energy']:.4f}  pressure's work / initial energy: "
              + "  ".join(f"{name} {row[name]:+.4f}" for name in GROUPS) + f"  sum {row['sum']:+.4f}")
    Path(args.json).write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
