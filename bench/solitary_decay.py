"""The solitary wave of `solitary_flat` under a scheme, at a resolution: its crest at each column gauge (5 to 25 d), the
height lost from 5 to 25 d and the crest speed between them over sqrt(g (d + A)).

    .venv/bin/python bench/solitary_decay.py [--ratio 0.2] [--theory boussinesq] [--per-depth 20] [--courant 0.2]
                                             [--scheme pisph] [--json bench/solitary_decay.json] [choice=value ...]

choice=value: a change of the scheme's choices (`schemes.scheme_variant`), e.g. noise_filter=none. The case's own
settings (d = 0.1 m, h = 1.3 dx) but dx = d / per_depth. One rank: d/20 takes about 30 s, d/40 about 3 minutes. The
slow tests (tests/test_solitary.py) bound the same numbers at d/20; this measures how they move with resolution, step
and scheme (docs/validation.md#solitary_flat). A diagnostic: it never fails on a number.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from pathlib import Path

from dam_break_energy import _value
from machine import stamp

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))
DEPTH = 0.1
GAUGES = ("x5d", "x10d", "x15d", "x20d", "x25d")  # the case's column gauges, 5 to 25 d from the piston's start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scheme", default="pisph")
    parser.add_argument("--ratio", type=float, default=0.2, help="A/d")
    parser.add_argument("--theory", default="boussinesq", help="the piston's trajectory (wave_maker.theory)")
    parser.add_argument("--per-depth", type=int, default=20, help="particles over the depth d")
    parser.add_argument("--courant", type=float, default=0.2)
    parser.add_argument("--json", default=str(ROOT / "bench" / "solitary_decay.json"))
    parser.add_argument("changes", nargs="*", help="choice=value changes of the scheme")
    args = parser.parse_args()
    import pisph
    from pisph.schemes import scheme_variant
    from waves import crest
    changes = {key: _value(value) for key, value in (c.split("=", 1) for c in args.changes)}
    scheme = scheme_variant(args.scheme, **changes) if changes else {"scheme": args.scheme}
    amplitude = args.ratio * DEPTH
    scene = pisph.load_case("solitary_flat", dx=DEPTH / args.per_depth, courant=args.courant, **scheme,
                            **{"wave_maker.amplitude": amplitude, "wave_maker.theory": args.theory,
                               "instruments.profiles": []})
    sim = pisph.Simulation(scene, output_dir=Path(tempfile.mkdtemp(prefix="solitary_decay_")))
    sim.run()
    records = sim.instruments.records()
    sim.close()
    crests = {name: crest(records["time"], records["gauges"][name]) for name in GAUGES}
    (h5, t5), (h25, t25) = crests["x5d"], crests["x25d"]
    where = {gauge.name: gauge.x for gauge in scene.instruments.gauges}
    speed = (where["x25d"] - where["x5d"]) / (t25 - t5)
    result = {**stamp(), "scheme": args.scheme, "changes": changes, "ratio": args.ratio, "theory": args.theory,
              "per_depth": args.per_depth, "courant": args.courant, "steps": sim.step_count,
              "crest_over_A": {name: height / amplitude for name, (height, _) in crests.items()},
              "lost_5_to_25d": 1.0 - h25 / h5,
              "speed_over_sqrt_g_d_plus_A": speed / math.sqrt(scene.physics.gravity * (DEPTH + amplitude))}
    if sim.decomposition.rank != 0:
        return
    label = args.scheme + (f" {changes}" if changes else "")
    print(f"{label}, A/d {args.ratio} {args.theory}, d/{args.per_depth}, courant {args.courant}, "
          f"{sim.step_count} steps")
    print("crest / A at " + ", ".join(f"{name[1:]} {value:.4f}" for name, value in result["crest_over_A"].items()))
    print(f"lost from 5 to 25 d {100 * result['lost_5_to_25d']:.2f} %, speed "
          f"{result['speed_over_sqrt_g_d_plus_A']:.4f} sqrt(g (d + A))")
    Path(args.json).write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
