"""Driveability tables: one row per vehicle of a simulated convoy, one block per scenario.

`evaluate` turns a `platoon.ConvoyResponse` into rows (dicts keyed with units, JSON-ready):
the measures of `evaluation.driveability` for every follower, its convoy measures (min gap,
min time gap, arrival time) and its 0-10 scores (`evaluation.scoring`). `compare` loads and
simulates scenario files and concatenates their rows. `to_csv` / `to_markdown` / `to_json_rows`
write the table.

Vehicle numbering follows the paper: vehicles 1..N are the convoy (the response's rows 0..N-1);
vehicle 0 is the desired profile driven exactly (the "virtual lead", not scored).

One case, fast (a sweep runs thousands): `run_scenario(..., store=False)` stores no trajectory;
`VehicleMeasurer`, given to `platoon.simulate` as ``on_vehicle``, measures each vehicle as the
simulator finishes it (`vehicle_measures`: one validated pass, `driveability.measures_trusted`)
and `evaluate` turns those measures into the same rows, bit for bit, as from stored trajectories.
The kinematic numbers come from the simulator's summary (`SUMMARY_KEYS`), never computed twice;
the limits are parsed once per process (`scoring.default_limits`, `scoring.load_limits`).
`benchmarks/bench_case.py` times a case this way, as a former revision ran it and as it ran before
issue 14, in the same run.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from typing import Any, Callable, Iterable, NamedTuple, Sequence

import numpy as np

from profiles import atomic_write_text
from profiles.output import format_value

from . import driveability as d
from .errors import EvaluationError
from .scoring import Limits, default_limits, score_key

#: Columns of the compact Markdown table, in order.
MARKDOWN_COLUMNS = ("scenario", "vehicle", "response_time_s", "initial_bump_mps3", "kick_mps2", "stumble_mps2",
                    "peak_jerk_mps3", "peak_jerk_mps2_per_ms", "vdv_mps175", "peak_abs_accel_mps2",
                    "min_gap_m", "arrival_time_s", "driveability_score", "flags")
#: The flags of a vehicle, shown in the "flags" column of tables (the rows hold each as a boolean).
FLAGS = ("collided", "diverged", "reversed")

#: Keys of a row taken from the simulator's summary (`platoon.response.vehicle_summary`): one
#: definition of each, whether printed by ``platoon simulate`` or by ``evaluation compare``.
SUMMARY_KEYS = ("peak_accel_mps2", "peak_decel_mps2", "peak_abs_accel_mps2", "peak_jerk_mps3", "peak_jerk_mps2_per_ms",
                "rms_jerk_mps3", "peak_speed_mps", "min_speed_mps", "reversed", "min_gap_m", "collided",
                "arrival_time_s", "diverged", "diverged_at_s")


def request_time(response: Any) -> float:
    """When the lead starts to move [s]: the sample before its desired speed or acceleration first
    departs from exactly zero.

    0 for the stop-to-stop profiles; for a drive cycle that starts with idling (US06: about 9 s)
    the end of the idle, so response times measure the convoy, not the cycle's idle period. This
    is the instant motion is requested, not a threshold of perception: any departure counts.
    """
    return _request_time(np.asarray(response.t, dtype=float), getattr(response, "lead", None))


def _request_time(t: np.ndarray, lead: Any) -> float:
    """`request_time` from the grid t [s] and the lead profile on it (None: the first sample)."""
    if lead is None or np.shape(lead.v) != t.shape:
        return float(t[0])
    first = _first_departure(np.asarray(lead.v), np.asarray(lead.a))
    return float(t[max(first - 1, 0)]) if first >= 0 else float(t[0])


def _first_departure(v: np.ndarray, a: np.ndarray) -> int:
    """The first sample where v [m/s] or a [m/s^2] is not exactly zero, -1 if none: searched in
    growing chunks from the start, since a lead departs within its first samples or after an idle
    of seconds, not after a whole trace (a sweep asks once a case)."""
    lo, step = 0, 256
    while lo < v.size:
        hi = min(v.size, lo + step)
        idx = np.flatnonzero((v[lo:hi] != 0.0) | (a[lo:hi] != 0.0))
        if idx.size:
            return lo + int(idx[0])
        lo, step = hi, 4 * step
    return -1


class VehicleMeasures(NamedTuple):
    """What `vehicle_measures` takes of one vehicle: the keys of
    `driveability.driveability_measures` and the min time gap [s] (None: no predecessor)."""

    measures: dict[str, Any]
    min_time_gap_s: float | None


def vehicle_measures(t: np.ndarray, k: int, a: np.ndarray, v: np.ndarray, gap: np.ndarray | None,
                     t_request: float) -> VehicleMeasures:
    """(driveability measures, min time gap [s] or None) of one vehicle from trusted samples.

    t [s] the grid, a [m/s^2], v [m/s] and gap [m] (None: no predecessor) the vehicle's samples,
    of which the first k are measured (all, or those before it diverged). The arrays must already
    be valid (`_checked_rows` in `evaluate`; the simulator's own, in `platoon.simulate`'s
    ``on_vehicle``). The grid step is that of the first k samples, as `driveability.check_trace`
    computes it, so that the numbers are those of the public measures bit for bit.
    """
    if k >= 2:
        tk, ak = t[:k], a[:k]
        dt = float((tk[-1] - tk[0]) / (k - 1))
        t0, k0 = d._request_index(tk, min(t_request, float(tk[-1])))
        m = d.measures_trusted(tk, ak, dt, t0, k0)
    else:
        m = dict.fromkeys(d.DRIVEABILITY_KEYS)  # nothing measurable
    tgap = None if gap is None or k < 1 else d._min_time_gap(gap[:k], v[:k], d.MOVING_SPEED)
    return VehicleMeasures(m, tgap)


class VehicleMeasurer:
    """`platoon.simulate`'s ``on_vehicle`` that takes `vehicle_measures` of each vehicle as it
    finishes, so that `evaluate` needs no trajectories (`run_scenario` with ``store=False``).

    The request time (`request_time`) is found from the lead at the first vehicle; one instance
    serves one simulation.
    """

    def __init__(self) -> None:
        self.t_request: float | None = None

    def __call__(self, samples: Any) -> VehicleMeasures:
        if self.t_request is None:
            self.t_request = _request_time(samples.t, samples.lead)
        return vehicle_measures(samples.t, samples.valid, samples.a, samples.v, samples.gap, self.t_request)


def _row(i: int, summary: dict[str, Any], measured: VehicleMeasures, limits: Limits,
         scenario: str) -> dict[str, Any]:
    """The row of vehicle i + 1 from its simulator summary and `vehicle_measures`."""
    m = dict(measured[0])
    m.update({key: summary[key] for key in SUMMARY_KEYS})
    no_pred = summary["min_gap_m"] is None  # a cruise-controlled first vehicle has no predecessor
    row: dict[str, Any] = {"scenario": scenario, "vehicle": i + 1, **m,
                           "min_time_gap_s": None if no_pred else measured[1]}
    if summary["collided"] or summary["diverged"]:
        # a collision or a divergence is a result, not a number: every axis scores 0
        row.update({score_key(lim.measure): 0.0 for lim in limits.limits if lim.measure in m})
        row["driveability_score"] = 0.0
    else:
        row.update(limits.score(m))
        row["driveability_score"] = limits.overall(m)
    return row


def _valid_samples(t: np.ndarray, summary: dict[str, Any]) -> int:
    """Samples of a vehicle that are measured: all, or those before it diverged."""
    return t.size if not summary["diverged"] else int(np.searchsorted(t, summary["diverged_at_s"] - 1e-12))


def evaluate(response: Any, limits: Limits | None = None, *, scenario: str = "",
             t_request: float | None = None) -> list[dict[str, Any]]:
    """One row per convoy vehicle of a simulated response.

    Parameters
    ----------
    response : platoon.ConvoyResponse
        With trajectories (``store=True``): ``t`` [s], (vehicles, samples) ``a`` [m/s^2],
        ``v`` [m/s], ``gap`` [m], and the per-vehicle summaries; or without them, simulated with
        ``on_vehicle=VehicleMeasurer()`` (`run_scenario` with ``store=False``), whose measures
        it then holds (the same numbers bit for bit).
    limits : Limits, optional
        Scoring limits; default the packaged ones.
    scenario : str
        Label put in each row's ``scenario`` column.
    t_request : float [s], optional
        Time of the request (origin of response time and bump); default `request_time`.

    Returns
    -------
    list of dict
        Keys: ``scenario``, ``vehicle`` (1-based), the simulator summary's `SUMMARY_KEYS`,
        every key of `driveability.driveability_measures`, ``min_time_gap_s``, the scores
        ``score_<measure>`` [0-10] (`scoring.score_key`) and ``driveability_score`` [0-10]
        (mean of the six paper measures' scores).

    Notes
    -----
    Each trace is validated once (finite, on a uniform grid: the checks of
    `driveability.check_trace`, with its messages) and every measure is then taken from the same
    arrays (`vehicle_measures`), so the rows are those of the public measure functions bit for bit.
    """
    limits = limits or default_limits()
    measured = getattr(response, "vehicle_results", None)
    if getattr(response, "a", None) is None:
        if measured is None or not all(isinstance(r, VehicleMeasures) for r in measured):
            raise EvaluationError(f"{scenario or 'response'}: trajectories were not stored (simulate with store=True)")
        if t_request is not None:
            raise EvaluationError(f"{scenario or 'response'}: t_request: the measures were taken at the lead's "
                                  "request when simulated; simulate with store=True to measure from another time")
        return [_row(i, s, measured[i], limits, scenario) for i, s in enumerate(response.summaries)]
    t = np.asarray(response.t, dtype=float)
    if t_request is None:
        t_request = request_time(response)
    acc = np.asarray(response.a, dtype=float)
    vel = np.asarray(response.v, dtype=float)
    if acc.ndim != 2 or acc.shape[0] == 0:
        raise EvaluationError(f"{scenario or 'response'}: no vehicles to evaluate")
    gap = None
    grids: set[int] = set()  # prefixes t[:k] already validated
    rows = []
    for i, summary in enumerate(response.summaries):
        # a diverged vehicle is measured over the samples before it left the physical bound
        k = _valid_samples(t, summary)
        if k >= 2:
            _check_row(t, acc[i], k, grids)
        no_pred = summary["min_gap_m"] is None
        if not no_pred and k >= 1:
            if gap is None:
                gap = np.asarray(response.gap, dtype=float)
            _check_gap(gap[i, :k], vel[i, :k])
        rows.append(_row(i, summary, vehicle_measures(t, k, acc[i], vel[i], None if no_pred else gap[i], t_request),
                         limits, scenario))
    return rows


def _check_row(t: np.ndarray, a: np.ndarray, k: int, grids: set[int]) -> None:
    """`driveability.check_trace` of (t[:k], a[:k]): the acceleration every time, the grid once per k."""
    ak = a[:k]
    if k in grids and np.isfinite(ak).all():
        return
    d.check_trace(t[:k], ak)
    grids.add(k)


def _check_gap(gap: np.ndarray, v: np.ndarray) -> None:
    """The checks of `driveability.min_time_gap`, with its messages."""
    if gap.shape != v.shape or gap.size == 0:
        raise EvaluationError(f"gap and v: need equal, non-empty shapes, got {gap.shape} and {v.shape}")
    if not (np.isfinite(gap).all() and np.isfinite(v).all()):
        raise EvaluationError("gap and v: contain NaN or infinite values")


def convoy_summary(response: Any, rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Convoy-level numbers: string amplification, min gap, collision, worst vehicle (JSON-ready)."""
    scored = [r for r in rows if r["driveability_score"] is not None]
    worst = min(scored, key=lambda r: r["driveability_score"]) if scored else rows[0]
    gaps = [r["min_gap_m"] for r in rows if r["min_gap_m"] is not None]
    tgaps = [r["min_time_gap_s"] for r in rows if r["min_time_gap_s"] is not None]
    return {
        "n_vehicles": len(rows),
        "collided_vehicles": [r["vehicle"] for r in rows if r["collided"]],
        "diverged_vehicles": [r["vehicle"] for r in rows if r["diverged"]],
        "reversed_vehicles": [r["vehicle"] for r in rows if r["reversed"]],
        "string_amplification": response.string_amplification,
        "min_gap_m": min(gaps) if gaps else None,
        "min_time_gap_s": min(tgaps) if tgaps else None,
        "collided": any(r["collided"] for r in rows),
        "worst_vehicle": worst["vehicle"],
        "worst_driveability_score": worst["driveability_score"],
        "mean_driveability_score": float(np.mean([r["driveability_score"] for r in scored])) if scored else None,
        "worst_peak_jerk_mps3": _worst(rows, "peak_jerk_mps3"),
        "worst_peak_jerk_mps2_per_ms": _worst(rows, "peak_jerk_mps2_per_ms"),
        "worst_vdv_mps175": _worst(rows, "vdv_mps175"),
        "peak_abs_accel_mps2": _worst(rows, "peak_abs_accel_mps2"),
        "last_arrival_time_s": rows[-1]["arrival_time_s"],
    }


def _worst(rows: Sequence[dict[str, Any]], key: str) -> float | None:
    """Largest value of `key` over the vehicles that have one (None for a vehicle that diverged at once)."""
    values = [r[key] for r in rows if r[key] is not None]
    return max(values) if values else None


@dataclass(frozen=True)
class ScenarioResult:
    """One evaluated scenario: its name, the loaded scenario, the response, rows and summary."""

    name: str
    scenario: Any
    response: Any
    rows: tuple[dict[str, Any], ...]
    summary: dict[str, Any]


def _load(source: Any) -> Any:
    import platoon  # local: keeps `evaluation.driveability` usable without the simulator

    if isinstance(source, (str, bytes)) or hasattr(source, "__fspath__"):
        return platoon.load_scenario(source)
    return source


def run_scenario(source: Any, limits: Limits | None = None, *, store: bool = True) -> ScenarioResult:
    """Load (a path, a packaged name or a loaded scenario), simulate and evaluate one scenario.

    ``store=False`` (for sweeps) keeps no trajectories: each vehicle is measured as the simulator
    finishes it (`VehicleMeasurer`), from memory still in cache, and the result's response holds
    only summaries. The rows are the same bit for bit either way.
    """
    import platoon

    sc = _load(source)
    if store:
        resp = platoon.simulate(sc.profile, sc.platoon, dt=sc.dt, duration=sc.duration)
    else:
        resp = platoon.simulate(sc.profile, sc.platoon, dt=sc.dt, duration=sc.duration, store=False,
                                on_vehicle=VehicleMeasurer())
    name = getattr(sc, "name", "") or str(source)
    rows = evaluate(resp, limits, scenario=name)
    return ScenarioResult(name, sc, resp, tuple(rows), convoy_summary(resp, rows))


def compare(scenarios: Iterable[Any], limits: Limits | None = None,
            progress: Callable[[str], None] | None = None) -> list[ScenarioResult]:
    """Evaluate several scenarios in turn (see `run_scenario`); `progress` gets one line per scenario.

    Every scenario is loaded (and so validated) before the first is simulated, so a bad file
    fails at once.
    """
    loaded = [_load(src) for src in scenarios]
    out = []
    for k, sc in enumerate(loaded, 1):
        if progress:
            progress(f"[{k}/{len(loaded)}] simulating {getattr(sc, 'name', sc)}")
        out.append(run_scenario(sc, limits))
    return out


def all_rows(results: Iterable[ScenarioResult]) -> list[dict[str, Any]]:
    """Rows of every result, in order."""
    return [row for res in results for row in res.rows]


# ---------------------------------------------------------------------------------------- writers
def flags_text(row: dict[str, Any]) -> str:
    """The vehicle's flags (`FLAGS`) that are set, comma separated ('' when none)."""
    return ", ".join(f for f in FLAGS if row.get(f))


def to_markdown(rows: Sequence[dict[str, Any]], columns: Sequence[str] | None = None, digits: int = 4) -> str:
    """A GitHub-flavoured Markdown table of `rows` (header = the unit-suffixed keys)."""
    if not rows:
        return ""
    cols = [c for c in (columns or rows[0].keys()) if c == "flags" or any(c in r for r in rows)]
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    for r in rows:
        lines.append("| " + " | ".join(flags_text(r) if c == "flags" else format_value(r.get(c), digits)
                                       for c in cols) + " |")
    return "\n".join(lines) + "\n"


def csv_text(rows: Sequence[dict[str, Any]]) -> str:
    """CSV of `rows`, every key a column, full precision (repr of floats; empty for None)."""
    if not rows:
        return ""
    cols = list(dict.fromkeys(k for r in rows for k in r))
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        w.writerow(["" if r.get(c) is None else (repr(float(r[c])) if isinstance(r[c], (float, np.floating)) else r[c])
                    for c in cols])
    return buf.getvalue()


def to_csv(rows: Sequence[dict[str, Any]], path: Any) -> None:
    """Write `csv_text(rows)` to path atomically."""
    atomic_write_text(path, csv_text(rows))


__all__ = ["request_time", "evaluate", "vehicle_measures", "VehicleMeasures", "VehicleMeasurer", "convoy_summary", "ScenarioResult", "run_scenario", "compare", "all_rows",
           "to_markdown", "csv_text", "to_csv", "flags_text", "MARKDOWN_COLUMNS", "SUMMARY_KEYS", "FLAGS"]
