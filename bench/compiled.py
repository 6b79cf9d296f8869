"""pisph's compiled (numba) loops, as the benchmarks reach them: every dispatcher a pisph module holds by name."""
from __future__ import annotations

import importlib
import pkgutil
from typing import Callable


def _dispatchers(package: str):
    """(module, name, dispatcher) for every numba dispatcher a module of `package` holds by name."""
    import numba
    root = importlib.import_module(package)
    for info in pkgutil.iter_modules(root.__path__):
        if info.name == "__main__":
            continue
        module = importlib.import_module(f"{package}.{info.name}")
        for key, value in list(vars(module).items()):
            if isinstance(value, numba.core.registry.CPUDispatcher):
                yield module, key, value


def wrap_compiled(make: Callable, package: str = "pisph") -> None:
    """Replace every numba dispatcher that any module of `package` holds by name with `make(dispatcher)`, one
    wrapper per dispatcher. Call it after the loops are compiled: a loop compiled later would find a Python function
    where it calls another loop."""
    wrapped = {}
    for module, key, value in list(_dispatchers(package)):
        if id(value) not in wrapped:
            wrapped[id(value)] = make(value)
        setattr(module, key, wrapped[id(value)])


def find_compiled(package: str, name: str):
    """The dispatcher called `name` in any module of `package` (None if there is none)."""
    return next((value for _, key, value in _dispatchers(package) if key == name), None)
