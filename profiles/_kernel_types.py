"""A stand-in for the part of ``numba.types`` the toolkit's kernel signatures use, so that a
kernel's signature can be read (for the machine-code cache's key, and to pack its arguments)
without importing numba, and turned into numba's types when numba is needed after all.

A signature is written once, as a function of a ``types`` namespace (`profiles._jit.jit_kernel`);
given `TYPES` instead of ``numba.types`` it builds a `Signature` of this module. Anything beyond
what is mirrored here (other dtypes, records, lists, ...) raises AttributeError or TypeError:
the caller then takes numba's own path.

Every argument and result is laid out as 8-byte *slots* of one int64 buffer shared with the
machine code (`profiles._machine_code`): an array as the address of its NumPy object (the
machine code reads the data pointer, shape and strides from it); a float64 as its IEEE bits; an integer as itself; a boolean as
0 or 1; a tuple as its elements in order.
"""

from __future__ import annotations

import sys
from typing import Any

#: Offsets [bytes] in NumPy's array object (PyArrayObject_fields, after the 16-byte object
#: header) of the data pointer, the number of dimensions (int), the dimensions pointer, the
#: strides pointer and the flags (int), which the machine code reads. Checked against the
#: running NumPy before any object code is used (`profiles._machine_code.array_layout_ok`).
DATA, NDIM, DIMENSIONS, STRIDES, FLAGS = 16, 24, 32, 40, 64
#: NumPy's flag bits (NPY_ARRAY_C_CONTIGUOUS, _ALIGNED, _WRITEABLE): what numba's dispatcher
#: asks of an array for a C-layout, an aligned and a written parameter.
C_CONTIGUOUS, ALIGNED, WRITEABLE = 0x1, 0x100, 0x400


class _Value:
    """Equality and hashing by the fields (plain classes: a dataclass costs a command's start-up
    ~3 ms apiece)."""

    __slots__ = ()

    def _fields(self) -> tuple:
        return tuple(getattr(self, n) for n in self.__slots__)

    def __eq__(self, other: object) -> bool:
        return type(other) is type(self) and other._fields() == self._fields()  # type: ignore[attr-defined]

    def __hash__(self) -> int:
        return hash((type(self).__name__, self._fields()))

    def __repr__(self) -> str:
        return f"{type(self).__name__}{self._fields()!r}"


class Scalar(_Value):
    """float64, int64/intp or boolean."""

    __slots__ = ("name",)

    def __init__(self, name: str):
        self.name = name

    @property
    def slots(self) -> str:
        """The struct format of its slots: 'd' for float64, 'q' for the integers and booleans."""
        return "d" if self.name == "float64" else "q"

    def __str__(self) -> str:
        return self.name

    def numba(self, types: Any) -> Any:
        """The numba type."""
        return getattr(types, self.name)

    def __call__(self, *args: Any) -> Signature:
        return Signature(self, tuple(_check(a) for a in args))


class Array(_Value):
    """A float64 or int64 array of 1 or 2 dimensions, layout "C" (C-contiguous) or "A" (any strides)."""

    __slots__ = ("dtype", "ndim", "layout", "readonly")

    def __init__(self, dtype: Scalar, ndim: int, layout: str = "A", readonly: bool = False):
        self.dtype, self.ndim, self.layout, self.readonly = dtype, ndim, layout, readonly
        if not isinstance(dtype, Scalar) or self.dtype.name not in ("float64", "int64") or self.ndim not in (1, 2) or self.layout not in ("C", "A"):
            raise TypeError(f"no machine-code slots for {self}")

    @property
    def slots(self) -> str:
        return "q"

    def __str__(self) -> str:
        return f"array({self.dtype}, {self.ndim}d, {self.layout}{', readonly' if self.readonly else ''})"

    @property
    def flags(self) -> int:
        """The NumPy flags an argument must have."""
        return ALIGNED | (C_CONTIGUOUS if self.layout == "C" else 0) | (0 if self.readonly else WRITEABLE)

    def numba(self, types: Any) -> Any:
        return types.Array(self.dtype.numba(types), self.ndim, self.layout, readonly=self.readonly)


class Tuple(_Value):
    """A tuple of scalars (UniTuple: all of one type)."""

    __slots__ = ("items", "uniform")

    def __init__(self, items: tuple[Scalar, ...], uniform: bool = False):
        self.items, self.uniform = items, uniform
        if not all(isinstance(t, Scalar) for t in self.items):
            raise TypeError("tuples of scalars only")

    @property
    def slots(self) -> str:
        return "".join(t.slots for t in self.items)

    def __str__(self) -> str:
        return f"({', '.join(map(str, self.items))})"

    def numba(self, types: Any) -> Any:
        if self.uniform:
            return types.UniTuple(self.items[0].numba(types), len(self.items))
        return types.Tuple(tuple(t.numba(types) for t in self.items))

    def __call__(self, *args: Any) -> Signature:
        return Signature(self, tuple(_check(a) for a in args))


class Void(_Value):
    """No result."""

    __slots__ = ()
    slots = ""

    def __str__(self) -> str:
        return "none"

    def numba(self, types: Any) -> Any:
        return types.void

    def __call__(self, *args: Any) -> Signature:
        return Signature(self, tuple(_check(a) for a in args))


class Signature(_Value):
    """result(args): what a kernel takes and returns."""

    __slots__ = ("result", "args")

    def __init__(self, result: Scalar | Tuple | Void, args: tuple[Scalar | Array | Tuple, ...]):
        self.result, self.args = result, args

    def __str__(self) -> str:
        return f"{self.result}({', '.join(map(str, self.args))})"

    def numba(self, types: Any) -> Any:
        """The numba signature."""
        return self.result.numba(types)(*(a.numba(types) for a in self.args))

    @property
    def arg_slots(self) -> str:
        return "".join(a.slots for a in self.args)

    @property
    def result_slots(self) -> str:
        return self.result.slots


def _check(arg: Any) -> Any:
    if not isinstance(arg, (Scalar, Array, Tuple)):
        raise TypeError(f"no machine-code slots for {arg!r}")
    return arg


class _Types:
    """The mirrored subset of ``numba.types`` (module notes)."""

    float64 = Scalar("float64")
    int64 = Scalar("int64")
    # numba's intp is int64 on the 64-bit platforms the cache serves (`usable`)
    intp = Scalar("int64")
    boolean = Scalar("boolean")
    void = Void()
    none = void

    @staticmethod
    def Array(dtype: Scalar, ndim: int, layout: str = "A", readonly: bool = False) -> Array:
        return Array(dtype, ndim, layout, readonly)

    @staticmethod
    def UniTuple(dtype: Scalar, count: int) -> Tuple:
        return Tuple((dtype,) * count, uniform=True)

    @staticmethod
    def Tuple(items: Any) -> Tuple:
        return Tuple(tuple(items))


#: Give this to a signature function in place of ``numba.types``.
TYPES = _Types()


def usable() -> bool:
    """Whether the slot layout holds on this interpreter: 64-bit pointers and integers, little-endian."""
    return sys.maxsize == 2**63 - 1 and sys.byteorder == "little"
