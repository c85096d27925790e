"""Benchmark of one sweep case, simulate + every driveability measure and score (issue 14, items 6 and 14).

    python benchmarks/bench_case.py [--repeat N] [--scenarios fig16 fig09 ...] [--rev REV | --no-rev]

A case is what a sweep runs for each point of its design space: `platoon.simulate` of a packaged
scenario at its dt, `evaluation.compare.evaluate` (every measure and score of every vehicle) and
`convoy_summary`. Three ways, timed in alternation in the same run (round by round: old, rev,
new), on one core (PLATOON_THREADS=1, as the sweep's workers run):

old
    the per-case path before issue 14's work, rebuilt here: trajectories stored, the limits file
    read and parsed for every case, every measure validating its trace again (the public
    `evaluation.driveability` functions one by one), the VDV's filters designed for every trace,
    filtered by `scipy.signal.sosfilt` and raised to the fourth power by NumPy's ``aw**4`` (its
    simulation and so its summaries are this tree's ``platoon.simulate``, with trajectories);
rev
    `evaluation.compare.run_scenario(..., store=False)` of a former revision (``--rev``, default
    cef88f4: each vehicle measured as it finishes, band and Wd filtered into arrays by one
    compiled pass, then a dozen NumPy passes for the summary and the sums), its packages
    extracted from git and run in a child process that times each call itself (wall and CPU)
    and sends its rows back;
new
    `run_scenario(..., store=False)` of this tree: per vehicle, the recursion, one compiled pass
    for its position, gap and summary numbers (`platoon.response.finish_pass`), one for the
    filters' sums, the comfort band and the sign reversals without storing the filtered traces
    (`profiles.comfort.trace_pass`), and the short early-stopping scans.

Prints, per scenario, the median wall time [ms] of each, the ratios to new, the fastest round of
each (on a shared machine, the least disturbed), the median CPU time of each (time.process_time
of the process that ran it: without the waits for a busy core), and whether the rows and the
convoy summary are the same to the bit as new's; where they are not, the keys that differ and
the largest relative difference. Expected differences: the VDV's a^4 is (a^2)^2, exact IEEE
products, where old's ``aw**4`` calls a pow() whose last bit depends on the CPU; and new sums
eq. (4)'s a^4, Wd's squares and the jerk's squares in sample order where old and rev used
NumPy's pairwise sums (relative 1e-14, `profiles.comfort` module notes).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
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
from _timing import extract_revision  # noqa: E402  (benchmarks/ is sys.path[0] when run as a script)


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


#: The revision before the fused passes (the brief's 34-42 ms a fig16 case).
DEFAULT_REV = "cef88f4"

_SERVER = r"""
import json, os, sys, time
os.environ["PLATOON_THREADS"] = "1"
import platoon
from evaluation import compare

def bits(x):
    if isinstance(x, float):
        return {"f": x.hex()}
    if isinstance(x, dict):
        return {k: bits(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [bits(v) for v in x]
    return x

scenarios = {}
for line in sys.stdin:
    name = line.strip()
    sc = scenarios.get(name) or scenarios.setdefault(name, platoon.load_scenario(name))
    w0, c0 = time.perf_counter(), time.process_time()
    res = compare.run_scenario(sc, store=False)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    print(json.dumps({"wall": wall, "cpu": cpu, "rows": bits([list(res.rows), res.summary])}), flush=True)
"""


class Former:
    """A former revision's `run_scenario(store=False)` in a child process: `case(name)` runs one
    case there and returns (wall [s], CPU [s], (rows, summary))."""

    def __init__(self, rev: str, folder: Path) -> None:
        extract_revision(rev, folder)
        env = {**os.environ, "PYTHONPATH": str(folder), "PLATOON_THREADS": "1"}
        self.proc = subprocess.Popen([sys.executable, "-c", _SERVER], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     text=True, cwd=str(folder), env=env)

    def case(self, name: str) -> tuple[float, float, tuple[list, dict]]:
        self.proc.stdin.write(name + "\n")
        self.proc.stdin.flush()
        got = json.loads(self.proc.stdout.readline())
        rows, summary = _unbits(got["rows"])
        return got["wall"], got["cpu"], (rows, summary)

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait(timeout=30)


def _unbits(x: Any) -> Any:
    if isinstance(x, dict) and set(x) == {"f"}:
        return float.fromhex(x["f"])
    if isinstance(x, dict):
        return {k: _unbits(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_unbits(v) for v in x]
    return x


def timed(fn: Callable[[], Any]) -> tuple[float, float, Any]:
    """(wall [s], CPU time of this process [s], fn's result) of one call."""
    w0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return time.perf_counter() - w0, time.process_time() - c0, out


def _agreement(ref: tuple[list, dict], new: tuple[list, dict]) -> str:
    diff = differences(ref, new)
    return "yes" if not diff else "no: " + ", ".join(f"{k} (rel {v:.1e})" for k, v in sorted(diff.items()))


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=9, help="rounds (median reported)")
    ap.add_argument("--scenarios", nargs="+", default=["fig16", "fig09"])
    ap.add_argument("--rev", default=DEFAULT_REV, help="former revision timed as 'rev' (git)")
    ap.add_argument("--no-rev", action="store_true", help="time old and new only")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        former = None if args.no_rev else Former(args.rev, Path(tmp))
        try:
            _run(args, former)
        finally:
            if former is not None:
                former.close()


def _run(args: argparse.Namespace, former: "Former | None") -> None:
    ways = ("old", "rev", "new") if former is not None else ("old", "new")
    print(f"one case: simulate + evaluate + convoy_summary, PLATOON_THREADS=1, {args.repeat} rounds "
          f"({', '.join(ways)} in turn){f'; rev = {args.rev}' if former else ''}")
    print("wall: median and fastest round [ms]; cpu: median CPU time of the process that ran it [ms]; "
          "x: ratio to new")
    for name in args.scenarios:
        sc = platoon.load_scenario(name)
        fns: dict[str, Callable[[], tuple[float, float, Any]]] = {
            "old": lambda sc=sc: timed(lambda: old_case(sc)), "new": lambda sc=sc: timed(lambda: new_case(sc))}
        if former is not None:
            fns["rev"] = lambda name=name: former.case(name)
        results = {way: fns[way]()[2] for way in ways}  # warms numba's caches, the limits, the child's kernels
        wall: dict[str, list[float]] = {way: [] for way in ways}
        cpu: dict[str, list[float]] = {way: [] for way in ways}
        for _ in range(args.repeat):
            for way in ways:
                w, c, _ = fns[way]()
                wall[way].append(w)
                cpu[way].append(c)
        med = {w: sorted(v)[len(v) // 2] * 1e3 for w, v in wall.items()}
        low = {w: min(v) * 1e3 for w, v in wall.items()}
        cmed = {w: sorted(v)[len(v) // 2] * 1e3 for w, v in cpu.items()}
        n = round(sc.duration / sc.dt) + 1
        print(f"{name} ({n} samples x {sc.platoon.n} vehicles)")
        print(f"  {'':4} {'wall [ms]':>10} {'x':>6} {'fastest':>8} {'x':>6} {'cpu [ms]':>9} {'x':>6}  rows as new's")
        for way in ways:
            same = "" if way == "new" else _agreement(results[way], results["new"])
            print(f"  {way:4} {med[way]:10.1f} {med[way] / med['new']:6.2f} {low[way]:8.1f} {low[way] / low['new']:6.2f} "
                  f"{cmed[way]:9.1f} {cmed[way] / cmed['new']:6.2f}  {same}")


if __name__ == "__main__":
    main()
