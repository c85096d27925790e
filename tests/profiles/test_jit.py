"""`profiles._jit` and its machine-code cache (`profiles._machine_code`): the object code loaded
without numba computes what numba's dispatcher and the Python function compute, bit for bit, on
every kernel the toolkit's public functions call; a warm start does not import numba; a damaged
or foreign cache file is rebuilt; an unwritable cache leaves the kernel to numba; NUMBA_DISABLE_JIT
still asks for the Python function."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from profiles import _jit, _machine_code, fileio
from profiles._elf import undefined_symbols
from profiles._kernel_object import object_code

numba = pytest.importorskip("numba")
pytestmark = pytest.mark.skipif(not _machine_code.enabled(), reason="the machine-code cache serves 64-bit Linux")
ROOT = Path(__file__).resolve().parents[2]


# ------------------------------------------------------------------------ kernels of this test
def mixed(a, b, k, n, flag, t, out):
    """A kernel with one argument of every kind the cache lays out (2-D C, 1-D A, int64, intp,
    boolean, a tuple) and a tuple result; raises ZeroDivisionError (numba's error model) when b
    is empty."""
    acc = 0.0
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            v = a[i, j] * t[0] + b[j % b.shape[0]] * t[1]
            out[i, j] = v if flag else -v
            acc += v
    return acc, k + n, acc > 0.0


def mixed_signature(types):
    f8 = types.float64
    return types.Tuple((f8, types.int64, types.boolean))(
        types.Array(f8, 2, "C", readonly=True), types.Array(f8, 1, "A", readonly=True), types.int64, types.intp,
        types.boolean, types.UniTuple(f8, 2), types.Array(f8, 2, "A"))


def scale(x, c, y):
    """y = c x over a strided 2-D view (no result)."""
    for i in range(x.shape[0]):
        for j in range(x.shape[1]):
            y[i, j] = c * x[i, j]


def scale_signature(types):
    return types.void(types.Array(types.float64, 2, "A", readonly=True), types.float64,
                      types.Array(types.float64, 2, "C"))


_HALF = 0.5


def _inner(x, k):
    """A callee, found by its global name."""
    return x[k] * x[k] - _HALF


def outer(x):
    """A kernel calling `_inner`."""
    s = 0.0
    for k in range(x.shape[0]):
        s += _inner(x, k)
    return s


def _vector(types):
    return types.Array(types.float64, 1, "C", readonly=True)


CALLEES = ((_inner, lambda types: types.float64(_vector(types), types.int64)),)


def _mixed_args(rng, rows=3, cols=5, flag=True, b=None):
    a = rng.normal(size=(rows, cols))
    a.setflags(write=False)
    b = rng.normal(size=2 * cols)[::-2] if b is None else b  # negative strides
    return a, b, 7, 2**40, flag, (0.5, -1.25), np.empty((rows, cols))


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """An empty cache directory of its own, used even though numba is loaded in this process."""
    monkeypatch.setenv("PROFILES_KERNEL_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(_machine_code, "wanted", lambda: True)
    return tmp_path / "cache"


def _bits(x):
    """x as its bits: floats (Python's or NumPy's) as their 8 bytes, NaNs included; arrays as
    their shape and bytes; tuples element by element."""
    if isinstance(x, tuple):
        return tuple(_bits(v) for v in x)
    if isinstance(x, np.ndarray):
        return x.shape, x.tobytes()
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (float, np.floating)):
        return np.float64(x).tobytes()
    return x


def _same(x, y) -> bool:
    """Bit for bit (`_bits`)."""
    return _bits(x) == _bits(y)


def _kinds(x):
    """The Python types of a result, which numba's dispatcher and the machine code share."""
    return tuple(map(_kinds, x)) if isinstance(x, tuple) else type(x)


def _copy(x):
    if not isinstance(x, np.ndarray):
        return x
    c = x.copy()
    c.setflags(write=x.flags.writeable)
    return c


# ------------------------------------------------------------------------ the toolkit's kernels
def _loaders():
    """The lru-cached functions that obtain a kernel through `jit_kernel` (cleared so that they ask again)."""
    found = []
    for name, module in list(sys.modules.items()):
        if module is None or not name.startswith(("profiles", "platoon", "evaluation")):
            continue
        for value in vars(module).values():
            wrapped = getattr(value, "__wrapped__", None)
            if hasattr(value, "cache_clear") and "jit_kernel" in getattr(getattr(wrapped, "__code__", None), "co_names", ()):
                found.append(value)
    return found


@pytest.fixture(scope="module")
def recorded():
    """{kernel: (signature, callees, [arguments of its first calls])} for the kernels behind a small
    convoy simulation, the comfort filters, the driveability measures and an acceleration grid (int64
    run counts), run on numba's dispatcher."""
    import platoon
    import profiles
    from evaluation import driveability
    from profiles import comfort, kinematics

    real = _jit.jit_kernel
    calls: dict = {}

    def recording(fn, signature, **kw):
        kernel, why = real(fn, signature, **kw)
        if kernel is None:
            return kernel, why

        def proxy(*args):
            snapshot = [_copy(a) for a in args]
            result = kernel(*args)
            calls.setdefault(fn, (signature, kw.get("callees", ()), []))[2].append(snapshot)
            return result

        return proxy, why

    mp = pytest.MonkeyPatch()
    mp.setattr(_jit, "jit_kernel", recording)
    for loader in _loaders():
        loader.cache_clear()
    try:
        ramp = profiles.ramp(distance=200.0, vmax=12.0, accel=2.0)
        convoy = platoon.Platoon((platoon.Vehicle(), platoon.Vehicle(max_accel=1.0), platoon.Vehicle(delay=0.0)),
                                 (platoon.Controller.new(0.6), platoon.Controller.original(0.6, "none"),
                                  platoon.Controller.original(0.6, "ideal")))
        res = platoon.simulate(ramp, convoy, dt=0.01)
        t = np.arange(4000) * 1e-3
        a = np.sin(t * 3.0) * np.exp(-t)
        comfort.vdv(a, 1e-3)
        comfort.weighted(a, 1e-3, "wd")
        comfort.filter_trusted(np.stack([a, -a]), 1e-3, "wk")  # rows at once: the 2-D filter
        driveability.driveability_measures(t, a)
        kinematics.accel_grid(np.array([0.5, 1.0, 0.5]), np.array([2.0, 0.0, -2.0]), 1e-3, np.array([0.0, 1.0, 1.0]))
        driveability.min_time_gap(np.linspace(5.0, 1.0, 400), np.linspace(0.0, 12.0, 400))
        assert res.summaries
    finally:
        mp.undo()
        for loader in _loaders():
            loader.cache_clear()  # later tests get the real kernels again
    return calls


def test_the_public_functions_reach_the_kernels(recorded):
    """The recording sees the recursion and at least two more kernels (else the next test would
    prove little)."""
    names = {fn.__name__ for fn in recorded}
    assert "vehicle_steps" in names and len(names) >= 3, names


def test_the_stand_in_signature_is_numbas(recorded):
    """The signature read without numba (`profiles._kernel_types`) turns into the very signature numba is given."""
    for fn, (signature, callees, _) in recorded.items():
        assert _machine_code.mirror(signature).numba(numba.types) == signature(numba.types), fn.__name__
        for _, callee_signature in callees:
            assert _machine_code.mirror(callee_signature).numba(numba.types) == callee_signature(numba.types)


def test_object_code_is_numbas_and_pythons_bit_for_bit(recorded, cache):
    """Every recorded call, repeated on the machine code loaded from the cache, numba's
    dispatcher and the Python function: the same results and the same arrays written, bit for
    bit; and the machine code answered itself (its fallback to numba was never asked)."""
    for fn, (signature, callees, snapshots) in recorded.items():
        sig = _machine_code.mirror(signature)
        callee_sigs = [(c, _machine_code.mirror(s)) for c, s in callees]
        dispatcher = _jit.numba_kernel(fn, signature, callees)[0]
        obj, symbol = object_code(dispatcher, sig)  # what `_machine_code.store` writes, its errors raised here
        assert _machine_code.write([cache], _machine_code.file_name(fn, sig), _machine_code.key(fn, sig, callee_sigs),
                                   obj, symbol) is not None
        asked = []

        def fallback(*args, asked=asked, dispatcher=dispatcher):
            asked.append(args)
            return dispatcher(*args)

        loaded = _machine_code.lookup(fn, sig, callee_sigs, fallback)
        assert loaded is not None and not hasattr(loaded, "overloads"), fn.__name__
        python = _machine_code.with_globals(fn, {c.__name__: c for c, _ in callees}) if callees else fn
        for snapshot in snapshots[:3]:
            runs = [[_copy(a) for a in snapshot] for _ in range(3)]
            results = [f(*args) for f, args in zip((loaded, dispatcher, python), runs)]
            assert _same(results[0], results[1]) and _same(results[0], results[2]), fn.__name__
            assert _kinds(results[0]) == _kinds(results[1]), fn.__name__
            for x, y, z in zip(*runs):
                assert _same(x, y) and _same(x, z), fn.__name__
        assert not asked, fn.__name__


# ------------------------------------------------------------------------ the jit_kernel path
def test_a_miss_compiles_with_numba_and_the_next_call_loads_the_object(cache):
    first, why = _jit.jit_kernel(mixed, mixed_signature)
    assert why == "" and hasattr(first, "overloads")  # numba's dispatcher, this time
    assert len(list(cache.glob("*.kernel"))) == 1
    second, why = _jit.jit_kernel(mixed, mixed_signature)
    assert why == "" and not hasattr(second, "overloads")
    rng = np.random.default_rng(3)
    for flag in (True, False):
        runs = [list(_mixed_args(np.random.default_rng(3), flag=flag)) for _ in range(3)]
        results = [f(*args) for f, args in zip((second, first, mixed), runs)]
        assert _same(results[0], results[1]) and _same(results[0], results[2])
        assert _kinds(results[0]) == _kinds(results[1]) == (float, int, bool)
        assert _same(runs[0][-1], runs[1][-1]) and _same(runs[0][-1], runs[2][-1])
    x = rng.normal(size=(4, 6))[:, ::2]  # a strided view, no result
    outs = [np.empty((4, 3)) for _ in range(2)]
    loaded = _jit.jit_kernel(scale, scale_signature)[0]
    assert hasattr(loaded, "overloads")
    loaded = _jit.jit_kernel(scale, scale_signature)[0]
    assert loaded(x, 1.5, outs[0]) is None and not hasattr(loaded, "overloads")
    scale(x, 1.5, outs[1])
    assert _same(outs[0], outs[1])


def test_a_kernel_with_callees_is_cached_with_them(cache):
    """`callees` are compiled first and seen by their global names: the object holds them, and
    the key names them (a callee of another signature is another key)."""
    signature = lambda types: types.float64(_vector(types))
    first = _jit.jit_kernel(outer, signature, callees=CALLEES)[0]
    loaded = _jit.jit_kernel(outer, signature, callees=CALLEES)[0]
    assert hasattr(first, "overloads") and not hasattr(loaded, "overloads")
    x = np.random.default_rng(8).normal(size=1001)
    assert _same(loaded(x), first(x)) and _same(loaded(x), outer(x))
    sig = _machine_code.mirror(signature)
    other = ((_inner, lambda types: types.float64(types.Array(types.float64, 1, "A", readonly=True), types.int64)),)
    assert (_machine_code.key(outer, sig, [(c, _machine_code.mirror(s)) for c, s in CALLEES])
            != _machine_code.key(outer, sig, [(c, _machine_code.mirror(s)) for c, s in other]))


def test_the_key_follows_what_numba_compiles(monkeypatch):
    """The key changes with a constant a callee reads and with the code of a function the kernel
    calls (numba freezes both into the machine code), and not otherwise."""
    signature = _machine_code.mirror(lambda types: types.float64(_vector(types)))
    callees = [(c, _machine_code.mirror(s)) for c, s in CALLEES]
    base = _machine_code.key(outer, signature, callees)
    assert _machine_code.key(outer, signature, callees) == base
    monkeypatch.setitem(globals(), "_HALF", 0.25)
    assert _machine_code.key(outer, signature, callees) != base
    monkeypatch.setitem(globals(), "_HALF", 0.5)
    assert _machine_code.key(outer, signature, []) != _machine_code.key(outer, signature, callees)
    base = _machine_code.key(outer, signature, [])
    monkeypatch.setitem(globals(), "_inner", lambda x, k: x[k])
    assert _machine_code.key(outer, signature, []) != base


def test_arguments_the_entry_does_not_take_get_numbas_answer(cache):
    """A non-contiguous array for a C-layout argument, a read-only one to write, float32 data, a
    list for a tuple, a wrong-sized tuple: the machine code hands each to numba's dispatcher,
    which refuses them (TypeError) exactly as without the cache; an int for a float converts."""
    dispatcher = _jit.jit_kernel(mixed, mixed_signature)[0]
    loaded = _jit.jit_kernel(mixed, mixed_signature)[0]
    assert not hasattr(loaded, "overloads")
    good = _mixed_args(np.random.default_rng(5))
    readonly_out = np.empty((3, 5))
    readonly_out.setflags(write=False)
    bad = [(good[0].T.copy().T,) + good[1:], good[:6] + (readonly_out,), (good[0].astype(np.float32),) + good[1:],
           good[:5] + ([0.5, -1.25],) + good[6:], good[:5] + ((0.5, -1.25, 2.0),) + good[6:]]
    for args in bad:
        for kernel in (dispatcher, loaded):
            with pytest.raises(TypeError):
                kernel(*args)
    runs = [list(good[:5]) + [(1, -2)] + [np.empty((3, 5))] for _ in range(2)]
    assert _same(loaded(*runs[0]), dispatcher(*runs[1])) and _same(runs[0][-1], runs[1][-1])


def test_a_kernel_that_raises_raises_what_numba_raises(cache):
    dispatcher = _jit.jit_kernel(mixed, mixed_signature)[0]
    loaded = _jit.jit_kernel(mixed, mixed_signature)[0]
    assert not hasattr(loaded, "overloads")
    args = _mixed_args(np.random.default_rng(1), b=np.empty(0))
    for kernel in (dispatcher, loaded, mixed):
        with pytest.raises(ZeroDivisionError):
            kernel(*args)


@pytest.mark.parametrize("damage", ["garbage", "truncated", "flipped", "foreign"])
def test_a_damaged_or_foreign_cache_file_is_rebuilt(cache, damage):
    _jit.jit_kernel(mixed, mixed_signature)
    path, = cache.glob("*.kernel")
    good = path.read_bytes()
    if damage == "garbage":
        path.write_bytes(b"\x7fELF" + bytes(100))
    elif damage == "truncated":
        path.write_bytes(good[:len(good) // 2])
    elif damage == "flipped":  # one bit of the object: the checksum no longer holds
        path.write_bytes(good[:-40] + bytes([good[-40] ^ 1]) + good[-39:])
    else:  # another kernel's file under this name: a sound file for another key
        _jit.jit_kernel(scale, scale_signature)
        other, = (p for p in cache.glob("*.kernel") if p != path)
        path.write_bytes(other.read_bytes())
    kernel, why = _jit.jit_kernel(mixed, mixed_signature)
    assert why == "" and hasattr(kernel, "overloads")  # not loaded: compiled by numba again ...
    assert path.read_bytes() != b"" and _machine_code.read(path, _machine_code.key(
        mixed, _machine_code.mirror(mixed_signature), [])) is not None  # ... and the file rewritten
    loaded = _jit.jit_kernel(mixed, mixed_signature)[0]
    assert not hasattr(loaded, "overloads")
    runs = [list(_mixed_args(np.random.default_rng(2))) for _ in range(2)]
    assert _same(loaded(*runs[0]), mixed(*runs[1]))


def test_an_unwritable_cache_leaves_the_kernel_to_numba(tmp_path, monkeypatch):
    """No directory can be made under a regular file (as for a read-only install, whatever the
    user's rights): jit_kernel still returns numba's compiled kernel, without a warning."""
    blocker = tmp_path / "file"
    blocker.write_text("")
    monkeypatch.setenv("PROFILES_KERNEL_CACHE", str(blocker / "cache"))
    monkeypatch.setattr(_machine_code, "wanted", lambda: True)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        kernel, why = _jit.jit_kernel(mixed, mixed_signature)
    assert why == "" and hasattr(kernel, "overloads")
    assert _machine_code.store(mixed, _machine_code.mirror(mixed_signature), [], kernel) is None
    runs = [list(_mixed_args(np.random.default_rng(4))) for _ in range(2)]
    assert _same(kernel(*runs[0]), mixed(*runs[1]))


def test_a_killed_writers_temporary_file_is_removed_and_a_live_ones_kept(tmp_path):
    """A writer killed between creating its temporary file and renaming it leaves the file
    behind; the next write of that kernel removes it once it is older than STALE_SECONDS, and
    leaves a fresh one (another process writing now) and other kernels' files alone."""
    name = "pkg.kernel[1].abc.kernel"  # glob metacharacters in the name are taken literally
    stale, live = tmp_path / f"{name}.x1.tmp", tmp_path / f"{name}.x2.tmp"
    other = tmp_path / "pkg.other.abc.kernel.x3.tmp"
    for f in (stale, live, other):
        f.write_bytes(b"part")
    old = os.path.getmtime(stale) - fileio.STALE_SECONDS - 5
    os.utime(stale, (old, old))
    os.utime(other, (old, old))
    path = _machine_code.write([tmp_path], name, "key", b"\x7fELF", "entry")
    assert path == tmp_path / name and _machine_code.read(path, "key") == (b"\x7fELF", "entry")
    assert not stale.exists() and live.exists() and other.exists()


def test_an_object_needing_a_symbol_this_process_lacks_is_refused():
    """LLVM's loader would abort the process on an unresolved symbol: `load` raises instead."""
    import llvmlite.binding as ll

    ll.initialize_native_target()
    ll.initialize_native_asmprinter()
    module = ll.parse_assembly("declare i64 @profiles_no_such_symbol()\n"
                               "define i64 @entry(ptr %s) {\n  %v = call i64 @profiles_no_such_symbol()\n  ret i64 %v\n}\n")
    obj = ll.Target.from_default_triple().create_target_machine(codemodel="jitdefault").emit_object(module)
    assert "profiles_no_such_symbol" in undefined_symbols(obj)
    with pytest.raises(LookupError, match="profiles_no_such_symbol"):
        _machine_code.load(obj, "entry")
    with pytest.raises(ValueError):
        undefined_symbols(b"\xcf\xfa\xed\xfe" + bytes(60))  # a Mach-O header


# ------------------------------------------------------------------------ fresh processes
_PROBE = textwrap.dedent("""
    import hashlib, json, sys
    import numpy as np
    import platoon, profiles
    from platoon import recursion
    ramp = profiles.ramp(distance=200.0, vmax=12.0, accel=2.0)
    convoy = platoon.Platoon((platoon.Vehicle(), platoon.Vehicle(max_accel=1.0), platoon.Vehicle(delay=0.0)),
                             (platoon.Controller.new(0.6), platoon.Controller.original(0.6, "none"),
                              platoon.Controller.original(0.6, "ideal")))
    res = platoon.simulate(ramp, convoy, dt=0.01)
    digest = hashlib.sha256(b"".join(np.ascontiguousarray(x).tobytes() for x in (res.x, res.v, res.a, res.u))).hexdigest()
    print(json.dumps({"numba": "numba" in sys.modules, "python": recursion.stepper() is recursion.vehicle_steps,
                      "digest": digest, "summaries": repr(res.summaries)}))
""")


def _probe(env: dict) -> dict:
    proc = subprocess.run([sys.executable, "-c", _PROBE], check=False, capture_output=True, text=True, timeout=600,
                          env={**os.environ, **env}, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def warm(tmp_path_factory):
    """A cache filled by a first process (which compiles with numba), and that process's answer."""
    env = {"PROFILES_KERNEL_CACHE": str(tmp_path_factory.mktemp("kernels"))}
    env.pop("NUMBA_DISABLE_JIT", None)
    cold = _probe(env)
    assert cold["numba"] and not cold["python"]
    return env, cold


def test_a_warm_start_does_not_import_numba_and_gives_the_same_answer(warm):
    env, cold = warm
    again = _probe(env)
    assert not again["numba"] and not again["python"]
    assert again["digest"] == cold["digest"] and again["summaries"] == cold["summaries"]


def test_numba_disable_jit_still_gives_the_python_function(warm):
    env, cold = warm
    plain = _probe({**env, "NUMBA_DISABLE_JIT": "1"})
    assert plain["python"]
    assert plain["digest"] == cold["digest"] and plain["summaries"] == cold["summaries"]
