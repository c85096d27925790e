"""Benchmark of one sweep case, simulate + every driveability measure and score (issue 14, item 6).

    python benchmarks/bench_case.py [--repeat N] [--scenarios fig16 fig09 ...]

A case is what a sweep runs for each point of its design space: `platoon.simulate` of a packaged
scenario at its dt, `evaluation.compare.evaluate` (every measure and score of every vehicle) and
`convoy_summary`. Two ways, timed in alternation in the same run (`_timing.paired_times`), on
one core (PLATOON_THREADS=1, as the sweep's workers run):

old
    the per-case path as it was before this change, rebuilt here: trajectories stored, the
    limits file read and parsed for every case, every measure validating its trace again
    (the public `evaluation.driveability` functions one by one), the VDV's filters designed for
    every trace, filtered by `scipy.signal.sosfilt` and raised to the fourth power by NumPy's
    ``aw**4``;
new
    `evaluation.compare.run_scenario(..., store=False)`: no trajectories, each vehicle measured as
    the simulator finishes it (`compare.VehicleMeasurer`), each trace validated once, the limits
    parsed once per process, filters designed once per sample rate, band and Wd filtered in one
    compiled pass, the index scans compiled.

Prints, per scenario, the median [ms] of each, the ratio of the medians, the fastest round of
each [ms] (on a shared machine, the least disturbed), the median CPU time of each (the same
rounds again, timed by time.process_time: without the waits for a busy core), and whether the rows and the convoy
summary are the same to the bit; where they are not, the keys that differ and the largest
relative difference (the VDV's a^4 is now (a^2)^2, exact IEEE products, where NumPy's ``aw**4``
calls a pow() whose last bit depends on the CPU: a VDV may differ in its last bit).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from importlib import resources
from pathlib import Path
import time
from typing import Any, Callable

os.environ["PLATOON_THREADS"] = "1"  # one core, as a sweep worker runs (read at each simulate call)

import numpy as np  # noqa: E402
from scipy import signal  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import platoon  # noqa: E402
from evaluation import compare  # noqa: E402
from evaluation import driveability as d  # noqa: E402
from evaluation import scoring  # noqa: E402
from profiles import comfort  # noqa: E402
from _timing import paired_times  # noqa: E402  (benchmarks/ is sys.path[0] when run as a script)


# ------------------------------------------------------------------------------- the old path
def old_limits() -> scoring.Limits:
    """The packaged limits read and parsed again, as `default_limits` did for every evaluate."""
    text = resources.files("evaluation").joinpath("data/limits.yaml").read_text()
    return scoring.parse_limits(scoring._read_yaml(text, scoring.DEFAULT_LIMITS_NAME), scoring.DEFAULT_LIMITS_NAME)


def old_weighted(a: np.ndarray, dt: float, weighting: str) -> np.ndarray:
    """The old `comfort.weighted`: checks, the filter designed from scratch, scipy's sosfilt."""
    arr = comfort._check_trace(a, dt)
    comfort.check_sample_rate(dt, weighting)
    fs = 1.0 / dt
    z, p, k = signal.tf2zpk(*comfort.analog_weighting(weighting))
    return signal.sosfilt(signal.zpk2sos(*signal.bilinear_zpk(z, p, k, fs)), arr)


def old_measures(t: Any, a: Any, t_request: float) -> dict[str, Any]:
    """The old `driveability.driveability_measures`: each public measure in turn, each validating."""
    t, a, dt = d.check_trace(t, a)
    fs = 1.0 / dt * (1 + 1e-9)
    vdv = rms = None
    if fs >= comfort.min_sample_rate("band"):
        _, a1, dt1 = d.check_trace(t, a)  # d.vdv validated the trace again
        vdv = float((np.sum(old_weighted(a1, dt1, "band") ** 4) * dt1) ** 0.25)
    if fs >= comfort.min_sample_rate("wd"):
        _, a1, dt1 = d.check_trace(t, a)
        rms = float(np.sqrt(np.mean(old_weighted(a1, dt1, "wd") ** 2)))
    d.first_peak(t, a, t_request=t_request)  # the old initial_bump validated and found the peak once more
    return {
        "response_time_s": d.response_time(t, a, t_request=t_request),
        "initial_bump_mps3": d.initial_bump(t, a, t_request=t_request),
        "kick_mps2": d.kick(t, a),
        "stumble_mps2": d.stumble(t, a, t_request=t_request),
        "vdv_mps175": vdv,
        "rms_weighted_accel_mps2": rms,
        "time_outside_comfort_s": d.time_outside(t, a),
        "sign_reversals": d.sign_reversals(a),
    }


