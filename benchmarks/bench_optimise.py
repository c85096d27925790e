"""Benchmark of `profiles.optimise` (issue: one warm-started solve <= 0.3 s, a 20-point front <= 4 s).

Times, in one run, on the paper's trip (720 m, 15.4 m/s, +-2.5 m/s^2, no jerk limit; integral of
j^2 on 200 intervals):

* ours: the compiled transcription re-solved along the front with warm starts
  (`profiles.optimal.optimise`), per point and for the whole 20-point front (including the
  resampling to 1 ms and the reported measures), plus the one-off cost of compiling it;
* the naive way: a new `casadi.Opti` problem per point (same exact-flow dynamics, same objective,
  same N, uniform mesh), declared, handed to IPOPT and solved cold (Opti builds its nlpsol
  inside ``solve``, so "solving" includes that);
* ours compiled once but without the IPOPT multiplier warm start (still starting from the
  previous point's motion), to separate what the warm start itself buys;
* how the cost grows with the number of intervals N (front and per-solve medians, and the fitted
  exponent of time ~ N^p).

Prints absolute medians and ratios. Run by hand: ``python benchmarks/bench_optimise.py``
(``--quick``: a 5-point front and N up to 200, a smoke run of a minute or less).
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import casadi as ca
import numpy as np
from _timing import median_time  # noqa: E402  (benchmarks/ is sys.path[0] when run as a script)

from profiles import kinematics, optimal
from profiles import ocp as ocp_mod
from profiles.limits import ProfileLimits

D, LIM, POINTS = 720.0, ProfileLimits(15.4, 2.5, 2.5), 20
QUIET = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False}


def naive_point(T: float, n: int, split: list | None = None) -> float:
    """One point the naive way: a new Opti problem, solved cold. Returns integral j^2 [m^2/s^5]."""
    t0 = time.perf_counter()
    opti = ca.Opti()
    X = opti.variable(3, n + 1)
    U = opti.variable(1, n)
    h = T / n
    x, v, a = X[0, :], X[1, :], X[2, :]
    xn, vn, an = kinematics.flow(x[:-1], v[:-1], a[:-1], U, h)  # the same exact flow as ours
    opti.subject_to(x[1:] == xn)
    opti.subject_to(v[1:] == vn)
    opti.subject_to(a[1:] == an)
    opti.subject_to(opti.bounded(0, v, LIM.max_speed))
    opti.subject_to(opti.bounded(0, v[:-1] + a[:-1] * h / 2, LIM.max_speed))
    opti.subject_to(opti.bounded(-LIM.max_decel, a, LIM.max_accel))
    opti.subject_to(X[:, 0] == 0)
    opti.subject_to(X[:, n] == ca.vertcat(D, 0, 0))
    opti.minimize(ca.sumsqr(U) * h)
    opti.set_initial(x, np.linspace(0, D, n + 1))
    opti.set_initial(v, D / T)
    opti.solver("ipopt", QUIET)
    t1 = time.perf_counter()
    sol = opti.solve()
    if split is not None:
        split.append((t1 - t0, time.perf_counter() - t1))
    return float(sol.value(ca.sumsqr(U) * h))


def front_times(n: int) -> tuple[float, float, list[float]]:
    t0 = time.perf_counter()
    optimal.optimise(D, LIM, "jerk", POINTS, n_intervals=n)  # compiles the transcription for this N
    first = time.perf_counter() - t0
    runs = []
    for _ in range(3):
        t0 = time.perf_counter()
        f = optimal.optimise(D, LIM, "jerk", POINTS, n_intervals=n)
        runs.append((time.perf_counter() - t0, f))
    wall, front = sorted(runs, key=lambda r: r[0])[1]
    return first, wall, [p.solve_time_s for p in front.points]


def main() -> None:
    global POINTS
    parser = argparse.ArgumentParser(description="Time profiles.optimise against a naive CasADi Opti baseline.")
    parser.add_argument("--quick", action="store_true", help="5 points and N <= 200 (a smoke run)")
    args = parser.parse_args()
    if args.quick:
        POINTS = 5
    n = optimal.DEFAULT_INTERVALS
    ocp_mod.comfort_transcription.cache_clear()
    t0 = time.perf_counter()
    ocp_mod.comfort_transcription("jerk", n)
    build = time.perf_counter() - t0
    first, wall, solves = front_times(n)
    warm = solves[1:]  # the first point starts from the (stretched) time-optimal motion
    front = optimal.optimise(D, LIM, "jerk", POINTS, n_intervals=n)
    per_point_total = wall / POINTS

    times = [p.travel_time_s for p in front.points]
    t_naive = []
    naive_values = []
    t0 = time.perf_counter()
    split: list = []
    for T in times:
        t1 = time.perf_counter()
        naive_values.append(naive_point(T, n, split))
        t_naive.append(time.perf_counter() - t1)
    naive_front = time.perf_counter() - t0
    ours_values = np.array([p.jerk_sq_integral_m2ps5 for p in front.points])
    cold_wall = median_time(lambda: optimal.optimise(D, LIM, "jerk", POINTS, n_intervals=n, warm_start=False))
    cold = optimal.optimise(D, LIM, "jerk", POINTS, n_intervals=n, warm_start=False)
    cold_solves = [p.solve_time_s for p in cold.points[1:]]
    cold_iters = statistics.median(p.iterations for p in cold.points[1:])
    warm_iters = statistics.median(p.iterations for p in front.points[1:])
    agree = float(np.max(np.abs(np.array(naive_values) / ours_values - 1)))

    print(f"profiles.optimise benchmark: {D:g} m, vmax {LIM.max_speed:g} m/s, +-{LIM.max_accel:g} m/s^2, no jerk limit,"
          f" objective integral j^2, N = {n} intervals, {POINTS} points")
    print(f"  compile the transcription once            {1e3 * build:9.1f} ms")
    print(f"  first front (incl. compile)               {1e3 * first:9.1f} ms")
    print(f"  warm-started solve, IPOPT (median)        {1e3 * statistics.median(warm):9.1f} ms   "
          f"(max {1e3 * max(warm):.1f} ms; target <= 300 ms)")
    print(f"  per point incl. resampling and measures   {1e3 * per_point_total:9.1f} ms")
    print(f"  {POINTS:2d}-point front, ours (median of 3)        {1e3 * wall:9.1f} ms   (target <= 4000 ms)")
    print(f"  naive: new Opti problem per point (median){1e3 * statistics.median(t_naive):9.1f} ms")
    print(f"    of which declaring the problem / solving {1e3 * statistics.median(s[0] for s in split):9.1f} ms / "
          f"{1e3 * statistics.median(s[1] for s in split):.1f} ms")
    print(f"  {POINTS:2d}-point front, naive                     {1e3 * naive_front:9.1f} ms")
    print(f"  ours, compiled once but cold starts: solve {1e3 * statistics.median(cold_solves):9.1f} ms, "
          f"front {1e3 * cold_wall:.1f} ms; median iterations warm {warm_iters:g} / cold {cold_iters:g}")
    print(f"  ratio naive / ours: per solve {statistics.median(t_naive) / statistics.median(warm):.1f} x, "
          f"front {naive_front / wall:.1f} x   (naive and ours agree on integral j^2 to {agree:.1e}; "
          f"naive uses a uniform mesh)")

    print("cost against the number of intervals N (same front):")
    print(f"  {'N':>5} {'front [ms]':>11} {'warm solve median [ms]':>23} {'per interval [us]':>18}")
    rows = []
    for nn in (50, 100, 200) if args.quick else (50, 100, 200, 400, 800):
        _, w, s = front_times(nn)
        med = statistics.median(s[1:])
        rows.append((nn, w, med))
        print(f"  {nn:5d} {1e3 * w:11.1f} {1e3 * med:23.1f} {1e6 * med / nn:18.1f}")
    ns = np.log([r[0] for r in rows])
    p_front = np.polyfit(ns, np.log([r[1] for r in rows]), 1)[0]
    p_solve = np.polyfit(ns, np.log([r[2] for r in rows]), 1)[0]
    print(f"  fitted growth: front ~ N^{p_front:.2f}, warm solve ~ N^{p_solve:.2f} "
          "(banded KKT system: MUMPS factorises it in O(N); iterations stay ~10)")
    if not math.isfinite(p_front):
        raise SystemExit(1)


if __name__ == "__main__":
    main()
