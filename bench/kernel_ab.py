"""One compiled loop of two checkouts, timed in turn in one process on the arguments a breakwater step gives it.

    .venv/bin/python bench/kernel_ab.py BASE [--head DIR] [--kernel assemble_ppe_blocks] [--dx 0.01]
                                        [--t-start 3.0] [--calls 100] [--json FILE]

BASE and HEAD (default: this checkout) are folders holding a `pisph` package, e.g. `git worktree add /tmp/base
HEAD~1`. The breakwater (one rank, this checkout's code, `studies.breakwater_at(dx)`) runs to --t-start; the next
step's last call of --kernel is captured. Both checkouts' loops are loaded side by side (as the packages
`pisph_base`, `pisph_head`) and called in turn, ABBA, each on fresh copies of the arguments (a loop may write
into them). This host's speed drifts by 10-20 % within minutes, and separate runs of the two checkouts compare
the host as much as the code; calls in turn compare the code. Prints the medians, the median of the pairs'
ratios and whether the results agree to the bit (or their largest difference), and writes JSON. A benchmark:
it never fails on a time.
"""
from __future__ import annotations

import argparse
import importlib.util
import json
import sys
import time
from pathlib import Path

import numpy as np

from compiled import find_compiled, wrap_compiled
from machine import probe, stamp

ROOT = Path(__file__).resolve().parent.parent


def load(folder: Path, name: str) -> str:
    """The `pisph` package in `folder`, imported as `name`, its loops compiled afresh: numba's cache files are named
    after the source file, not the package, and a cache written under one name does not load under another."""
    init = folder / "pisph" / "__init__.py"
    if not init.is_file():
        raise SystemExit(f"kernel_ab: no pisph package in {folder}")
    spec = importlib.util.spec_from_file_location(name, init, submodule_search_locations=[str(init.parent)])
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    wrap_compiled(_uncached, name)
    return name


def _uncached(dispatcher):
    """`dispatcher` with numba's cache off (`load`)."""
    from numba.core.caching import NullCache
    dispatcher._cache = NullCache()
    return dispatcher


def _copied(args: tuple) -> tuple:
    """`args` with every array copied (a loop may write into its arguments)."""
    return tuple(a.copy() if isinstance(a, np.ndarray) else a for a in args)


def capture(kernel: str, dx: float, t_start: float) -> tuple:
    """The arguments of the last call of `kernel` in the breakwater's step from t_start (this checkout)."""
    sys.path.insert(0, str(ROOT))
    import pisph
    from pisph.studies import breakwater_at
    sim = pisph.Simulation(pisph.load_case("breakwater", t_end=t_start + 10.0, **breakwater_at(dx)))
    sim.run(t_end=t_start)
    kept = {}

    def make(function):
        def call(*args, **kwargs):
            if function.__name__ == kernel:
                kept["args"] = _copied(args)
            return function(*args, **kwargs)
        return call
    wrap_compiled(make)
    sim.step()
    if "args" not in kept:
        raise SystemExit(f"kernel_ab: the breakwater's step does not call {kernel}")
    return kept["args"]


def _arrays(result) -> list[np.ndarray]:
    if isinstance(result, tuple):
        return [a for item in result for a in _arrays(item)]
    return [np.asarray(result)]


def difference(a, b) -> dict:
    """How two results differ: {"equal": to the bit, "shapes": the arrays' shapes agree, "integers": the integer
    arrays agree, "float": the largest difference of the float arrays over the largest value}."""
    out = {"equal": True, "shapes": True, "integers": True, "float": 0.0}
    for x, y in zip(_arrays(a), _arrays(b), strict=True):
        if x.shape != y.shape:
            out.update(equal=False, shapes=False)
        elif x.dtype.kind in "fc":
            if not np.array_equal(x, y, equal_nan=True):
                scale = max(float(np.max(np.abs(x))) if x.size else 0.0, 1e-300)
                out.update(equal=False, float=max(out["float"], float(np.max(np.abs(x - y))) / scale))
        elif not np.array_equal(x, y):
            out.update(equal=False, integers=False)
    return out


def _verdict(d: dict) -> str:
    if d["equal"]:
        return "equal to the bit"
    if not d["shapes"]:
        return "of different shapes"
    return (f"float arrays within {d['float']:.2e} of their largest value"
            + ("" if d["integers"] else "; integer arrays differ"))


def alternate(base, head, args: tuple, calls: int) -> tuple[np.ndarray, np.ndarray, object, object]:
    """Seconds of each call of base and head, called in turn (ABBA), and each one's last result."""
    results = [base(*_copied(args)), head(*_copied(args))]  # compiled before any timing
    times = ([], [])
    for i in range(calls):
        for which in ((0, 1) if i % 2 == 0 else (1, 0)):
            copy = _copied(args)
            t0 = time.perf_counter()
            results[which] = (base, head)[which](*copy)
            times[which].append(time.perf_counter() - t0)
    return np.array(times[0]), np.array(times[1]), results[0], results[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("base", type=Path)
    parser.add_argument("--head", type=Path, default=ROOT)
    parser.add_argument("--kernel", default="assemble_ppe_blocks")
    parser.add_argument("--dx", type=float, default=0.01)
    parser.add_argument("--t-start", type=float, default=3.0)
    parser.add_argument("--calls", type=int, default=100)
    parser.add_argument("--json", default=str(ROOT / "bench" / "kernel_ab.json"))
    args = parser.parse_args()
    arguments = capture(args.kernel, args.dx, args.t_start)
    loops = []
    for folder, name in ((args.base, "pisph_base"), (args.head, "pisph_head")):
        loop = find_compiled(load(folder.resolve(), name), args.kernel)
        if loop is None:
            raise SystemExit(f"kernel_ab: no compiled loop {args.kernel} in {folder}")
        loops.append(loop)
    host_before = probe()
    base_s, head_s, base_result, head_result = alternate(*loops, arguments, args.calls)
    host_after = probe()
    ratio = float(np.median(head_s / base_s))
    agree = difference(base_result, head_result)
    result = {**stamp(), "kernel": args.kernel, "dx": args.dx, "t_start": args.t_start, "calls": args.calls,
              "base": str(args.base), "head": str(args.head), "base_ms_median": 1e3 * float(np.median(base_s)),
              "head_ms_median": 1e3 * float(np.median(head_s)), "base_ms_min": 1e3 * float(base_s.min()),
              "head_ms_min": 1e3 * float(head_s.min()), "head_over_base": ratio, "difference": agree,
              "host_probe": {"before": host_before, "after": host_after}}
    print(f"{args.kernel}, breakwater dx = {args.dx} m at t = {args.t_start} s, {args.calls} calls each in turn:")
    print(f"  base {result['base_ms_median']:.2f} ms (least {result['base_ms_min']:.2f})  {args.base}")
    print(f"  head {result['head_ms_median']:.2f} ms (least {result['head_ms_min']:.2f})  {args.head}")
    print(f"  head / base, median of the pairs: {ratio:.3f}; results {_verdict(agree)}")
    Path(args.json).write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
