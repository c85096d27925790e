"""What runs on a worker: a chunk of cases in, one row per case (and per vehicle) out.

`run_chunk(plan, cases)` builds each case's scenario from its resolved configuration (the checks
of `platoon.load_scenario`, without a file), simulates it, scores it (`evaluation.compare`) and
adds, for a uniform convoy, the design measures of its gains (`design_measures`). Only the rows
go back to the driver: trajectories stay on the worker and are dropped with the case.

Workers simulate on one thread (``PLATOON_THREADS=1``, set here before the simulator first
asks): a worker process per core is the parallelism, and a second simulator thread per process
would oversubscribe the cores. Lead profiles are cached per worker by their configuration and
grid (a grid sweep runs many convoys behind one lead), design measures by the gains, lag, delay
and headway they depend on; neither cache changes a number.
"""

from __future__ import annotations

import functools
import json
import math
import os
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any

#: Keys of a case row after its id, index and parameters, in order (their units in the names).
MEASURE_KEYS = ("travel_time_s", "last_arrival_time_s", "worst_driveability_score", "mean_driveability_score",
                "worst_peak_jerk_mps3", "worst_vdv_mps175", "peak_abs_accel_mps2", "string_amplification",
                "min_gap_m", "min_time_gap_s", "collided", "reversed", "diverged", "peak_gain", "string_stable",
                "min_headway_s", "d_stability_margin", "d_stable", "error")
BOOL_KEYS = ("collided", "reversed", "diverged", "string_stable", "d_stable")
STRING_KEYS = ("error",)
#: Lead profiles kept per worker.
PROFILE_CACHE = 32


@dataclass(frozen=True)
class Plan:
    """What every task needs besides its cases (small: sent with each task).

    Attributes
    ----------
    spec : SweepSpec
    base_cfg : dict
        The base configuration (`cases.base_config`).
    base_dir : str
        Folder of the base scenario (a csv profile's file is relative to it).
    source : str
        Label of the base in error messages.
    limits : evaluation.scoring.Limits
    salt : str
        Hashed into the case ids (`cases.case_id`).
    """

    spec: Any
    base_cfg: dict
    base_dir: str
    source: str
    limits: Any
    salt: str


@functools.lru_cache(maxsize=PROFILE_CACHE)
def _cached_profile(section_json: str, dt: float, base_dir: str, source: str) -> Any:
    """The profile of a (validated) profile section on grid dt, or the problems (a list)."""
    from platoon.schema import Checker, validate_profile

    ck = Checker({}, source)
    prof = validate_profile(ck, {"profile": json.loads(section_json)}, dt, Path(base_dir))
    return list(ck.problems) if ck.problems else prof


def scenario_from_config(cfg: dict, base_dir: str = ".", source: str = "sweep case") -> Any:
    """A `platoon.scenario.Scenario` of a case: `platoon.scenario.scenario_from_config` (the checks
    of `platoon.load_scenario`, without a file) with the sweep's profile builder. Profiles are built
    once per distinct profile section and grid (`_cached_profile`), and a ``convoy-optimal`` section
    (not a scenario kind) is validated as a smooth profile over the same distance and speed, then
    solved for the case's own convoy (`evaluation.convoy_optimal.convoy_optimal_profile`).

    Raises
    ------
    ScenarioError
        One line per problem (source: `source`).
    """
    from platoon.scenario import scenario_from_config as validate

    def build(ck: Any, top: dict, dt: float | None, plat: Any) -> Any:
        section = top.get("profile")
        convoy_optimal = isinstance(section, dict) and section.get("kind") == "convoy-optimal"
        if convoy_optimal:
            lim = section.get("limits") or {}
            section = {"kind": "smooth", "distance": section.get("distance"), "vmax": lim.get("max_speed")}
        if dt is None:
            return None
        got = _cached_profile(json.dumps(section, sort_keys=True), dt, base_dir, source)
        if isinstance(got, list):
            ck.problems += got
            return None
        if convoy_optimal and plat is not None:
            return _convoy_optimal(top["profile"], plat, dt)
        return got

    return validate(cfg, source=source, name="case", base_dir=base_dir, profile=build)


def _convoy_optimal(section: dict, plat: Any, dt: float) -> Any:
    from profiles.limits import ProfileLimits

    from ..convoy_optimal import convoy_optimal_profile

    lim = ProfileLimits(**section["limits"])
    return convoy_optimal_profile(float(section["distance"]), lim, plat, float(section["travel_time"]), dt=dt)