def old_evaluate(response: Any, scenario: str) -> list[dict[str, Any]]:
    """The old `compare.evaluate` loop, verbatim but for the two functions above."""
    limits = old_limits()
    t = np.asarray(response.t, dtype=float)
    t_request = compare.request_time(response)
    acc = np.asarray(response.a, dtype=float)
    vel = np.asarray(response.v, dtype=float)
    gap = np.asarray(response.gap, dtype=float)
    rows = []
    for i, summary in enumerate(response.summaries):
        k = t.size if not summary["diverged"] else int(np.searchsorted(t, summary["diverged_at_s"] - 1e-12))
        if k >= 2:
            m = old_measures(t[:k], acc[i, :k], t_request=min(t_request, float(t[k - 1])))
        else:
            m = dict.fromkeys(d.DRIVEABILITY_KEYS)
        m.update({key: summary[key] for key in compare.SUMMARY_KEYS})
        no_pred = summary["min_gap_m"] is None
        row = {"scenario": scenario, "vehicle": i + 1, **m,
               "min_time_gap_s": None if no_pred or k < 1 else d.min_time_gap(gap[i, :k], vel[i, :k])}
        if summary["collided"] or summary["diverged"]:
            row.update({scoring.score_key(lim.measure): 0.0 for lim in limits.limits if lim.measure in m})
            row["driveability_score"] = 0.0
        else:
            row.update(limits.score(m))
            row["driveability_score"] = limits.overall(m)
        rows.append(row)
    return rows


def old_case(sc: Any) -> tuple[list, dict]:
    resp = platoon.simulate(sc.profile, sc.platoon, dt=sc.dt, duration=sc.duration)
    rows = old_evaluate(resp, sc.name)
    return rows, compare.convoy_summary(resp, rows)


def new_case(sc: Any) -> tuple[list, dict]:
    res = compare.run_scenario(sc, store=False)
    return list(res.rows), res.summary


# ------------------------------------------------------------------------------- comparison
def differences(old: tuple[list, dict], new: tuple[list, dict]) -> dict[str, float]:
    """Keys whose values differ (not bit for bit), with the largest relative difference."""
    out: dict[str, float] = {}
    pairs = [(a, b) for a, b in zip(old[0], new[0])] + [(old[1], new[1])]
    for a, b in pairs:
        for key in a.keys() | b.keys():
            x, y = a.get(key), b.get(key)
            same = (x == y) or (isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y))
            if isinstance(x, float) and isinstance(y, float) and same:
                same = math.copysign(1.0, x) == math.copysign(1.0, y)
            if not same:
                rel = abs(y - x) / abs(x) if isinstance(x, float) and isinstance(y, float) and x else math.inf
                out[key] = max(out.get(key, 0.0), rel)
    return out


def cpu_times(fns: dict[str, Callable[[], object]], repeat: int) -> dict[str, list[float]]:
    """As `_timing.paired_times`, in CPU time of this process [s] (time.process_time): on a shared
    machine it leaves out the time the process waited for a core."""
    times: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeat):
        for name, fn in fns.items():
            t0 = time.process_time()
            fn()
            times[name].append(time.process_time() - t0)
    return {name: sorted(ts) for name, ts in times.items()}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=9, help="rounds (median reported)")
    ap.add_argument("--scenarios", nargs="+", default=["fig16", "fig09"])
    args = ap.parse_args(argv)
    print(f"one case: simulate + evaluate + convoy_summary, PLATOON_THREADS=1, median of {args.repeat} paired rounds")
    print("wall: median and fastest round [ms]; cpu: median CPU time of the process [ms]")
    print(f"{'scenario':>9} {'samples':>8} {'old [ms]':>9} {'new [ms]':>9} {'ratio':>6} {'old min':>8} {'new min':>8}"
          f" {'old cpu':>8} {'new cpu':>8} {'ratio':>6}  identical")
    for name in args.scenarios:
        sc = platoon.load_scenario(name)
        old, new = old_case(sc), new_case(sc)  # also warms numba's caches and the limits
        diff = differences(old, new)
        fns = {"old": lambda sc=sc: old_case(sc), "new": lambda sc=sc: new_case(sc)}
        times = paired_times(fns, repeat=args.repeat)
        cpu = {k: v[len(v) // 2] * 1e3 for k, v in cpu_times(fns, args.repeat).items()}
        med = {k: v[len(v) // 2] * 1e3 for k, v in times.items()}
        low = {k: v[0] * 1e3 for k, v in times.items()}  # the least disturbed round of a shared machine
        same = "yes" if not diff else "no: " + ", ".join(f"{k} (rel {v:.1e})" for k, v in sorted(diff.items()))
        n = round(sc.duration / sc.dt) + 1
        print(f"{name:>9} {n:>8} {med['old']:9.1f} {med['new']:9.1f} {med['old'] / med['new']:6.1f} "
              f"{low['old']:8.1f} {low['new']:8.1f} {cpu['old']:8.1f} {cpu['new']:8.1f} {cpu['old'] / cpu['new']:6.1f}"
              f"  {same}")


if __name__ == "__main__":
    main()
