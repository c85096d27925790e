"""Names of a package loaded on first use (PEP 562 module ``__getattr__``), one implementation
for `profiles`, `platoon`, `evaluation` and `evaluation.sweep`: their command lines' ``--help``
must not pay for numpy, scipy, numba or casadi."""

from __future__ import annotations

import sys
from importlib import import_module
from typing import Any, Callable, Iterable, Mapping


def lazy_names(package: str, names: Mapping[str, str], modules: Iterable[str] = ()
               ) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``(__getattr__, __dir__)`` for `package`: ``names`` maps an attribute to the submodule that
    defines it, ``modules`` are submodules offered as attributes. A name once loaded is stored in
    the package, so later look-ups do not come back here."""
    modules = tuple(modules)

    def __getattr__(name: str) -> Any:
        if name in modules:
            return import_module(f".{name}", package)
        if name in names:
            value = getattr(import_module(f".{names[name]}", package), name)
            setattr(sys.modules[package], name, value)
            return value
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__() -> list[str]:
        return sorted(set(vars(sys.modules[package])) | set(names) | set(modules))

    return __getattr__, __dir__
