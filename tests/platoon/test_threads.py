"""`platoon.threads`: the worker thread that finishes each vehicle while the next one is stepped,
and the scratch memory reused between vehicles and calls. The numbers must not depend on either."""

from __future__ import annotations

import importlib
import subprocess
import sys
import time
from pathlib import Path

import pytest

import profiles
from platoon import Controller, Platoon, PlatoonError, Vehicle, simulate
from platoon import threads
from platoon.threads import THREADS_ENV, Inline, Scratch, Worker, finisher, thread_scratch

sim = importlib.import_module("platoon.simulate")

RAMP = profiles.ramp(distance=200.0, vmax=12.0, accel=2.0)


@pytest.fixture
def worker(monkeypatch):
    """A worker thread for this test, whatever the CPU budget of the machine (internal on purpose)."""
    monkeypatch.delenv(THREADS_ENV, raising=False)
    pool = Worker()
    monkeypatch.setattr(threads, "_POOL", pool)
    assert finisher() is pool
    return pool


def test_finishing_on_the_worker_thread_is_bit_identical_to_inline(monkeypatch, worker, bit_identical):
    """Each vehicle's absolute position, gap and summary are finished on the worker while the next
    vehicle runs; the last vehicle's finish is split between the threads. Mixed convoy: a clipped
    vehicle and a longer delay among plain ones."""
    vehicles = (Vehicle(), Vehicle(max_accel=1.5), Vehicle(), Vehicle(delay=0.2), Vehicle())
    plat = Platoon(vehicles, (Controller.new(0.6),) * 5)
    for store in (True, False):
        threaded = simulate(RAMP, plat, dt=0.01, store=store)
        again = simulate(RAMP, plat, dt=0.01, store=store)
        with monkeypatch.context() as mp:
            mp.setenv(THREADS_ENV, "1")
            assert isinstance(finisher(), Inline)
            inline = simulate(RAMP, plat, dt=0.01, store=store)
        assert bit_identical(threaded, inline) and bit_identical(threaded, again)


def _child_simulates(conn) -> None:
    res = simulate(RAMP, Platoon.uniform(3), dt=0.01)
    conn.send(float(res.a.max()))
    conn.close()


def test_simulate_works_in_a_forked_child_after_the_worker_started(worker):
    """A forked child has no copy of the parent's worker thread: `finisher` must start its own
    (else the child would wait forever for a result)."""
    import multiprocessing as mp

    if "fork" not in mp.get_all_start_methods():
        pytest.skip("no fork on this platform")
    expected = float(simulate(RAMP, Platoon.uniform(3), dt=0.01).a.max())  # the parent's worker runs now
    parent, child = mp.Pipe()
    proc = mp.get_context("fork").Process(target=_child_simulates, args=(child,))
    proc.start()
    got = parent.recv() if parent.poll(60) else None
    proc.join(10)
    if proc.is_alive():
        proc.kill()
    assert got == expected


@pytest.mark.parametrize("setting", ["", "1", " 1 ", "2"])
def test_threads_environment_variable_values(monkeypatch, setting, bit_identical):
    """PLATOON_THREADS unset, empty or 2: the process's pool; 1: inline. Same numbers either way."""
    plat = Platoon.uniform(3)
    monkeypatch.delenv(THREADS_ENV, raising=False)
    default = simulate(RAMP, plat, dt=0.01)
    monkeypatch.setenv(THREADS_ENV, setting)
    pool = finisher()
    if setting.strip() == "1":
        assert isinstance(pool, Inline)
    else:
        assert pool is threads._POOL and isinstance(pool, Worker if threads.cpu_budget() > 1 else Inline)
    assert bit_identical(simulate(RAMP, plat, dt=0.01), default)


@pytest.mark.parametrize("setting", ["four", "0", "3", "1.0"])
def test_threads_environment_variable_errors(monkeypatch, setting):
    monkeypatch.setenv(THREADS_ENV, setting)
    with pytest.raises(PlatoonError, match=rf"^PLATOON_THREADS: environment variable must be 1 or 2 .*'{setting}'"):
        simulate(RAMP, Platoon.uniform(2), dt=0.01)


