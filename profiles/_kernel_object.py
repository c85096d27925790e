"""Object code of a numba kernel behind a plain C entry point: the cache-miss half of the
machine-code cache (`profiles._machine_code`; this module imports numba, that one does not).

The entry ``int64 entry(int64 *slots)`` reads the kernel's arguments from the slots
(`profiles._kernel_types`; an array is given as the address of its NumPy object, whose data
pointer, dimensions and strides the entry reads itself, so that a call costs the caller no
``ndarray.ctypes``), calls the kernel's numba dispatcher, writes the results back into the first
slots and returns 0; or returns 3 for an array numba's dispatcher would convert or refuse (not
the dimensions, contiguity, alignment or writability the signature asks), and 2 when the kernel
raised: the caller then repeats the call with numba's dispatcher, which does what it does. It is compiled by numba (its native
function, without numba's Python or C wrappers, which need the interpreter's C-API) behind a few
lines of LLVM IR of our own, and the whole optimised LLVM module, the kernel and its callees linked in, is turned into one relocatable
object by numba's own target machine: the same machine code numba would run.
"""

from __future__ import annotations

import re
from typing import Any, Callable

import llvmlite.binding as ll
import numpy as np
from numba import carray, types
from numba.core.decorators import njit  # numba's own, whatever a test does to numba.njit
from numba.extending import intrinsic
from numpy.lib.stride_tricks import as_strided

from ._elf import undefined_symbols
from ._kernel_types import DATA, DIMENSIONS, FLAGS, NDIM, STRIDES, Array, Scalar, Signature, Tuple


@intrinsic
def _word(typingctx: Any, address: Any) -> Any:
    """The int64 stored at an integer address."""
    if not isinstance(address, types.Integer):
        return None

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        ptr = builder.inttoptr(args[0], context.get_value_type(types.CPointer(types.int64)))
        return builder.load(ptr)

    return types.int64(address), codegen


@intrinsic
def _int(typingctx: Any, address: Any) -> Any:
    """The C int (32 bits) stored at an integer address, as int64."""
    if not isinstance(address, types.Integer):
        return None

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        ptr = builder.inttoptr(args[0], context.get_value_type(types.CPointer(types.int32)))
        return builder.sext(builder.load(ptr), context.get_value_type(types.int64))

    return types.int64(address), codegen


def _pointer(dtype: Any) -> Any:
    """An intrinsic making an integer address a pointer to `dtype`."""
    @intrinsic
    def pointer(typingctx: Any, address: Any) -> Any:
        if not isinstance(address, types.Integer):
            return None

        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            return builder.inttoptr(args[0], context.get_value_type(signature.return_type))

        return types.CPointer(dtype)(address), codegen

    return pointer


_doubles, _longs = _pointer(types.float64), _pointer(types.int64)


def entry_source(sig: Signature) -> str:
    """Python source of the entry for `sig` (module notes), to be compiled by ``numba.cfunc``."""
    lines = ["def entry(slots):", f"    s = carray(slots, ({max(len(sig.arg_slots), len(sig.result_slots), 1)},))",
             "    d = s.view(float64)"]
    pos = 0
    names = []

    def scalar(t: Scalar, at: int) -> str:
        return f"d[{at}]" if t.name == "float64" else (f"s[{at}] != 0" if t.name == "boolean" else f"s[{at}]")

    for i, arg in enumerate(sig.args):
        if isinstance(arg, Array):
            obj = f"s[{pos}]"
            # numba's dispatcher would convert or refuse an array without these: the caller's
            # fallback (result 3) asks it
            lines.append(f"    if _int({obj} + {NDIM}) != {arg.ndim} or _int({obj} + {FLAGS}) & {arg.flags} != {arg.flags}:")
            lines.append("        return 3")
            dims = [f"_word(_word({obj} + {DIMENSIONS}) + {8 * j})" for j in range(arg.ndim)]
            data = f"{'_doubles' if arg.dtype.name == 'float64' else '_longs'}(_word({obj} + {DATA}))"
            if arg.layout == "C":
                expr = f"carray({data}, ({', '.join(dims)},))"
            else:
                strides = [f"_word(_word({obj} + {STRIDES}) + {8 * j})" for j in range(arg.ndim)]
                expr = f"as_strided(carray({data}, (1,)), ({', '.join(dims)},), ({', '.join(strides)},))"
        elif isinstance(arg, Tuple):
            expr = "(" + "".join(f"{scalar(t, pos + j)}, " for j, t in enumerate(arg.items)) + ")"
        else:
            expr = scalar(arg, pos)
        pos += len(arg.slots)
        lines.append(f"    a{i} = {expr}")
        names.append(f"a{i}")
    lines.append(f"    r = kernel({', '.join(names)})")
    results = sig.result.items if isinstance(sig.result, Tuple) else (sig.result,) if isinstance(sig.result, Scalar) else ()
    for j, t in enumerate(results):
        value = f"r[{j}]" if isinstance(sig.result, Tuple) else "r"
        lines.append(f"    d[{j}] = {value}" if t.name == "float64" else
                     f"    s[{j}] = 1 if {value} else 0" if t.name == "boolean" else f"    s[{j}] = {value}")
    lines.append("    return 0")
    return "\n".join(lines) + "\n"


