"""The numba decorator of pisph's compiled particle loops: numba's `njit` with the floating-point licences below.

- `arcp`: a / b may be computed as a * (1 / b), so r / h in the kernels is one multiplication by a hoisted 1 / h;
- `contract`: a * b + c may be one fused multiply-add;
- `nsz`: the sign of a zero may be ignored.

Each changes a result by round-off only. Not `nnan` / `ninf` (a blow-up's NaN must reach the state check,
`Simulation._check_state`), not `reassoc` (sums keep their order), not `afn` (no approximate sqrt). What the
licences save is in docs/validation.md#breakwater.
"""
from __future__ import annotations

import numba

FASTMATH = frozenset({"arcp", "contract", "nsz"})


def njit(*args, **options):
    """`numba.njit` with `fastmath=FASTMATH` unless the call sets it."""
    options.setdefault("fastmath", set(FASTMATH))
    return numba.njit(*args, **options)
