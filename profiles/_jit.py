"""Compile a kernel with numba, or say why not: the one implementation behind the toolkit's
compiled loops (`platoon.recursion`, `profiles.comfort`'s filters, `evaluation.driveability`'s
scans). Each kernel is plain Python; numba is asked for machine code cached on disk, or for this
process only where no cache location is writable.

A process that finds the kernel's machine code in the toolkit's own cache
(`profiles._machine_code`) runs it without importing numba at all: a command's start-up no
longer pays ~1 s for numba's import and the initialisation of its compiler. The first process
(or one after an edit of the kernel's module, or an upgrade) compiles with numba and fills
that cache; the results are the same either way (the same machine code).
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

from . import _machine_code

#: A kernel's signature, written against a ``types`` namespace (numba's, or the stand-in of
#: `profiles._kernel_types`): ``lambda types: types.float64(types.Array(types.float64, 1, "C"))``.
SignatureFn = Callable[[Any], Any]


def jit_kernel(fn: Callable, signature: SignatureFn, *,
               callees: Sequence[tuple[Callable, SignatureFn]] = ()) -> tuple[Callable | None, str]:
    """``(compiled fn, "")``, or ``(None, why)`` when numba is missing or fails (``why`` says which),
    or ``(None, "")`` when NUMBA_DISABLE_JIT asks for the Python function.

    `signature` receives a ``types`` namespace and returns the kernel's signature: numba's types
    once numba is known to import, or first a stand-in for float64, int64, intp, boolean, void,
    1-D and 2-D float64 Array, UniTuple and Tuple, to find the machine code cached without numba.

    `callees` are functions fn calls by their global name, each with its signature: each is
    compiled in turn and seen, by name, by the later ones and by fn (their machine code is linked
    into fn's). The compiled fn takes the same arguments as fn and returns the same results,
    whichever way it was obtained.

    A kernel and its callees read functions and constants of their own module only (or of
    math and NumPy): numba's own disk cache, which a miss may load from, notices an edit of
    the kernel's file but not of another module's, and the machine code then stored would be
    that stale code under the current key. A kernel must also not raise after writing into its
    arrays: a kernel that raises is run again by numba's dispatcher on the same arrays.
    """
    sig, callee_sigs = None, None
    if _machine_code.enabled():
        sig = _machine_code.mirror(signature)
        callee_sigs = [(c, _machine_code.mirror(s)) for c, s in callees]
        if sig is None or any(s is None for _, s in callee_sigs):
            sig = None
        elif _machine_code.wanted():
            hit = _machine_code.lookup(fn, sig, callee_sigs, _Fallback(fn, signature, callees))
            if hit is not None:
                return hit, ""
    kernel, why = numba_kernel(fn, signature, callees)
    if kernel is not None and sig is not None:
        _machine_code.store(fn, sig, callee_sigs, kernel)
    return kernel, why


def numba_kernel(fn: Callable, signature: SignatureFn,
                 callees: Sequence[tuple[Callable, SignatureFn]] = ()) -> tuple[Callable | None, str]:
    """fn compiled by numba's dispatcher (module notes and `jit_kernel`), without the machine-code cache."""
    try:
        import numba
        from numba import types
    except Exception as exc:  # not installed, or e.g. a numba built for another NumPy
        return None, f"numba cannot be imported ({exc})"
    if numba.config.DISABLE_JIT:
        return None, ""
    try:
        try:
            return _compile(numba.njit, fn, signature, callees, types, cache=True), ""
        except RuntimeError:  # no writable cache location: compile for this process only
            return _compile(numba.njit, fn, signature, callees, types, cache=False), ""
    except Exception as exc:
        return None, f"numba cannot compile {fn.__module__} ({exc})"


def _compile(njit: Callable, fn: Callable, signature: SignatureFn,
             callees: Sequence[tuple[Callable, SignatureFn]], types: Any, cache: bool) -> Callable:
    names: dict[str, Any] = {}
    for callee, callee_sig in callees:
        names[callee.__name__] = njit(callee_sig(types), cache=cache, nogil=True)(
            _machine_code.with_globals(callee, names) if names else callee)
    target = _machine_code.with_globals(fn, names) if names else fn
    return njit(signature(types), cache=cache, nogil=True)(target)


class _Fallback:
    """numba's dispatcher for a kernel whose machine code came from the cache, compiled on first
    use only (arguments the machine code does not take, or a kernel that raised), or the Python
    function where numba cannot compile it."""

    def __init__(self, fn: Callable, signature: SignatureFn, callees: Sequence[tuple[Callable, SignatureFn]]):
        self._args = fn, signature, callees
        self._kernel: Callable | None = None

    def __call__(self, *args: Any) -> Any:
        if self._kernel is None:
            fn, signature, callees = self._args
            self._kernel = numba_kernel(fn, signature, callees)[0] or fn
        return self._kernel(*args)