# Numba's array views carry a reference-count decrement whose destructor call is reached only
# for an array that owns its memory; the entry's arrays are views of the caller's memory (no
# meminfo), so the destructor is unreachable, and the object is made self-contained by a body
# that traps instead of the runtime's function (which lives in numba's extension, not loadable
# without numba).
_DTOR = re.compile(r"^declare void @NRT_MemInfo_call_dtor\((\w+)\)[^\n]*$", re.MULTILINE)
_FOREIGN = ("Py", "_Py", "NRT_", "numba_")


# The C entry around numba's native function, whose convention is ``status = fn(&result,
# &exception, args...)`` with status 0 for a normal return: anything else (the kernel raised)
# becomes the entry's result 2, and the caller repeats the call with numba's dispatcher.
_ENTRY_IR = """
define i64 @{entry}(ptr %slots) {{
  %result = alloca i64
  %exception = alloca ptr
  store i64 0, ptr %result
  %status = call i32 @{native}(ptr %result, ptr %exception, ptr %slots)
  %ok = icmp eq i32 %status, 0
  %value = load i64, ptr %result
  %returned = select i1 %ok, i64 %value, i64 2
  ret i64 %returned
}}
"""


def object_code(kernel: Callable, sig: Signature) -> tuple[bytes, str]:
    """(relocatable object, entry symbol) for the numba dispatcher `kernel` of signature `sig`.

    Raises
    ------
    RuntimeError
        When the compiled module needs numba's runtime or the Python C-API (other than the
        unreachable destructor above), or holds process-specific globals: such code cannot run
        outside the process that compiled it.
    """
    namespace: dict[str, Any] = {"carray": carray, "as_strided": as_strided, "float64": np.float64,
                                 "_word": _word, "_int": _int, "_doubles": _doubles, "_longs": _longs, "kernel": kernel,
                                 "__name__": __name__}
    exec(compile(entry_source(sig), f"<{kernel.__name__} entry>", "exec"), namespace)
    sig_entry = types.int64(types.CPointer(types.int64))
    compiled = njit(sig_entry, nogil=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)(namespace["entry"])
    result = compiled.overloads[sig_entry.args]
    library, native = result.library, result.fndesc.mangled_name
    if library._dynamic_globals:
        raise RuntimeError(f"process-specific globals {library._dynamic_globals}")
    entry = f"profiles_kernel_{kernel.__name__}"
    text = str(library._final_module)
    text = _DTOR.sub(lambda m: f"define internal void @NRT_MemInfo_call_dtor({m.group(1)} %0) {{\n"
                               "  call void @llvm.trap()\n  unreachable\n}", text)
    text += _ENTRY_IR.format(entry=entry, native=native)
    if "declare void @llvm.trap()" not in text:
        text += "\ndeclare void @llvm.trap()\n"
    module = ll.parse_assembly(text)
    module.verify()
    obj = library._codegen._tm.emit_object(module)
    foreign = [name for name in undefined_symbols(obj) if name.startswith(_FOREIGN)]
    if foreign:
        raise RuntimeError(f"needs numba's runtime or the Python C-API: {foreign}")
    return obj, entry
