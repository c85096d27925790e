"""`platoon.recursion`: the compiled per-vehicle recursion is its Python source bit for bit, and
where numba cannot be imported, cannot compile, cannot cache or is disabled, `simulate` runs the
Python source with the same results."""

from __future__ import annotations

import sys
import warnings

import numpy as np
import pytest

import profiles
from platoon import Controller, Platoon, Vehicle, recursion, simulate
from platoon.zoh import Zoh

RAMP = profiles.ramp(distance=200.0, vmax=12.0, accel=2.0)
SMALL = Platoon((Vehicle(), Vehicle(max_accel=1.0), Vehicle(delay=0.0)),
                (Controller.new(0.6), Controller.original(0.6, "none"), Controller.original(0.6, "ideal")))


@pytest.fixture
def fresh_stepper(monkeypatch):
    """`recursion.stepper` with an empty cache, emptied again afterwards so that later tests get
    the compiled stepper (the cache is cleared before monkeypatch undoes this test's changes)."""
    recursion.stepper.cache_clear()
    yield recursion.stepper
    recursion.stepper.cache_clear()


@pytest.fixture(scope="module")
def compiled_result():
    """The small case on the compiled path (dt = 0.01, 3 vehicles)."""
    pytest.importorskip("numba")
    assert recursion.stepper() is not recursion.vehicle_steps
    return simulate(RAMP, SMALL, dt=0.01)


def _arguments(n: int, dt: float, m: int, lo: float, hi: float, readonly: bool, moving: bool = False):
    rng = np.random.default_rng(7)
    pa = np.cumsum(rng.normal(size=n)) * 0.05
    pv = np.cumsum(pa) * dt
    pxi = np.cumsum(pv) * dt
    for arr in (pxi, pv, pa):
        arr.setflags(write=not readonly)
    zoh = Zoh.of(0.5, dt).coefficients()
    init, r0 = ((3.0, 0.2, 0.2, 0.2), 4.0 * 0.6 * 3.0) if moving else ((0.0, 0.0, 0.0, 0.0), 0.0)
    return (pxi, pv, pa, (4.0, 2.0, 0.3, 0.7, r0), (4.0, 4.4, 1.2), zoh, float(np.exp(-dt / 0.6)), m, lo, hi, 1e-200,
            init, moving, 100.0)


@pytest.mark.parametrize("m, lo, hi, readonly, moving", [(100, -2e-3, 1e-3, True, False), (0, -np.inf, np.inf, False, False),
                                                         (7, -np.inf, 1e-3, True, False),
                                                         (4000, -np.inf, np.inf, False, False),
                                                         (100, -np.inf, np.inf, False, True)])
def test_compiled_recursion_is_its_python_source_bit_for_bit(m, lo, hi, readonly, moving):
    """numba compiles `vehicle_steps` without reassociating or fusing (no fastmath): the machine
    code gives exactly what the Python source gives, clipping, delay line (longer than the horizon
    in the fourth case), filter, a moving start and the brake hold (last case) included, on
    read-only inputs as on writable ones."""
    pytest.importorskip("numba")
    kernel = recursion.stepper()
    assert kernel is not recursion.vehicle_steps  # numba is a dependency: the compiled path runs here
    n = 4000
    args = _arguments(n, 1e-3, m, lo, hi, readonly, moving)
    py, nb = [np.empty(n) for _ in range(4)], [np.empty(n) for _ in range(4)]
    assert recursion.vehicle_steps(*args, *py) == kernel(*args, *nb)
    assert all(np.array_equal(p, q) for p, q in zip(py, nb))
    if np.isfinite(hi):
        assert py[3].max() == hi  # the limit was active
    if m >= n:
        assert np.all(py[2] == 0.0)  # nothing reached the plant within the horizon


def test_front_below_tiny_is_zero():
    """r is zero before its first sample with |r| >= tiny; from there on it is taken as it is."""
    n = 6
    pxi = np.array([1e-250, -1e-250, 2e-200, 1e-250, 0.0, 0.0])
    zero = np.zeros(n)
    out = [np.empty(n) for _ in range(4)]
    zoh = Zoh.of(0.5, 0.1).coefficients()
    recursion.vehicle_steps(pxi, zero, zero, (1.0, 0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0), zoh, 0.0, 0,
                            -np.inf, np.inf, 1e-200, (0.0, 0.0, 0.0, 0.0), False, 100.0, *out)
    assert list(out[3]) == [0.0, 0.0, 2e-200, 1e-250, 0.0, 0.0]


def test_compiled_without_a_writable_cache(monkeypatch, fresh_stepper):
    """numba refuses cache=True where it finds no writable cache directory; the recursion is then
    compiled for the process alone, without a warning."""
    numba = pytest.importorskip("numba")
    njit = numba.njit
    calls = []

    def no_cache(*args, **kw):
        calls.append(kw.get("cache", False))
        if kw.get("cache"):
            raise RuntimeError("cannot cache function: no locator available")
        return njit(*args, **kw)

    monkeypatch.setattr(numba, "njit", no_cache)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        kernel = fresh_stepper()
    assert calls == [True, False] and kernel is not recursion.vehicle_steps
    out = [np.empty(3) for _ in range(4)]
    ones = np.ones(3)
    assert kernel(ones, ones, ones, (1.0, 0.0, 0.0, 0.0, 0.0), (1.0, 0.0, 0.0), Zoh.of(0.5, 0.1).coefficients(),
                  0.0, 0, -np.inf, np.inf, 1e-200, (0.0, 0.0, 0.0, 0.0), False, 100.0, *out)[0] > 0.0
    assert np.array_equal(out[3], [1.0, 1.0 - out[0][1], 1.0 - out[0][2]])


def _falls_back_once(stepper, match: str) -> None:
    with pytest.warns(RuntimeWarning, match=match) as record:
        assert stepper() is recursion.vehicle_steps
    assert len(record) == 1
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # once per process: the choice is cached
        assert stepper() is recursion.vehicle_steps


def test_without_numba_simulate_runs_the_python_source_with_the_same_results(monkeypatch, fresh_stepper,
                                                                             compiled_result, bit_identical):
    monkeypatch.setitem(sys.modules, "numba", None)  # import numba raises ImportError
    _falls_back_once(fresh_stepper, r"numba cannot be imported .*plain Python")
    assert bit_identical(simulate(RAMP, SMALL, dt=0.01), compiled_result)


def test_numba_that_cannot_compile_leaves_the_python_source(monkeypatch, fresh_stepper, compiled_result,
                                                             bit_identical):
    numba = pytest.importorskip("numba")

    def broken(*args, **kw):
        raise ValueError("no target for this CPU")

    monkeypatch.setattr(numba, "njit", broken)
    _falls_back_once(fresh_stepper, r"numba cannot compile platoon.recursion \(no target for this CPU\)")
    assert bit_identical(simulate(RAMP, SMALL, dt=0.01), compiled_result)


def test_numba_disable_jit_asks_for_the_python_source_silently(monkeypatch, fresh_stepper, compiled_result,
                                                               bit_identical):
    numba = pytest.importorskip("numba")
    monkeypatch.setattr(numba.config, "DISABLE_JIT", True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert fresh_stepper() is recursion.vehicle_steps
        assert bit_identical(simulate(RAMP, SMALL, dt=0.01), compiled_result)


def test_the_compiled_stepper_is_back_after_a_fallback():
    """The fixtures above empty the cache when they finish: the next caller compiles again."""
    pytest.importorskip("numba")
    assert recursion.stepper() is not recursion.vehicle_steps
