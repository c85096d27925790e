"""Timing shared by the benchmark scripts (run as `python3 benchmarks/bench_*.py`)."""

from __future__ import annotations

import statistics
import subprocess
import tarfile
import time
from pathlib import Path
from typing import Callable

#: The repository the benchmarks belong to.
ROOT = Path(__file__).resolve().parent.parent
#: What a former revision needs to run: the three packages and the packaged scenarios.
PACKAGES = ("profiles", "platoon", "evaluation", "scenarios")


def extract_revision(rev: str, into: Path, paths: tuple[str, ...] = PACKAGES) -> Path:
    """`paths` of the git revision `rev` of this repository, unpacked into the folder `into` (put
    it first on PYTHONPATH to run the former code beside this tree's). Raises
    ``subprocess.CalledProcessError`` outside a repository or for an unknown revision."""
    archive = into / f"{rev}.tar"
    with open(archive, "wb") as f:
        subprocess.run(["git", "-C", str(ROOT), "archive", rev, *paths], stdout=f, check=True)
    with tarfile.open(archive) as tar:
        tar.extractall(into, filter="data")
    archive.unlink()
    return into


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
