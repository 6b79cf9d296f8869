"""The numba decorator of pisph's compiled particle loops: numba's `njit` with the floating-point licences below, and
the cache those loops are compiled into.

- `arcp`: a / b may be computed as a * (1 / b), so r / h in the kernels is one multiplication by a hoisted 1 / h;
- `contract`: a * b + c may be one fused multiply-add;
- `nsz`: the sign of a zero may be ignored.

Each changes a result by round-off only. Not `nnan` / `ninf` (a blow-up's NaN must reach the state check,
`Simulation._check_state`), not `reassoc` (sums keep their order), not `afn` (no approximate sqrt). What the
licences save is in docs/validation.md#breakwater.

The cache (`cache_directory`): numba checks a cached loop against its own source file only, so a loop that inlines
a kernel or reads a constant from another module would keep the old one, compiled, after that module changed
(docs/validation.md, "The cost of a step"). The cache is therefore kept per version of the whole package: a change
to any of its modules compiles every loop afresh
(tests/test_kernels.py::test_the_cache_follows_every_module_of_the_package).
"""
from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

import numba

FASTMATH = frozenset({"arcp", "contract", "nsz"})
PACKAGE = Path(__file__).resolve().parent


def source_digest(package: Path = PACKAGE) -> str:
    """A digest of every module of the package, names and contents."""
    digest = hashlib.sha1()
    for path in sorted(package.glob("*.py")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def cache_directory(package: Path = PACKAGE) -> Path:
    """Where this version of the package keeps its compiled loops: pisph-<digest> under NUMBA_CACHE_DIR when set,
    else under the package's __pycache__, else (not writable) under the temporary directory."""
    name = f"pisph-{source_digest(package)}"
    roots = [Path(os.environ["NUMBA_CACHE_DIR"])] if os.environ.get("NUMBA_CACHE_DIR") else []
    roots += [package / "__pycache__", Path(tempfile.gettempdir()) / "pisph-numba"]
    for root in roots:
        try:
            (root / name).mkdir(parents=True, exist_ok=True)
        except OSError:
            continue
        if os.access(root / name, os.W_OK):
            return root / name
    return roots[-1] / name


CACHE_DIRECTORY = cache_directory()


def njit(*args, **options):
    """`numba.njit` with `fastmath=FASTMATH` unless the call sets it; with cache=True the loop is cached in
    `CACHE_DIRECTORY` (numba's own setting, for code outside pisph, is left as it was)."""
    options.setdefault("fastmath", set(FASTMATH))
    if not options.pop("cache", False):
        return numba.njit(*args, **options)

    def cached(function):
        dispatcher = numba.njit(function, **options)
        saved = numba.config.CACHE_DIR
        numba.config.CACHE_DIR = str(CACHE_DIRECTORY)  # read when the function's cache is made
        try:
            dispatcher.enable_caching()
        finally:
            numba.config.CACHE_DIR = saved
        return dispatcher
    return cached(args[0]) if args else cached
