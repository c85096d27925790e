"""Benchmark of `evaluation sweep` (issue 14): scaling over workers, scheduling overhead, a
10 000-case study, and the driver's memory for 10^6 cases.

    python benchmarks/bench_sweep.py [--quick] [--only scaling|overhead|study|memory]

1. Scaling: the same sweep (fig16's convoy at a 2 ms grid, gains x headway) on a LocalCluster
   of 1 and of 2 single-threaded worker processes, each cluster started and warmed up first (its
   workers' imports are a one-off cost, not the sweep's): wall time and the speed-up (target
   >= 1.8x on 2 cores); 2000 cases (``--quick``: 400).
2. Scheduling overhead: a cheap case (2 vehicles over 100 m at 2 ms) run in this process
   (``scheduler='synchronous'``, on one thread as a worker runs) and on a warmed one-worker
   LocalCluster, in alternating rounds: the difference per case against the case's own cost
   (target <= 10 %); 10 000 cases (``--quick``: 1000).
3. Study: a gains x headway x profile sweep at 1 ms behind the paper's five-vehicle convoy on a
   LocalCluster of 2 workers (target 10 000 cases in <= 2 min on 2 cores, start-up included):
   the cluster's start-up (worker processes, imports, a warm-up sweep) timed on its own, then
   the cases, in wall time and in the workers' CPU time (a shared machine's other load left
   out); ``--quick`` runs 500 of its cases and extrapolates their per-case time.
4. Memory: the driver's peak resident memory (VmHWM, a fresh process) generating every case and
   its id for a 10^6-case spec (``evaluation.sweep.engine.count_ids``: the driver's own work of a
   run, lazily chunk by chunk), against 10^4 cases: O(chunks in flight) means the same memory
   (target < 500 MB); ``--quick`` uses 10^5.

Prints absolute numbers and ratios; no assertions (timings belong to a benchmark, not to tests).
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

QUICK = False
CHUNK = None  # --chunk: cases per task of the overhead sweep (default: the engine's own)


def _spec(n_kp: int, n_kd: int, headways: list, *, base: str = "fig16", dt: float = 0.002, extra: dict | None = None,
          profiles: list | None = None) -> dict:
    axes = {"platoon.controller.kp": {"logspace": [0.05, 5.0, n_kp]},
            "platoon.controller.kd": {"logspace": [0.2, 3.2, n_kd]},
            "platoon.controller.headway": headways}
    if profiles:
        axes["profile.kind"] = profiles
    return {"base": base, "set": {"simulation.dt": dt, **(extra or {})}, "axes": axes, "stability": "fast"}


def _cluster(n: int):
    import dask
    from distributed import Client, LocalCluster

    from evaluation.sweep.engine import WORKER_CONFIG

    dask.config.set(WORKER_CONFIG)  # as `evaluation sweep` starts its cluster (engine.WORKER_CONFIG)
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
                           silence_logs=logging.ERROR, env={"PLATOON_THREADS": "1"})
    return cluster, Client(cluster)


def _warm(address: str) -> None:
    from evaluation import sweep

    sweep.run(_spec(2, 2, [0.6, 1.5]), scheduler=address)


def scaling() -> None:
    from evaluation import sweep

    n = 400 if QUICK else 2000
    spec = _spec(20, 10, [round(0.3 + 0.3 * k, 1) for k in range(n // 200)])
    times = {}
    for workers in (1, 2):
        cluster, client = _cluster(workers)
        try:
            _warm(cluster.scheduler_address)
            t0 = time.perf_counter()
            df = sweep.run(spec, scheduler=cluster.scheduler_address)
            times[workers] = time.perf_counter() - t0
        finally:
            client.close()
            cluster.close()
        print(f"  {workers} worker{'s' if workers > 1 else ''}: {len(df)} cases in {times[workers]:.1f} s "
              f"({1e3 * times[workers] / len(df):.1f} ms a case)", flush=True)
    print(f"  speed-up 2 workers / 1: {times[1] / times[2]:.2f}x (target >= 1.8x)")


def overhead() -> None:
    from evaluation import sweep

    n = 1000 if QUICK else 10_000
    rounds = 3  # in-process and cluster runs alternate, so that a shared machine's drift hits both alike
    headways = [round(0.5 + 0.1 * k, 1) for k in range(n // 500)]
    base = _spec(25, 20, headways, extra={"platoon.vehicles": 2, "profile.distance": 100.0, "profile.vmax": 10.0})
    base["stability"] = "none"
    if CHUNK:
        base["chunk_size"] = CHUNK
    specs = [{**base, "axes": {**base["axes"], "platoon.controller.kp": {"logspace": [0.05 * (1 + 0.01 * r), 5.0,
                                                                                      25]}}}
             for r in range(rounds)]  # different cases each round (nothing cached from the last)
    # the in-process baseline on one thread, as a worker simulates (PLATOON_THREADS=1): the
    # difference is then the engine's own cost (tasks, pickling, the driver's case generation)
    os.environ["PLATOON_THREADS"] = "1"
    sweep.run({**base, "axes": {**base["axes"], "platoon.controller.headway": [0.6]}}, scheduler="synchronous")
    cluster, client = _cluster(1)
    t_sync, t_dask, count = [], [], 0
    try:
        _warm(cluster.scheduler_address)
        for spec in specs:
            t0 = time.perf_counter()
            count = len(sweep.run(spec, scheduler="synchronous"))
            t_sync.append((time.perf_counter() - t0) / count)
            t0 = time.perf_counter()
            sweep.run(spec, scheduler=cluster.scheduler_address)
            t_dask.append((time.perf_counter() - t0) / count)
    finally:
        os.environ.pop("PLATOON_THREADS", None)
        client.close()
        cluster.close()
    per_case, per_dask = sorted(t_sync)[rounds // 2], sorted(t_dask)[rounds // 2]
    over = per_dask - per_case
    print(f"  {rounds} x {count} cases, alternating: in-process {1e3 * per_case:.2f} ms a case, one-worker "
          f"LocalCluster {1e3 * per_dask:.2f} ms a case (medians); overhead {1e3 * over:.3f} ms a case = "
          f"{100 * over / per_case:.1f} % of the case (target <= 10 %)")
    print(f"  rounds [ms a case]: in-process {', '.join(f'{1e3 * x:.2f}' for x in t_sync)}; "
          f"cluster {', '.join(f'{1e3 * x:.2f}' for x in t_dask)}")


def _worker_cpu(client) -> float:
    """CPU time [s] the workers of `client` have used so far, summed (time.process_time on each)."""
    return sum(client.run(time.process_time).values())


def study() -> None:
    from evaluation import sweep

    full = {"base": "fig16", "axes": {"platoon.controller.kp": {"logspace": [0.05, 5.0, 25]},
                                      "platoon.controller.kd": {"logspace": [0.2, 3.2, 20]},
                                      "platoon.controller.headway": [0.3, 0.6, 0.9, 1.2, 1.5, 1.8, 2.1, 2.4, 2.7, 3.0],
                                      "profile.kind": ["ramp", "smooth"]}, "stability": "fast"}
    n_full = 25 * 20 * 10 * 2
    spec = full
    if QUICK:  # a 500-case slice of the same study: 25 x 10 gains at one headway, both profiles
        spec = {**full, "axes": {**full["axes"], "platoon.controller.kd": {"logspace": [0.2, 3.2, 10]},
                                 "platoon.controller.headway": [0.6], "profile.kind": ["ramp", "smooth"]}}
    # the cluster `evaluation sweep` starts (engine.WORKER_CONFIG, one thread a worker), started and
    # warmed here so that start-up (imports, the kernels' machine code loaded) is timed on its own:
    # a slice's per-case time extrapolates, its start-up does not
    t0 = time.perf_counter()
    cluster, client = _cluster(2)
    try:
        _warm(cluster.scheduler_address)
        t_start = time.perf_counter() - t0
        cpu0 = _worker_cpu(client)
        t0 = time.perf_counter()
        df = sweep.run(spec, scheduler=cluster.scheduler_address)
        t = time.perf_counter() - t0
        cpu = _worker_cpu(client) - cpu0
    finally:
        client.close()
        cluster.close()
    n = len(df)
    print(f"  start-up (2 worker processes, imports, a warm-up sweep): {t_start:.1f} s")
    print(f"  {n} cases (5 vehicles, 1 ms, gains x headway x profile) on 2 workers: {t:.1f} s "
          f"({1e3 * t / n:.1f} ms a case; worker CPU {1e3 * cpu / n:.1f} ms a case, summed over both)")
    total = t_start + t * n_full / n
    print(f"  {n_full} cases" + (" extrapolated" if n != n_full else "") + f": {total:.0f} s with start-up "
          f"(target <= 120 s); by CPU time alone, {cpu * n_full / n / 2:.0f} s on 2 cores")
    print(f"  failed cases: {int(df['error'].notna().sum())}; collided: {int(df['collided'].fillna(False).sum())}")


_MEMORY_CHILD = """
import json, resource, sys, time
from evaluation.sweep.engine import count_ids
n = int(sys.argv[1])
side = round(n ** 0.5)
spec = {"base": "fig16", "axes": {"platoon.controller.kp": {"linspace": [0.05, 5.0, side]},
        "platoon.controller.kd": {"linspace": [0.2, 3.2, n // side]}}, "stability": "none"}
t0 = time.perf_counter()
count, digest = count_ids(spec)
t = time.perf_counter() - t0
hwm = [l for l in open('/proc/self/status') if l.startswith('VmHWM')][0].split()[1]
print(json.dumps({"n": count, "seconds": t, "vmhwm_kb": int(hwm)}))
"""


def memory() -> None:
    big = 10**5 if QUICK else 10**6
    out = {}
    for n in (10**4, big):
        res = subprocess.run([sys.executable, "-c", _MEMORY_CHILD, str(n)], capture_output=True, text=True, check=True)
        out[n] = json.loads(res.stdout.strip().splitlines()[-1])
        r = out[n]
        print(f"  {r['n']:>9,} cases: generated with their ids in {r['seconds']:.1f} s "
              f"({1e6 * r['seconds'] / r['n']:.1f} us a case), driver peak memory {r['vmhwm_kb'] / 1024:.0f} MB",
              flush=True)
    a, b = out[10**4]["vmhwm_kb"], out[big]["vmhwm_kb"]
    print(f"  memory {big:,} / 10,000 cases: {b / a:.2f}x (O(chunks in flight): ~1x; target < 500 MB)")


def main(argv: list[str] | None = None) -> int:
    global QUICK, CHUNK
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--only", choices=("scaling", "overhead", "study", "memory"))
    p.add_argument("--chunk", type=int, default=None, help="cases per task of the overhead sweep")
    args = p.parse_args(argv)
    QUICK = args.quick
    CHUNK = args.chunk
    print(f"bench_sweep ({'quick' if QUICK else 'full'}), {os.cpu_count()} CPUs, load average "
          f"{os.getloadavg()[0]:.1f}", flush=True)
    for name, fn in (("scaling", scaling), ("overhead", overhead), ("study", study), ("memory", memory)):
        if args.only in (None, name):
            print(f"{name}:", flush=True)
            fn()
    return 0


if __name__ == "__main__":
    sys.exit(main())
