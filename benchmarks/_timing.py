"""Timing shared by the benchmark scripts (run as `python3 benchmarks/bench_*.py`)."""

from __future__ import annotations

import statistics
import time
from typing import Callable


def median_time(fn: Callable[[], object], repeat: int = 3) -> float:
    """Median wall time [s] of `repeat` calls of fn (the median resists a noisy shared machine)."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def paired_times(fns: dict[str, Callable[[], object]], repeat: int = 7) -> dict[str, list[float]]:
    """Wall times [s] of `repeat` rounds, each calling every fn once in turn (so that drift of a
    shared machine's speed affects all alike), sorted per fn."""
    times: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeat):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - t0)
    return {name: sorted(ts) for name, ts in times.items()}
