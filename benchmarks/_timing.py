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
