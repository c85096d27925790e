"""Benchmark of `platoon.simulate` against its baselines, in the same run (issue item 8).

    python benchmarks/bench_simulate.py [--quick] [--only baselines|scaling|memory]

1. The paper's 5-vehicle 720 m ramp (3 m/s^2, original gains, h = 0.6 s) at 1 ms over 75 s
   (75 001 steps) and US06 (600 s, 600 001 steps): our simulator against
   * straightforward per-step Python loops over time and vehicles (the same exact ZOH update),
     once with Python floats (the faster way to write it) and once with NumPy state vectors
     (the textbook s[k+1] = Phi s[k] + Gamma u[k]), and
   * python-control's ``forced_response`` on the same interconnected discrete state space
     (the oracle `convoy_state_space` of ``tests/platoon/conftest.py``, loaded by its path),
   with the largest acceleration difference to each (they simulate the same discrete system).
2. Scaling: time per vehicle-step at 5, 100 and 1000 vehicles (ramp, 1 ms, summaries only).
3. Memory: peak of a 1000-vehicle US06 run at 10 ms with and without stored trajectories, each
   in a fresh subprocess (the process's peak resident memory, VmHWM).

Ours (the recursion of `platoon.recursion`, compiled by numba; the one implementation) is timed
in alternation in two ways: the default, each vehicle's gap and summary finished on a worker
thread while the next vehicle runs, and the same on one thread (PLATOON_THREADS=1). Ratios are
given for both (the baselines run on one thread). Scaling and memory are measured on the default.
Where numba is missing, `simulate` runs the same recursion as Python (about 100 times slower):
the script says which one it timed.

Prints absolute medians [ms] and ratios. ``--quick`` shortens the baselines' horizons (timed
over the first 10 s and scaled to the whole horizon; their cost per step is constant: 14.9 us
over the ramp's first 10 s against 14.6 us over all 75 s, measured in one process) and skips the
1000-vehicle runs. US06's baselines are always timed that way.
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import profiles  # noqa: E402
from platoon import Controller, Platoon, simulate  # noqa: E402
from platoon import recursion  # noqa: E402
from platoon.simulate import lead_on_grid  # noqa: E402
from platoon.threads import THREADS_ENV  # noqa: E402
from platoon.zoh import Zoh  # noqa: E402
from _timing import median_time, paired_times  # noqa: E402  (benchmarks/ is sys.path[0] when run as a script)


def python_loop(lead, plat: Platoon, dt: float) -> np.ndarray:
    """Straightforward baseline: for each step, for each vehicle, the exact ZOH update in Python floats."""
    n, N = lead.t.size, plat.n
    veh, ctl = plat.vehicles[0], plat.controllers[0]
    z = Zoh.of(veh.lag, dt)
    m = int(round(veh.delay / dt))
    q = math.exp(-dt / ctl.headway)
    kp, kd, h = ctl.kp, ctl.kd, ctl.headway
    xi = [0.0] * N
    v = [0.0] * N
    a = [0.0] * N
    w = [0.0] * N
    hist = [[0.0] * (m + 1) for _ in range(N)]  # ring buffer of commands
    out = np.empty((N, n))
    x0 = lead.x - lead.x[0]
    for k in range(n):
        px, pv, pa = x0[k], lead.v[k], lead.a[k]
        slot = k % (m + 1)
        for i in range(N):
            out[i, k] = a[i]
            u = kp * (px - xi[i] - h * v[i]) + kd * (pv - v[i] - h * a[i]) + w[i]
            hist[i][slot] = u
            ud = hist[i][(k - m) % (m + 1)] if k >= m else 0.0
            w[i] = q * w[i] + (1 - q) * pa
            nxi = xi[i] + dt * v[i] + z.cxa * a[i] + z.cxu * ud
            nv = v[i] + z.cva * a[i] + z.cvu * ud
            na = z.p * a[i] + (1 - z.p) * ud
            px, pv, pa = xi[i], v[i], a[i]
            xi[i], v[i], a[i] = nxi, nv, na
    return out


def numpy_loop(lead, plat: Platoon, dt: float) -> np.ndarray:
    """Textbook baseline: per step and vehicle, s[k+1] = Phi s[k] + Gamma ud[k] with NumPy state vectors."""
    n, N = lead.t.size, plat.n
    veh, ctl = plat.vehicles[0], plat.controllers[0]
    phi, gam = Zoh.of(veh.lag, dt).matrices()
    m = int(round(veh.delay / dt))
    q = math.exp(-dt / ctl.headway)
    c_own = np.array([ctl.kp, ctl.kp * ctl.headway + ctl.kd, ctl.kd * ctl.headway])
    c_pred = np.array([ctl.kp, ctl.kd])
    s = np.zeros((N, 3))
    w = np.zeros(N)
    hist = np.zeros((N, n + m))
    out = np.empty((N, n))
    x0 = lead.x - lead.x[0]
    for k in range(n):
        pred = np.array([x0[k], lead.v[k], lead.a[k]])
        for i in range(N):
            out[i, k] = s[i, 2]
            hist[i, k + m] = c_pred @ pred[:2] - c_own @ s[i] + w[i]
            w[i] = q * w[i] + (1 - q) * pred[2]
            pred = s[i].copy()
            s[i] = phi @ s[i] + gam * hist[i, k]
    return out


@functools.lru_cache(maxsize=None)
def _oracle():
    """``tests/platoon/conftest.py`` as a module (the tests' references; not importable by name)."""
    import importlib.util

    path = Path(__file__).resolve().parents[1] / "tests" / "platoon" / "conftest.py"
    spec = importlib.util.spec_from_file_location("platoon_test_references", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def control_forced_response(lead, plat: Platoon, dt: float) -> np.ndarray:
    import control

    A, B, C, D = _oracle().convoy_state_space(plat, dt)
    sysd = control.ss(A, B, C, D, dt)
    res = control.forced_response(sysd, T=lead.t, U=np.vstack((lead.x - lead.x[0], lead.v, lead.a)))
    return np.asarray(res.outputs)


def _one_thread(run):
    """run() with PLATOON_THREADS=1 (`platoon.simulate` finishes each vehicle inline)."""
    old = os.environ.get(THREADS_ENV)
    os.environ[THREADS_ENV] = "1"
    try:
        return run()
    finally:
        if old is None:
            del os.environ[THREADS_ENV]
        else:
            os.environ[THREADS_ENV] = old


def _ratios(base_s: float, ours: dict[str, float]) -> str:
    return "ratio " + ", ".join(f"{base_s / s:.0f}x ({name})" for name, s in ours.items())


def section_baselines(quick: bool) -> None:
    dt = 1e-3
    plat = Platoon.uniform(5, controller=Controller.original(0.6))
    ramp = profiles.ramp(accel=3.0)
    us06 = profiles.cycles.load("us06", dt)
    compiled = recursion.stepper() is not recursion.vehicle_steps
    print("== 1. five vehicles at 1 ms: ours against the baselines (same run); the recursion "
          + ("compiled by numba" if compiled else "run as Python (numba unavailable)"))
    for label, prof, duration in (("ramp 720 m, 75 s", ramp, 75.0), ("US06, 600 s", us06, us06.duration)):
        run = lambda: simulate(prof, plat, dt=dt, duration=duration, store=True)  # noqa: E731
        run()  # warm: compiled code, the lead on the grid and scratch are cached between calls
        ts = paired_times({"two threads": run, "one thread": lambda: _one_thread(run)}, 11)
        ours = {name: statistics.median(t) for name, t in ts.items()}
        res = simulate(prof, plat, dt=dt, duration=duration)
        steps = res.t.size
        print(f"{label}: {steps} steps; ours (median of 11 runs, fastest-slowest in brackets; ratios use the median):")
        for name, t in ts.items():
            print(f"  ours, {name}: {ours[name] * 1e3:.1f} ms [{t[0] * 1e3:.1f}-{t[-1] * 1e3:.1f}] "
                  f"({ours[name] / (steps * plat.n) * 1e9:.1f} ns per vehicle-step)")
        horizon = 10.0 if quick or label.startswith("US06") else duration
        try:
            _oracle()  # loaded before the baselines are timed
        except ImportError:
            pass
        lead = lead_on_grid(prof, dt, horizon)
        k = lead.t.size
        baselines = (("per-step Python loop (scalar floats)", python_loop),
                     ("per-step loop with NumPy state vectors", numpy_loop),
                     ("python-control forced_response", control_forced_response))
        for name, baseline in baselines:
            try:
                t0 = time.perf_counter()
                acc = baseline(lead, plat, dt)
            except ImportError as exc:
                print(f"  {name}: skipped ({exc})")
                continue
            base_s = (time.perf_counter() - t0) * steps / k
            err = np.abs(acc - res.a[:, :k]).max()
            print(f"  {name}: {base_s * 1e3:.0f} ms{' (timed over %d steps, scaled)' % k if k < steps else ''}; "
                  f"{_ratios(base_s, ours)}; max |a difference| {err:.1e} m/s^2")


def section_scaling(quick: bool) -> None:
    print("== 2. scaling (ramp, 1 ms, 75 s, summaries only)")
    ramp = profiles.ramp(accel=3.0)
    for n in (5, 100) if quick else (5, 100, 1000):
        plat = Platoon.uniform(n, controller=Controller.original(0.6))
        repeat = 3 if n < 1000 else 1
        s = median_time(lambda: simulate(ramp, plat, duration=75.0, store=False), repeat)
        print(f"  {n:5d} vehicles: {s * 1e3:9.1f} ms, {s / (n * 75001) * 1e9:6.1f} ns per vehicle-step")


_MEM_CHILD = """
import json, resource, time


def peak_rss_mb():
    # VmHWM is this process's own peak; ru_maxrss can carry the parent's peak across fork + exec
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


import profiles
from platoon import Controller, Platoon, simulate
us06 = profiles.cycles.load("us06", 0.01)
plat = Platoon.uniform(1000, controller=Controller.new(0.6))
base = peak_rss_mb()
t0 = time.perf_counter()
res = simulate(us06, plat, dt=0.01, duration=us06.duration, store={store})
wall = time.perf_counter() - t0
print(json.dumps({{"wall_s": wall, "base_rss_mb": base,
                  "max_rss_mb": peak_rss_mb(),
                  "samples": int(res.t.size)}}))
"""


def section_memory() -> None:
    print("== 3. memory: 1000 vehicles, US06 at 10 ms (fresh subprocess each)")
    for store in (False, True):
        proc = subprocess.run([sys.executable, "-c", _MEM_CHILD.format(store=store)], capture_output=True, text=True,
                              cwd=Path(__file__).resolve().parents[1])
        if proc.returncode:
            print(proc.stderr)
            continue
        r = json.loads(proc.stdout)
        print(f"  store={store!s:5}: {r['samples']} samples, {r['wall_s']:.1f} s, max RSS {r['max_rss_mb']:.0f} MB "
              f"(of which {r['base_rss_mb']:.0f} MB interpreter, libraries and the cycle before simulating)")


def main() -> None:
    import os

    print("load average (1, 5, 15 min): %.2f %.2f %.2f on %d cores" % (*os.getloadavg(), os.cpu_count()))
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="short baselines, no 1000-vehicle runs")
    ap.add_argument("--only", choices=("baselines", "scaling", "memory"), help="run one section")
    args = ap.parse_args()
    if args.only in (None, "baselines"):
        section_baselines(args.quick)
    if args.only in (None, "scaling"):
        section_scaling(args.quick)
    if args.only == "memory" or (args.only is None and not args.quick):
        section_memory()


if __name__ == "__main__":
    main()
