"""What the absorbing end wall of the flume sends back, and how far two equivalent runs drift apart behind the wave:
the two numbers of tests/test_flume.py (`test_absorbing_end_wall_takes_the_wave`,
`test_two_equivalent_runs_agree_behind_the_wave`), printed instead of asserted.

    .venv/bin/python bench/flume_reflection.py [--twin-rtol 1e-9] [--json bench/flume_reflection.json]

One rank, about 2.5 minutes: the 8 m reference flume twice (the scheme's ksp_rtol and --twin-rtol, as the tests do
with 1e-9; another --twin-rtol measures what a change of the PPE's tolerance moves behind the wave) and the 4 m
flume with the absorbing wall (A/d = 0.2, dx = d/10). Per gauge (15 and 20 d): the incident crest, the smoothed
reflected height and the smoothed difference between the two reference runs, each also as a share of the smoothed
incident crest. The measurement is the tests' own (`_reflection`, `_measure`). A diagnostic: it never fails on a
number.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from machine import stamp

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--twin-rtol", type=float, default=1e-9)
    parser.add_argument("--json", default=str(ROOT / "bench" / "flume_reflection.json"))
    args = parser.parse_args()
    import test_flume as flume
    reference = (flume._gauges(8.0, {"damping": None}),
                 flume._gauges(8.0, {"damping": None, "solver.ksp_rtol": args.twin_rtol}))
    measured = flume._reflection(reference, {"damping": None, "absorber": {"room": 0.5}})
    rows = {}
    print(f"{'gauge':6s} {'crest [m]':>10s} {'reflected':>10s} {'[%]':>6s} {'twin runs':>10s} {'[%]':>6s}")
    for gauge, (crest, incident, reflected, noise) in measured.items():
        rows[gauge] = {"crest": crest, "incident_smoothed": incident, "reflected": reflected, "twin_difference": noise,
                       "reflected_percent": 100 * reflected / incident, "twin_percent": 100 * noise / incident}
        print(f"{gauge:6s} {crest:10.5f} {reflected:10.5f} {rows[gauge]['reflected_percent']:6.2f} {noise:10.5f} "
              f"{rows[gauge]['twin_percent']:6.2f}")
    result = {**stamp(), "twin_rtol": args.twin_rtol, "gauges": rows}
    Path(args.json).write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