def test_cpu_budget_is_a_positive_integer():
    n = threads.cpu_budget()
    assert isinstance(n, int) and n >= 1


def test_a_failed_run_waits_for_its_jobs_on_the_worker(monkeypatch, worker):
    """An exception on the main thread (here in the last vehicle's share of the split finish,
    `platoon.simulate._finish_motion`) must not return while the worker still writes arrays the
    next run on this thread reuses (internal on purpose)."""
    state = {}
    position = sim._finish_position
    motion = sim._finish_motion

    def slow_position(job):  # the last vehicle's share on the worker
        if job.index == 2:
            time.sleep(0.2)
        out = position(job)
        if job.index == 2:
            state["done"] = time.perf_counter()
        return out

    def failing_motion(job, gap_min):  # the last vehicle's share on the main thread
        if job.index == 2:
            raise KeyboardInterrupt
        return motion(job, gap_min)

    monkeypatch.setattr(sim, "_finish_position", slow_position)
    monkeypatch.setattr(sim, "_finish_motion", failing_motion)
    with pytest.raises(KeyboardInterrupt):
        simulate(RAMP, Platoon.uniform(2), dt=0.01, store=False)
    returned = time.perf_counter()
    assert "done" in state and state["done"] <= returned


def test_a_job_that_fails_on_the_worker_raises_in_the_caller(worker):
    fut = worker.submit(lambda: 1 / 0)
    with pytest.raises(ZeroDivisionError):
        fut.result(timeout=10)
    assert worker.submit(lambda x: x + 1, 1).result(timeout=10) == 2  # and the worker still serves
    inline = Inline.submit(lambda: 1 / 0)
    with pytest.raises(ZeroDivisionError):
        inline.result()


_LATE_CALLERS = """
import atexit, threading, sys
sys.path.insert(0, {root!r})
import profiles
from platoon import Platoon, simulate
RAMP = profiles.ramp(distance=200.0, vmax=12.0, accel=2.0)
def sweep():
    for _ in range(15):
        simulate(RAMP, Platoon.uniform(4), dt=0.01)
    print("background sweep ok", flush=True)
def at_exit():
    simulate(RAMP, Platoon.uniform(4), dt=0.01)
    print("atexit ok", flush=True)
atexit.register(at_exit)
threading.Thread(target=sweep).start()  # outlives the main thread
"""


def test_simulate_from_a_thread_outliving_main_and_from_atexit(monkeypatch):
    """The worker must keep serving while the interpreter shuts down: a non-daemon thread that
    runs after the main thread ended, and an atexit handler."""
    monkeypatch.delenv(THREADS_ENV, raising=False)
    root = str(Path(__file__).resolve().parents[2])
    proc = subprocess.run([sys.executable, "-c", _LATE_CALLERS.format(root=root)], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "background sweep ok" in proc.stdout and "atexit ok" in proc.stdout, proc.stderr


def test_scratch_is_reused_when_a_shape_shrinks():
    """A view of the same buffer for a smaller shape, not a new array (whose page faults would
    cost as much as a pass); a far smaller one is replaced, a larger one too."""
    work = Scratch()
    big = work.get("Z0", (65, 104, 94))
    small = work.get("Z0", (65, 103, 94))
    assert small.base is big.base and small.flags.c_contiguous and small.shape == (65, 103, 94)
    tiny = work.get("Z0", (3, 4))
    assert tiny.base is not big.base  # far smaller: replaced
    assert work.get("other", (3, 4)).base is not tiny.base  # one buffer per name
    grown = work.get("Z0", (10, 10))
    assert grown.shape == (10, 10) and grown.base is not tiny.base  # too small: replaced


def test_scratch_is_kept_per_thread_between_calls():
    import threading

    mine = thread_scratch()
    assert thread_scratch() is mine
    other = []
    t = threading.Thread(target=lambda: other.append(thread_scratch()))
    t.start()
    t.join()
    assert other[0] is not mine
    n = simulate(RAMP, Platoon.uniform(2), dt=0.01).t.size
    xi = mine.get("xi0", (n,))
    simulate(RAMP, Platoon.uniform(2), dt=0.01, store=False)  # the same buffers serve the next call
    assert mine.get("xi0", (n,)).base is xi.base