# ---------------------------------------------------------------------------------------- design
@functools.lru_cache(maxsize=4096)
def _string(lag: float, delay: float, kp: float, kd: float, headway: float, feedforward: str) -> tuple[float, bool]:
    from platoon.design import STRING_TOL, DesignError, string_stability
    from platoon.design.study import string_peak_grid
    from platoon.model import Controller, Vehicle

    veh = Vehicle(lag=lag, delay=delay)
    try:
        ss = string_stability(veh, Controller(kp=kp, kd=kd, headway=headway, feedforward=feedforward))
    except DesignError:
        # the exact-delay root count can fail where a root sits on its search rectangle (e.g. kP 0.5,
        # kD 0.8, h 1.5 s): the drawing grid's check instead (Pade order 6, `string_peak_grid`)
        peak = float(string_peak_grid(veh, kp, kd, headway, feedforward))
        return peak, bool(math.isfinite(peak) and peak <= 1.0 + STRING_TOL)
    return float(ss.peak_gain), bool(ss.string_stable)


@functools.lru_cache(maxsize=4096)
def _string_fast(lag: float, delay: float, kp: float, kd: float, headway: float, feedforward: str) -> tuple[float, bool]:
    """sup|Gamma(jw)| on the drawing grid of `platoon.design.string_peak_grid` (600 frequencies,
    1e-3..1e2 rad/s, +inf where the follower loop is unstable by its Pade-6 roots): about 1 ms
    against ~25 ms for the exact `string_stability` (whose root count of the exact-delay loop is
    the cost); the peak agrees to ~1e-4 on the paper's gains."""
    from platoon.design import STRING_TOL
    from platoon.design.study import string_peak_grid
    from platoon.model import Vehicle

    peak = float(string_peak_grid(Vehicle(lag=lag, delay=delay), kp, kd, headway, feedforward))
    return peak, bool(math.isfinite(peak) and peak <= 1.0 + STRING_TOL)


@functools.lru_cache(maxsize=4096)
def _min_headway(lag: float, delay: float, kp: float, kd: float, feedforward: str) -> float:
    from platoon.design import min_string_stable_headway
    from platoon.model import Controller, Vehicle

    return float(min_string_stable_headway(Vehicle(lag=lag, delay=delay),
                                           Controller(kp=kp, kd=kd, headway=0.6, feedforward=feedforward)))


@functools.lru_cache(maxsize=4096)
def _margin(lag: float, delay: float, kp: float, kd: float, sigma: float, zeta: float, omega_max: float) -> float:
    """The smallest normalised pole margin of the paper's design loop (1 + K G, Pade 1):
    min(settling / sigma, damping angle / theta, bandwidth / omega_max) [-]; >= 0 inside D."""
    from platoon.design import DSpec, characteristic_polynomial, pole_margins
    from platoon.model import Vehicle

    spec = DSpec(sigma, zeta, omega_max)
    poly = characteristic_polynomial(Vehicle(lag=lag, delay=delay), loop="kg", pade_order=1)
    m = pole_margins(poly.roots(kp, kd), spec)
    theta = max(math.degrees(spec.theta), 1.0)
    return float(min(m["settling_margin_1ps"] / max(spec.sigma, 1e-3), m["angle_margin_deg"] / theta,
                     m["bandwidth_margin_radps"] / spec.omega_max))


def design_measures(platoon: Any, stability: str, dspec: dict) -> dict:
    """sup|Gamma(jw)| and string stability, the minimum string-stable headway [s] and the
    D-stability margin of the gains, for a uniform convoy (every vehicle and controller alike);
    None for a mixed one or ``'none'``. ``'full'``: the exact `platoon.design.string_stability`
    and `min_string_stable_headway` (~25 ms and ~0.4 s a gain pair, cached); ``'fast'``: the
    drawing grid's sup|Gamma| (`_string_fast`, +inf where the follower loop is unstable) and no
    minimum headway."""
    out = dict.fromkeys(("peak_gain", "string_stable", "min_headway_s", "d_stability_margin", "d_stable"))
    if stability == "none" or len(set(platoon.vehicles)) != 1 or len(set(platoon.controllers)) != 1:
        return out
    from platoon.design import PAPER_OMEGA_MAX, PAPER_SIGMA, PAPER_ZETA

    v, c = platoon.vehicles[0], platoon.controllers[0]
    string = _string if stability == "full" else _string_fast
    out["peak_gain"], out["string_stable"] = string(v.lag, v.delay, c.kp, c.kd, c.headway, c.feedforward)
    if stability == "full":
        h = _min_headway(v.lag, v.delay, c.kp, c.kd, c.feedforward)
        out["min_headway_s"] = h if math.isfinite(h) else None
    margin = _margin(v.lag, v.delay, c.kp, c.kd, dspec.get("sigma", PAPER_SIGMA), dspec.get("zeta", PAPER_ZETA),
                     dspec.get("omega_max", PAPER_OMEGA_MAX))
    out["d_stability_margin"], out["d_stable"] = margin, margin >= 0.0
    return out


# ---------------------------------------------------------------------------------------- a chunk
def _error_row(msg: str) -> dict:
    row = dict.fromkeys(MEASURE_KEYS)
    row["error"] = msg
    return row


