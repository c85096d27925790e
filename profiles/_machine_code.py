"""A disk cache of the compiled kernels' machine code that a later process loads without
importing numba (~0.3-0.4 s) or initialising numba's compiler (~0.6 s on first call): the
warm half of `profiles._jit.jit_kernel`.

On a miss, numba compiles the kernel as it always did, and `profiles._kernel_object` turns it,
behind a C entry point, into one relocatable ELF object; that is written atomically (temporary
file, then ``os.replace``) to the first writable of: ``$PROFILES_KERNEL_CACHE``; numba's
``$NUMBA_CACHE_DIR``/profiles-kernels or else the ``__pycache__`` beside the kernel's module;
``$XDG_CACHE_HOME`` (or ~/.cache)/profiles-kernels. On a hit, llvmlite alone loads the object
(MCJIT) after every symbol it needs has been resolved in the process, and the kernel is called
through ctypes with its arguments packed into one buffer (`profiles._kernel_types`).

A file serves only the key it was written for, which it holds next to a SHA-256 of the object:
the kernel's module and name, the code of the kernel and its callees as loaded in this process
with the globals numba freezes into it (constants, arrays, the functions it calls), the
signatures, the code building the entry, the numba, llvmlite, NumPy
and Python versions, numba's environment variables, and the CPU's name and features. A file
that does not match, damaged or foreign, is rebuilt. A process that has imported numba already
uses numba's dispatcher (and fills the cache). Anything unusual (another platform,
NUMBA_DISABLE_JIT or a .numba_config.yaml, which numba alone interprets,
``PROFILES_KERNEL_CACHE=off``) leaves the kernel to numba, as does any failure: this cache may
make a start faster, never an answer different (the object code is numba's own).
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import os
import struct
import sys
import threading
from importlib.util import find_spec
from pathlib import Path
from types import CodeType, FunctionType
from typing import Any, Callable, Iterable, Sequence

from ._elf import undefined_symbols
from ._kernel_types import (ALIGNED, C_CONTIGUOUS, DATA, DIMENSIONS, FLAGS, NDIM, STRIDES, TYPES, WRITEABLE, Array,
                            Scalar, Signature, Tuple, usable)

FORMAT = 1
MAGIC = b"profiles kernel object\n"
OFF = "off"
_SKIPPED_ENV = ("NUMBA_CACHE_DIR", "NUMBA_DISABLE_JIT")  # where numba caches does not change code
#: The toolkit's files that decide the machine code besides the kernel: the entry builder, the
#: stand-in types, and numba's options (`profiles._jit`: nogil, error model, no fastmath).
_BUILDER = ("_kernel_object.py", "_kernel_types.py", "_jit.py")
_lock = threading.Lock()
_engines: list[Any] = []  # the loaded code lives as long as its execution engine


def enabled() -> bool:
    """Whether to look for cached machine code at all (module notes)."""
    return (usable() and sys.platform.startswith("linux") and os.environ.get("PROFILES_KERNEL_CACHE") != OFF
            and "NUMBA_DISABLE_JIT" not in os.environ and not os.path.exists(".numba_config.yaml"))


def wanted() -> bool:
    """Whether cached machine code is worth loading: a process that has imported numba (or hidden
    it, None in sys.modules) has numba's dispatcher, the reference, about as cheaply; only a start
    without numba gains. Such a process still fills the cache for the next one."""
    return "numba" not in sys.modules


def mirror(signature: Callable[[Any], Any]) -> Signature | None:
    """The signature function applied to the stand-in types, or None when it asks for more."""
    try:
        sig = signature(TYPES)
    except Exception:  # anything beyond the stand-in: numba reads it
        return None
    return sig if isinstance(sig, Signature) else None


# ---------------------------------------------------------------------------------------- the key
def _names(code: CodeType) -> set[str]:
    """The global names a code object and its nested ones read."""
    names = set(code.co_names)
    for const in code.co_consts:
        if isinstance(const, CodeType):
            names |= _names(const)
    return names


def _code_text(code: CodeType) -> str:
    """A code object as text that is the same in every process (marshal's bytes depend on
    reference counts; a frozenset's order on string hashing)."""
    def const(c: Any) -> str:
        if isinstance(c, CodeType):
            return _code_text(c)
        if isinstance(c, frozenset):
            return "frozenset(" + repr(sorted(map(const, c))) + ")"
        if isinstance(c, tuple):
            return "(" + ", ".join(map(const, c)) + ",)"
        return repr(c)

    return repr((code.co_code, [const(c) for c in code.co_consts], code.co_names, code.co_varnames,
                 code.co_argcount, code.co_kwonlyargcount, code.co_flags, code.co_freevars, code.co_cellvars))


def _digest(fn: Callable, h: Any, seen: set[int]) -> None:
    """Feed `h` with what numba compiles of fn: its code (as it is in this process, whatever its
    file on disk now says), its defaults, and the globals it reads that numba freezes into the
    machine code: constants, arrays, and the functions it calls, followed likewise."""
    if id(fn) in seen:
        return
    seen.add(id(fn))
    h.update(_code_text(fn.__code__).encode())
    h.update(repr(fn.__defaults__).encode())
    for name in sorted(_names(fn.__code__)):
        if name not in fn.__globals__:
            continue
        value = fn.__globals__[name]
        target = getattr(value, "py_func", value)  # a numba dispatcher: the function it compiles
        if isinstance(target, FunctionType):
            h.update(f"\0function {name}\0".encode())
            _digest(target, h, seen)
        elif isinstance(value, (bool, int, float, complex, str, bytes, tuple, type(None))):
            h.update(f"\0{name}={value!r}\0".encode())
        elif type(value).__module__ == "numpy" and hasattr(value, "tobytes"):  # arrays and NumPy scalars
            h.update(f"\0{name}={value.dtype}{getattr(value, 'shape', ())}\0".encode() + value.tobytes())
        # modules and classes: their versions are in the key


def _code_digest(functions: Iterable[Callable]) -> str:
    h = hashlib.sha256()
    seen: set[int] = set()
    for fn in functions:
        _digest(fn, h, seen)
    return h.hexdigest()


def _numba_version() -> str:
    """numba's version file, read without importing numba."""
    spec = find_spec("numba")
    if spec is None or not spec.submodule_search_locations:
        raise LookupError("numba is not installed")
    version = Path(next(iter(spec.submodule_search_locations))) / "_version.py"
    return hashlib.sha256(version.read_bytes()).hexdigest()


def key(fn: Callable, sig: Signature, callees: Sequence[tuple[Callable, Signature]]) -> str:
    """Everything the machine code of fn depends on, as one string (module notes)."""
    import llvmlite
    import llvmlite.binding as ll
    import numpy

    here = Path(__file__).parent
    parts = {
        "format": FORMAT,  # and the code that builds the entry and lays out the slots:
        "builder": [hashlib.sha256((here / m).read_bytes()).hexdigest() for m in _BUILDER],
        "kernel": f"{fn.__module__}.{fn.__qualname__}{sig}",
        "callees": [f"{c.__module__}.{c.__qualname__}{s}" for c, s in callees],
        "code": _code_digest((fn, *(c for c, _ in callees))),
        "numba": _numba_version(), "llvmlite": llvmlite.__version__, "numpy": numpy.__version__,
        "python": sys.version, "machine": os.uname().machine,
        "env": sorted((k, v) for k, v in os.environ.items() if k.startswith("NUMBA_") and k not in _SKIPPED_ENV),
        "cpu": ll.get_host_cpu_name(), "features": ll.get_host_cpu_features().flatten(),
    }
    return json.dumps(parts, sort_keys=True)


# ---------------------------------------------------------------------------------------- the files
def cache_dirs(fn: Callable) -> list[Path]:
    """Where the machine code of fn may be, in the order looked at (module notes)."""
    own = os.environ.get("PROFILES_KERNEL_CACHE")
    if own:
        return [Path(own)]
    numba_dir = os.environ.get("NUMBA_CACHE_DIR")
    module_file = getattr(sys.modules.get(fn.__module__), "__file__", None)
    first = (Path(numba_dir) / "profiles-kernels" if numba_dir
             else Path(module_file).parent / "__pycache__" if module_file else None)
    user = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "profiles-kernels"
    return [d for d in (first, user) if d is not None]


def file_name(fn: Callable, sig: Signature) -> str:
    """One file per kernel and signature: a rebuilt kernel replaces its former machine code."""
    digest = hashlib.sha256(str(sig).encode()).hexdigest()[:12]
    return f"{fn.__module__}.{fn.__qualname__}.{digest}.kernel"


def read(path: Path, want: str) -> tuple[bytes, str] | None:
    """(object, entry symbol) stored in `path` for key `want`, or None: missing, damaged, or
    written for another key."""
    try:
        blob = path.read_bytes()
        if not blob.startswith(MAGIC):
            return None
        size, = struct.unpack_from("<I", blob, len(MAGIC))
        start = len(MAGIC) + 4
        header = json.loads(blob[start:start + size])
        obj = blob[start + size:]
        if header["key"] != want or header["sha256"] != hashlib.sha256(obj).hexdigest():
            return None
        return obj, str(header["symbol"])
    except (OSError, ValueError, KeyError, TypeError, struct.error):
        return None


def write(dirs: Iterable[Path], name: str, want: str, obj: bytes, symbol: str) -> Path | None:
    """Store the object in the first directory that takes it (atomically), or None if none does."""
    header = json.dumps({"key": want, "symbol": symbol, "sha256": hashlib.sha256(obj).hexdigest()}).encode()
    blob = MAGIC + struct.pack("<I", len(header)) + header + obj
    import tempfile

    for d in dirs:
        try:
            d.mkdir(parents=True, exist_ok=True)
            _drop_stale(d, name)
            fd, tmp = tempfile.mkstemp(dir=d, prefix=name + ".", suffix=".tmp")
        except OSError:
            continue
        try:
            with os.fdopen(fd, "wb") as f:
                f.write(blob)
            os.replace(tmp, d / name)  # readers see the old file or the new one, never a part
            return d / name
        except OSError:
            try:
                os.unlink(tmp)
            except OSError:
                pass
    return None


def _drop_stale(d: Path, name: str) -> None:
    """Remove the temporary files of `name` in `d` left by writers killed between creating and
    renaming them (`profiles.fileio.remove_stale_temporaries`: older than 10 minutes)."""
    import glob

    from .fileio import remove_stale_temporaries

    remove_stale_temporaries(d, f"{glob.escape(name)}.*.tmp")


# ---------------------------------------------------------------------------------------- loading
def array_layout_ok() -> bool:
    """Whether NumPy's array objects hold data, dimensions and strides at the offsets the entry
    reads (`profiles._kernel_object`): checked on a strided 2-D probe."""
    import numpy as np

    probe = np.zeros((3, 8))[1:, ::3]
    base = id(probe)
    word = ctypes.c_int64.from_address

    def at(offset: int, count: int) -> tuple[int, ...]:
        p = word(base + offset).value
        return tuple(word(p + 8 * j).value for j in range(count))

    def flags(a: Any) -> int:
        return ctypes.c_int.from_address(id(a) + FLAGS).value

    readonly = np.zeros(3)
    readonly.flags.writeable = False
    return (word(base + DATA).value == probe.__array_interface__["data"][0]
            and ctypes.c_int.from_address(base + NDIM).value == 2
            and at(DIMENSIONS, 2) == probe.shape and at(STRIDES, 2) == probe.strides
            and flags(probe) & (C_CONTIGUOUS | ALIGNED | WRITEABLE) == ALIGNED | WRITEABLE
            and flags(readonly) & (C_CONTIGUOUS | ALIGNED | WRITEABLE) == C_CONTIGUOUS | ALIGNED)


_libraries: list[ctypes.CDLL] = []


def _symbol(name: str) -> int:
    """The address of a C symbol in this process (the C and maths libraries), or 0."""
    if not _libraries:
        for lib in (None, "libm.so.6", "libgcc_s.so.1"):
            try:
                _libraries.append(ctypes.CDLL(lib))
            except OSError:
                pass
    for lib in _libraries:
        try:
            return ctypes.cast(getattr(lib, name), ctypes.c_void_p).value or 0
        except AttributeError:
            continue
    return 0


def load(obj: bytes, symbol: str) -> Callable[[Any], int]:
    """The entry of an object file, loaded by llvmlite's MCJIT, as a ctypes function (which
    releases the GIL while it runs, as numba's nogil kernels do).

    Raises
    ------
    LookupError, ValueError, RuntimeError
        A symbol the object needs is not in this process, the object is not ELF, or LLVM
        refuses it: the caller falls back to numba.
    """
    import llvmlite.binding as ll

    with _lock:
        if not array_layout_ok():
            raise LookupError("NumPy's array object is laid out differently")
        for name in undefined_symbols(obj):
            address = _symbol(name)
            if not address:
                raise LookupError(f"symbol {name} is not in this process")
            ll.add_symbol(name, address)
        ll.initialize_native_target()
        ll.initialize_native_asmprinter()
        machine = ll.Target.from_default_triple().create_target_machine(codemodel="jitdefault")
        engine = ll.create_mcjit_compiler(ll.parse_assembly(""), machine)
        engine.add_object_file(ll.ObjectFileRef.from_data(obj))
        engine.finalize_object()
        address = engine.get_function_address(symbol)
        if not address:
            raise LookupError(f"no {symbol} in the object")
        _engines.append(engine)
    return ctypes.CFUNCTYPE(ctypes.c_int64, ctypes.c_void_p)(address)


# ---------------------------------------------------------------------------------------- calling
def caller(entry: Callable[[Any], int], sig: Signature, fallback: Callable[..., Any],
           name: str = "kernel") -> Callable[..., Any]:
    """A Python function calling `entry` like numba's dispatcher calls the kernel: the same
    arguments, the same results (floats, ints, bools or a tuple of them, or None).

    Arguments the dispatcher would have to convert or refuse (another dtype, a non-contiguous
    array for layout "C", a read-only array for a written one, a list for a tuple, ...), and a
    kernel that raised, go to ``fallback(*args)`` (numba's dispatcher): its answer or exception.
    """
    n = len(sig.arg_slots)
    params = [f"x{i}" for i in range(len(sig.args))]
    checks, values = [], []
    for p, arg in zip(params, sig.args):
        if isinstance(arg, Array):  # the entry checks dimensions and flags (`profiles._kernel_object`)
            dtype = "F8" if arg.dtype.name == "float64" else "I8"  # int64 is two NumPy types, 'l' and 'q'
            checks.append(f"type({p}) is ndarray and ({p}.dtype is {dtype} or {p}.dtype == {dtype})")
            values.append(f"id({p})")
        elif isinstance(arg, Tuple):
            checks.append(f"type({p}) is tuple and len({p}) == {len(arg.items)}")
            checks += [f"type({p}[{j}]) in BOOLS" for j, t in enumerate(arg.items) if t.name == "boolean"]
            values.append(f"*{p}")
        else:
            if arg.name == "boolean":
                checks.append(f"type({p}) in BOOLS")
            values.append(p)
    results = sig.result.items if isinstance(sig.result, Tuple) else (sig.result,) if isinstance(sig.result, Scalar) else ()
    read = [f"bool(r[{j}])" if t.name == "boolean" else f"r[{j}]" for j, t in enumerate(results)]
    returned = ("None" if not results else read[0] if isinstance(sig.result, Scalar)
                else "(" + "".join(v + ", " for v in read) + ")")
    args = ", ".join(params)
    source = "\n".join([
        f"def {name}({args}):",
        f"    if not ({' and '.join(checks) or 'True'}):",
        f"        return fallback({args})",
        "    slots = Slots()",
        "    try:",
        f"        pack(slots, 0, {', '.join(values)})" if values else "        pass",
        "    except (struct.error, TypeError, OverflowError):",
        f"        return fallback({args})",
        "    if entry(slots):",
        f"        return fallback({args})",
        "    r = unpack(slots, 0)" if results else "    pass",
        f"    return {returned}",
    ]) + "\n"
    import numpy as np

    namespace: dict[str, Any] = {
        "ndarray": np.ndarray, "F8": np.dtype(np.float64), "I8": np.dtype(np.int64), "BOOLS": (bool, np.bool_), "struct": struct,
        "Slots": ctypes.c_int64 * max(n, len(sig.result_slots), 1), "pack": struct.Struct("<" + sig.arg_slots).pack_into,
        "unpack": struct.Struct("<" + sig.result_slots).unpack_from, "entry": entry, "fallback": fallback,
    }
    exec(compile(source, f"<{name} machine code>", "exec"), namespace)
    return namespace[name]


# ---------------------------------------------------------------------------------------- the cache
def lookup(fn: Callable, sig: Signature, callees: Sequence[tuple[Callable, Signature]],
           fallback: Callable[..., Any]) -> Callable[..., Any] | None:
    """fn's cached machine code as a callable, or None (a miss, or any reason not to use it)."""
    try:
        want = key(fn, sig, callees)
        name = file_name(fn, sig)
        for d in cache_dirs(fn):
            found = read(d / name, want)
            if found is not None:
                return caller(load(*found), sig, fallback, fn.__name__)
    except Exception:  # any failure leaves the kernel to numba
        return None
    return None


def store(fn: Callable, sig: Signature, callees: Sequence[tuple[Callable, Signature]],
          kernel: Callable) -> Path | None:
    """Write the machine code of numba's dispatcher `kernel` of fn to the cache; where, or None
    when it cannot be (no writable location, or code that needs numba's runtime)."""
    try:
        want = key(fn, sig, callees)
        dirs, name = cache_dirs(fn), file_name(fn, sig)
        for d in dirs:
            if read(d / name, want) is not None:
                return d / name  # already there: a process with numba loaded calls this often

        from ._kernel_object import object_code

        obj, symbol = object_code(kernel, sig)
        undefined_symbols(obj)  # an object this platform's loader cannot read is not stored
        return write(dirs, name, want, obj, symbol)
    except Exception:  # the kernel still runs, compiled by numba
        return None


def with_globals(fn: Callable, names: dict[str, Any]) -> Callable:
    """fn with its global names looked up in fn's globals overlaid by `names` (numba resolves a
    callee by its global name when it compiles the caller)."""
    return FunctionType(fn.__code__, {**fn.__globals__, **names}, fn.__name__, fn.__defaults__, fn.__closure__)
