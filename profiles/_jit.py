"""Compile a kernel with numba, or say why not: the one implementation behind the toolkit's
compiled loops (`platoon.recursion`, `profiles.comfort`'s filters, `evaluation.driveability`'s
scans). Each kernel is plain Python; numba is asked for machine code cached on disk, or for this
process only where no cache location is writable."""

from __future__ import annotations

from typing import Any, Callable


def jit_kernel(fn: Callable, signature: Callable[[Any], Any]) -> tuple[Callable | None, str]:
    """``(compiled fn, "")``, or ``(None, why)`` when numba is missing or fails (``why`` says which),
    or ``(None, "")`` when NUMBA_DISABLE_JIT asks for the Python function.

    `signature` receives ``numba.types`` and returns the kernel's signature: it is built only
    once numba is known to import.
    """
    try:
        import numba
        from numba import types
    except Exception as exc:  # not installed, or e.g. a numba built for another NumPy
        return None, f"numba cannot be imported ({exc})"
    if numba.config.DISABLE_JIT:
        return None, ""
    try:
        sig = signature(types)
        try:
            return numba.njit(sig, cache=True, nogil=True)(fn), ""
        except RuntimeError:  # no writable cache location: compile for this process only
            return numba.njit(sig, nogil=True)(fn), ""
    except Exception as exc:
        return None, f"numba cannot compile {fn.__module__} ({exc})"
