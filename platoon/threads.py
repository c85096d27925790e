"""The simulator's second thread and its scratch memory.

`platoon.simulate` steps one vehicle at a time in compiled code that releases the GIL; while it
steps vehicle i + 1, vehicle i's absolute position, gap to its predecessor and summary are
computed on one worker thread (`finisher`). This module holds that machinery, kept apart from
the model so that `platoon.simulate` reads as the algorithm.

Why a daemon thread and not a ThreadPoolExecutor: an executor refuses work once the interpreter
has begun shutting down (a sweep in a background thread that outlives the main one, or an atexit
handler), while a daemon thread serves until the end. After a fork the parent's thread does not
exist in the child, so the worker is reset there. With one CPU (affinity or cgroup quota) or
``PLATOON_THREADS=1`` jobs run inline: results are bit for bit the same either way (the
arithmetic does not depend on the thread).
"""

from __future__ import annotations

import math
import os
import queue
import threading
from concurrent.futures import Future
from typing import Any, Callable

import numpy as np

from .model import PlatoonError

#: Environment variable: "1" runs a simulation on one thread (for many simulations run in
#: parallel processes, which the worker thread would oversubscribe); unset or "2", two threads.
THREADS_ENV = "PLATOON_THREADS"


def completed(value: Any) -> Future:
    """A future that already holds `value`."""
    fut: Future = Future()
    fut.set_result(value)
    return fut


class Inline:
    """An executor that runs each job at once (one CPU)."""

    @staticmethod
    def submit(fn: Callable, *args: Any) -> Future:
        fut: Future = Future()
        try:
            fut.set_result(fn(*args))
        except BaseException as exc:  # re-raised by result(), as a worker's would be
            fut.set_exception(exc)
        return fut


class Worker:
    """One daemon thread running jobs in the order they are submitted (module notes)."""

    def __init__(self) -> None:
        self._jobs: queue.SimpleQueue = queue.SimpleQueue()
        threading.Thread(target=self._run, name="platoon-finish", daemon=True).start()

    def _run(self) -> None:
        while True:
            fut, fn, args = self._jobs.get()
            try:
                fut.set_result(fn(*args))
            except BaseException as exc:  # re-raised by result() in the submitting thread
                fut.set_exception(exc)

    def submit(self, fn: Callable, *args: Any) -> Future:
        fut: Future = Future()
        fut.set_running_or_notify_cancel()
        self._jobs.put((fut, fn, args))
        return fut


def cpu_budget() -> int:
    """CPUs this process may use: its affinity, capped by a cgroup CPU quota (containers)."""
    try:
        n = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        n = os.cpu_count() or 1
    quota = _cgroup_cpus()
    return max(1, n if quota is None else min(n, quota))


def _cgroup_cpus() -> int | None:
    """Whole CPUs of this cgroup's quota, None without one (cgroup v2, then v1)."""
    try:
        with open("/sys/fs/cgroup/cpu.max") as fh:
            quota, period = fh.read().split()[:2]
    except (OSError, ValueError):
        try:
            with open("/sys/fs/cgroup/cpu/cpu.cfs_quota_us") as fq, open("/sys/fs/cgroup/cpu/cpu.cfs_period_us") as fp:
                quota, period = fq.read().strip(), fp.read().strip()
        except OSError:
            return None
    try:
        return None if quota in ("max", "-1") else max(1, int(quota) // int(period))
    except ValueError:
        return None


_POOL: "Worker | Inline | None" = None
_POOL_LOCK = threading.Lock()


def _reset_after_fork() -> None:
    """In a forked child the parent's worker thread does not exist, and the lock may have been
    held by a thread of the parent at the fork."""
    global _POOL, _POOL_LOCK
    _POOL = None
    _POOL_LOCK = threading.Lock()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_reset_after_fork)


def finisher() -> "Worker | Inline":
    """The worker of this process (started on first use), or `Inline` with one CPU or PLATOON_THREADS=1."""
    global _POOL
    setting = os.environ.get(THREADS_ENV, "").strip()
    if setting not in ("", "1", "2"):
        raise PlatoonError([(THREADS_ENV, f"environment variable must be 1 or 2 (threads), got {setting!r}")])
    if setting == "1":
        return Inline()
    with _POOL_LOCK:
        if _POOL is None:
            _POOL = Worker() if cpu_budget() > 1 else Inline()
        return _POOL


class Scratch:
    """Scratch arrays reused from one vehicle to the next and between calls.

    A fresh multi-megabyte array costs its page faults on first touch, about as much as a pass
    over it, and sweeps simulate many convoys in a row. Each name owns one flat buffer, and `get`
    returns a view of its first elements in the asked shape; a buffer is replaced only when it is
    too small or more than 4 times too large. Every array is fully written before it is read, and
    no result refers to one, so reuse is safe.
    """

    def __init__(self) -> None:
        self._buffers: dict[str, np.ndarray] = {}

    def get(self, name: str, shape: tuple[int, ...]) -> np.ndarray:
        size = math.prod(shape)
        buf = self._buffers.get(name)
        if buf is None or buf.size < size or buf.size > 4 * size + 4096:
            buf = self._buffers[name] = np.empty(size)
        return buf[:size].reshape(shape)


_SCRATCH = threading.local()


def thread_scratch() -> Scratch:
    """This thread's scratch arrays, kept between `platoon.simulate` calls."""
    scratch = getattr(_SCRATCH, "scratch", None)
    if scratch is None:
        scratch = _SCRATCH.scratch = Scratch()
    return scratch


__all__ = ["THREADS_ENV", "finisher", "completed", "cpu_budget", "thread_scratch", "Scratch", "Worker", "Inline"]