def run_case(plan: Plan, cfg: dict) -> tuple[dict, list[dict]]:
    """(case measures, per-vehicle rows) of one resolved configuration; a case whose scenario
    is invalid or whose simulation fails yields a row with ``error`` set and no measures."""
    from .. import compare

    try:
        try:
            sc = scenario_from_config(cfg, plan.base_dir, plan.source)
        except ValueError as exc:  # an optimised lead infeasible under the default jerk limit: the fallback
            alt = _jerk_fallback(cfg, plan.spec, exc)
            if alt is None:
                raise
            sc = scenario_from_config(alt, plan.base_dir, plan.source)
        # summaries only: each vehicle measured as the simulator finishes it, no trajectory kept
        res = compare.run_scenario(sc, plan.limits, store=False)
        rows, s = list(res.rows), res.summary
    except (ValueError, RuntimeError) as exc:  # the toolkit's user errors and solver failures
        return _error_row(" ".join(str(exc).split())[:500] or type(exc).__name__), []
    out = {"travel_time_s": sc.profile.travel_time, "last_arrival_time_s": s["last_arrival_time_s"],
           "worst_driveability_score": s["worst_driveability_score"],
           "mean_driveability_score": s["mean_driveability_score"], "worst_peak_jerk_mps3": s["worst_peak_jerk_mps3"],
           "worst_vdv_mps175": s["worst_vdv_mps175"], "peak_abs_accel_mps2": s["peak_abs_accel_mps2"],
           "string_amplification": s["string_amplification"], "min_gap_m": s["min_gap_m"],
           "min_time_gap_s": s["min_time_gap_s"], "collided": bool(s["collided"]),
           "reversed": bool(s["reversed_vehicles"]), "diverged": bool(s["diverged_vehicles"])}
    try:
        out.update(design_measures(sc.platoon, plan.spec.stability, plan.spec.dspec))
    except ValueError as exc:  # gains at the edge of the design's ranges: the row still stands
        out.update(dict.fromkeys(("peak_gain", "string_stable", "min_headway_s", "d_stability_margin", "d_stable")))
        out["error"] = f"design measures: {' '.join(str(exc).split())[:300]}"
    out.setdefault("error", None)
    vrows = [{k: v for k, v in r.items() if k != "scenario"} for r in rows] if plan.spec.per_vehicle else []
    return {k: out.get(k) for k in MEASURE_KEYS}, vrows


def _jerk_fallback(cfg: dict, spec: Any, exc: Exception) -> dict | None:
    """The configuration with an optimised lead's jerk limit raised to 1.5 x the smooth profile's
    own peak jerk, as `evaluation.pareto` does, when the default limit (0.4 / 0.5 m/s^3, set for
    the paper's 720 m) made it infeasible and the spec set none; else None."""
    from platoon.composition import copy_config

    prof = cfg.get("profile")
    if ("infeasible" not in str(exc) or not isinstance(prof, dict) or "max_jerk" in spec.optimal
            or prof.get("kind") not in ("optimal", "convoy-optimal")):
        return None
    import profiles

    lim = prof["limits"]
    cap = 1.5 * float(profiles.cubic(float(prof["distance"]), float(lim["max_speed"])).peak_jerk)
    if cap <= lim["max_jerk"]:
        return None
    alt = copy_config(cfg)
    alt["profile"]["limits"]["max_jerk"] = cap
    return alt


def run_chunk(plan: Plan, chunk: int, cases: list) -> dict:
    """Rows of a chunk of cases (`cases.Case`): ``{'chunk', 'cases': [...], 'vehicles': [...]}``.

    Each case row holds ``case_id``, ``case_index``, the axis values under their keys and
    `MEASURE_KEYS`; each vehicle row ``case_id`` and the keys of `evaluation.compare.evaluate`.
    """
    from .cases import resolve_config

    if _in_dask_worker():  # one simulator thread per worker process (module notes); not in the driver
        os.environ["PLATOON_THREADS"] = "1"
    spec = plan.spec
    rows, vrows = [], []
    for case in cases:
        cfg = resolve_config(plan.base_cfg, spec, case.params)
        try:
            measures, vr = run_case(plan, cfg)
        except Exception as exc:  # noqa: BLE001 -- a bug in one case must not cost the sweep
            measures, vr = _error_row(f"{type(exc).__name__}: {exc}; {traceback.format_exc(limit=2)}"[:500]), []
        rows.append({"case_id": case.case_id, "case_index": case.index, **dict(zip(spec.keys, case.params)),
                     **measures})
        vrows += [{"case_id": case.case_id, **r} for r in vr]
    return {"chunk": chunk, "cases": rows, "vehicles": vrows}


def _in_dask_worker() -> bool:
    import sys

    if "distributed" not in sys.modules:
        return False
    from distributed import get_worker

    try:
        get_worker()
    except ValueError:
        return False
    return True


def probe() -> str:
    """The toolkit's version on this worker (the driver checks every worker has it)."""
    import evaluation

    return str(getattr(evaluation, "__version__", "?"))


__all__ = ["Plan", "MEASURE_KEYS", "run_chunk", "run_case", "scenario_from_config", "design_measures", "probe"]
