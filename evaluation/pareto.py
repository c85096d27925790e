"""Which lead profile gives the best convoy driveability for a given travel time?

The paper compares two hand-made lead profiles (ramp and cubic "smooth") and concludes that the
smoother one is better for the convoy "although it will result in a larger travel time". This
module asks the question the paper leaves open: drive every profile of an optimised front
(`profiles.optimal.optimise`: minimum comfort objective for each travel time) plus the paper's
step, ramp and smooth through the same convoy, and tabulate

* the lead's travel time [s] and the last vehicle's arrival [s],
* the convoy's driveability: the worst vehicle's score [0-10], the worst peak jerk [m/s^3] (and
  in the paper's convention, per ms) and the worst VDV [m/s^1.75],

and mark the non-dominated set. Dominance is on three objectives to be minimised - lead travel
time, worst-vehicle peak jerk, worst-vehicle VDV: p dominates q when p is no worse in all three
and better in at least one ("no longer travel time, lower
worst-vehicle peak jerk and VDV").

The base convoy is the paper's: 5 vehicles, h = 0.6 s, the "new" gains (scenario fig16), unless
a base scenario file is given, in which case its platoon and dt are used and its profile ignored.

Besides the front's own travel times, one optimised profile is solved at exactly the smooth
profile's travel time, so that the comparison with the smooth profile is at equal time.

Choice of the front (why objective "jerk" with max_jerk = 0.4 m/s^3)
--------------------------------------------------------------------
The lead-optimal profiles do not carry over unchanged to the convoy. At the smooth profile's
travel time, behind the original gains (string stable at h = 0.6 s):

* the integral-of-jerk^2 optimum without a jerk limit has a higher peak jerk than the cubic: the
  cubic's rise is itself the jerk^2-optimal rise, and the optimum spends the time differently
  (a lower cruise speed);
* the peak-jerk optimum (bang-bang jerk) has the lowest peak jerk but jerk jumps of 2 J, whose
  1-32 Hz content raises the VDV above the cubic's;
* the jerk^2 optimum under max_jerk = 0.4 m/s^3 beats the cubic on both at the same travel time.

Behind the new gains (the default base) no LEAD-ONLY optimised profile we tried (jerk,
peak-jerk, jerk with max_jerk 0.35-0.5 m/s^3, accel limits 1.72-2.5 m/s^2) has a lower
worst-vehicle peak jerk than the smooth profile, though several have a lower VDV: the new gains
amplify sustained (low-frequency) jerk by about 12 % per vehicle (sup |Gamma| = 1.148 at
0.58 rad/s), and a lead profile with a lower but longer jerk plateau loses more to this
amplification than it gains, while the cubic's jerk is a short sawtooth, little amplified.
Minimising the lead's comfort is therefore not the same as minimising the convoy's.

The convoy-aware optimum (`evaluation.convoy_optimal`, kind ``"convoy-optimal"``) minimises the
worst FOLLOWER's peak jerk directly (the convoy is linear, so each follower's jerk is a Toeplitz
map of the lead's jerk), with a small penalty on lead jerk differences and |j_lead| <= 0.5
m/s^3 (`CONVOY_JMAX`; the user's jerk limit instead when one is given, `pareto_study`'s
convoy_max_jerk, ``evaluation pareto --jmax``). Judged on the real `platoon.simulate` response,
it dominates the smooth profile behind both gain sets and the follower jerk no longer grows
along the string; the README gives the measured numbers, and ``tests/evaluation/test_pareto.py``
asserts both the lead-only gap and the convoy-aware domination.

The convoy-aware front (``convoy_points``, ``evaluation pareto --convoy-points``, kind
``"convoy-front"``): convoy-optimal leads at `convoy_points` travel times from the minimum time
under the limits (with the lead's jerk cap; `profiles.mintime`, rounded up to the QP's mesh) to
`CONVOY_FRONT_SPAN` times it, the range of the lead-only front, solved along the times with one
follower-jerk map and warm starts (`evaluation.convoy_optimal.convoy_optimal_front`). Each lead
is driven through the convoy once: that 1 ms simulation both verifies the QP's follower-jerk map
and gives the point's measures, so the front is judged on the same simulated worst-vehicle
peak jerk and VDV as every other point, with the QP's prediction (``qp_worst_peak_jerk_mps3``)
beside it.

Whether the lead's own jerk cap binds (``lead_jerk_cap_active``): the convoy-aware optimum
minimises the FOLLOWERS' jerk, but the lead's |j| <= cap can stop it from doing better. Behind a
10-vehicle convoy (fig16 with ``--set platoon.vehicles=10``) at the default cap 0.5 m/s^3 the
convoy-optimal lead has a lower worst peak jerk than the smooth profile but a higher VDV, so it
does not dominate; the cap binds, and at 0.7 it dominates. `convoy_notes` turns the flag into the
line the command prints ("... binds at the optimum; a larger --jmax may lower the followers'
jerk").
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any, Callable, Sequence

from profiles.defaults import FRONT_POINTS

from .compare import convoy_summary, evaluate
from .errors import EvaluationError
from .scoring import Limits

#: The scenario whose convoy is the default base (paper: 5 vehicles, h = 0.6 s, new gains).
DEFAULT_BASE = "fig16"
#: Default limits of the optimised front: the paper's comfortable +-2.5 m/s^2 band, and a jerk
#: limit below the smooth profile's own peak jerk (0.512 m/s^3), see the module notes.
DEFAULT_AMAX = 2.5
DEFAULT_DMAX = 2.5
DEFAULT_JMAX = 0.4
#: Lead jerk limit of the convoy-aware profile [m/s^3] (`evaluation.convoy_optimal`): the
#: followers' jerk is what is minimised, this bound only stops the lead's jerk from chattering.
CONVOY_JMAX = 0.5


@dataclass(frozen=True)
class ParetoPoint:
    """One lead profile driven through the convoy (see the module notes for the fields)."""

    label: str
    kind: str                    # "optimal", "convoy-optimal", "convoy-front", "step", "ramp" or "smooth"
    profile: Any                 # VelocityProfile of the lead
    rows: tuple[dict[str, Any], ...]
    summary: dict[str, Any]
    dominated: bool = False

    @property
    def convoy(self) -> dict[str, Any]:
        """For a convoy-optimal lead, the QP's predicted worst follower peak jerk [m/s^3], the
        lead's jerk cap [m/s^3] and whether it binds at the optimum; None for the others."""
        m = self.profile.meta if self.kind in CONVOY_KINDS else {}
        return {"qp_worst_peak_jerk_mps3": m.get("qp_worst_peak_jerk_mps3"),
                "lead_jerk_cap_mps3": m.get("lead_jerk_cap_mps3"), "lead_jerk_cap_active": m.get("lead_jerk_cap_active")}

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready record (keys with units; the `convoy` keys None for a lead-only point)."""
        s = self.summary
        return {"label": self.label, "kind": self.kind, "travel_time_s": self.profile.travel_time,
                "last_arrival_time_s": s["last_arrival_time_s"], "lead_peak_accel_mps2": self.profile.peak_accel,
                "lead_peak_jerk_mps3": self.profile.peak_jerk,
                "worst_driveability_score": s["worst_driveability_score"], "worst_vehicle": s["worst_vehicle"],
                "mean_driveability_score": s["mean_driveability_score"],
                "worst_peak_jerk_mps3": s["worst_peak_jerk_mps3"],
                "worst_peak_jerk_mps2_per_ms": s["worst_peak_jerk_mps2_per_ms"],
                "worst_vdv_mps175": s["worst_vdv_mps175"], "peak_abs_accel_mps2": s["peak_abs_accel_mps2"],
                "string_amplification": s["string_amplification"], "min_gap_m": s["min_gap_m"],
                "collided": s["collided"], **self.convoy, "dominated": self.dominated}


def _objectives(p: dict[str, Any]) -> tuple[float, float, float]:
    return (p["travel_time_s"], p["worst_peak_jerk_mps3"], p["worst_vdv_mps175"])


def dominates(p: dict[str, Any], q: dict[str, Any]) -> bool:
    """True when p is no worse than q in travel time, worst peak jerk and worst VDV, and better in one."""
    a, b = _objectives(p), _objectives(q)
    return all(x <= y for x, y in zip(a, b)) and any(x < y for x, y in zip(a, b))


#: Kinds of point that come from an optimiser: lead-only, convoy-aware at the smooth profile's
#: travel time, and the convoy-aware front.
OPTIMISED_KINDS = ("optimal", "convoy-optimal", "convoy-front")
#: The convoy-aware kinds (`evaluation.convoy_optimal`).
CONVOY_KINDS = ("convoy-optimal", "convoy-front")

#: Travel times are known to one grid step; equal within this [s] counts as "no longer".
TIME_TOLERANCE = 1.5e-3


def strictly_dominates(p: dict[str, Any], q: dict[str, Any]) -> bool:
    """The issue's test: no longer travel time (to `TIME_TOLERANCE`) and strictly lower worst peak jerk and VDV."""
    return (p["travel_time_s"] <= q["travel_time_s"] + TIME_TOLERANCE and p["worst_peak_jerk_mps3"] < q["worst_peak_jerk_mps3"]
            and p["worst_vdv_mps175"] < q["worst_vdv_mps175"])


#: Most points of a study's front (`pareto_study`, ``evaluation pareto --points``, the report's fronts).
MAX_POINTS = 50


def mark_dominated(points: Sequence[dict[str, Any]]) -> list[bool]:
    """For each point, whether some other point dominates it (O(n^2); fronts are small)."""
    return [any(dominates(q, p) for j, q in enumerate(points) if j != i) for i, p in enumerate(points)]


def _base(base: Any, overrides: Sequence[str] = ()) -> tuple[Any, float]:
    import platoon

    sc = platoon.load_scenario(base if base is not None else DEFAULT_BASE, overrides=list(overrides))
    return sc.platoon, sc.dt


def _drive(label: str, kind: str, prof: Any, convoy: Any, dt: float, limits: Limits | None,
           resp: Any = None) -> ParetoPoint:
    """Evaluate `prof` behind `convoy`: simulated here, or `resp` when the caller has simulated it."""
    import platoon

    if abs(prof.dt - dt) > 1e-12:
        prof = prof.resample(dt)
    if resp is None:
        resp = platoon.simulate(prof, convoy, dt=dt)
    rows = evaluate(resp, limits, scenario=label)
    return ParetoPoint(label, kind, prof, tuple(rows), convoy_summary(resp, rows))


#: The convoy-aware front spans the same range as the lead-only one: from the minimum time under
#: the limits (with the lead's jerk cap) to this factor of it.
CONVOY_FRONT_SPAN = 1.5


def convoy_front_times(distance: float, limits: Any, points: int, mesh_step: float) -> list[float]:
    """`points` travel times [s] for the convoy-aware front: evenly from the minimum time under
    `limits` (`profiles.mintime`, rounded up to a whole mesh step, on which the fixed-mesh
    problem is feasible or nearly) to `CONVOY_FRONT_SPAN` times it."""
    import math

    from profiles.mintime import minimum_time

    t_min = minimum_time(distance, limits)
    lo = math.ceil(t_min / mesh_step - 1e-9) * mesh_step
    hi = max(lo, CONVOY_FRONT_SPAN * t_min)
    if points == 1:
        return [lo]
    return [lo + (hi - lo) * k / (points - 1) for k in range(points)]


def convoy_front(distance: float, limits: Any, convoy: Any, dt: float, points: int,
                 score_limits: Limits | None = None, progress: Callable[[str], None] | None = None) -> list[ParetoPoint]:
    """The convoy-aware front (`evaluation.convoy_optimal.convoy_optimal_front`) as Pareto points.

    Each lead is driven through the convoy once (the simulation that verifies it) and evaluated
    like every other point; kind ``"convoy-front"``. Travel times too short for the limits on
    the QP's mesh are left out (said through `progress`).
    """
    from .convoy_optimal import DEFAULT_MESH_STEP, convoy_optimal_front

    times = convoy_front_times(distance, limits, points, DEFAULT_MESH_STEP)
    front = convoy_optimal_front(distance, limits, convoy, times, dt=dt, progress=progress)
    return [_drive(f"convoy-optimal T={p.travel_time_s:.2f} s", "convoy-front", p.profile, convoy, dt, score_limits,
                   resp=p.response) for p in front]


def convoy_notes(points: Sequence[ParetoPoint]) -> list[str]:
    """One line per convoy-aware result on whether the lead's own jerk cap binds at its optimum
    (module notes): at the smooth profile's travel time, and over the front."""
    notes = []
    at = [p for p in points if p.kind == "convoy-optimal"]
    smooth = next((p.as_dict() for p in points if p.kind == "smooth"), None)
    for p in at:
        m = p.profile.meta
        beats = smooth is not None and strictly_dominates(p.as_dict(), smooth)
        lead = f"convoy-optimal lead at the smooth profile's travel time ({'dominates' if beats else 'does not dominate'} smooth)"
        notes.append(f"{lead}: {m['note']}")
    front = [p for p in points if p.kind == "convoy-front"]
    if front:
        cap = front[0].profile.meta["lead_jerk_cap_mps3"]
        bind = [p.profile.travel_time for p in front if p.profile.meta["lead_jerk_cap_active"]]
        if bind:
            notes.append(f"convoy-aware front: the lead's jerk cap ({cap:g} m/s^3) binds at T = "
                         f"{', '.join(f'{t:.2f}' for t in bind)} s; a larger --jmax may lower the followers' jerk there")
        else:
            notes.append(f"convoy-aware front: the lead's jerk cap ({cap:g} m/s^3) binds at no point")
    return notes


@functools.lru_cache(maxsize=4)
def _front(distance: float, lim: Any, objective: str, points: int) -> tuple[Any, ...]:
    """The optimised front's profiles in increasing travel time (cached: the report reuses it per base)."""
    from profiles import optimal

    front = optimal.optimise(distance, lim, objective=objective, points=points)
    return tuple(sorted((fp.profile for fp in front.points), key=lambda p: p.travel_time))


@functools.lru_cache(maxsize=4)
def _at_time(distance: float, lim: Any, objective: str, travel_time: float) -> Any:
    from profiles import optimal

    return optimal.solve_profile(distance, lim, objective, travel_time=travel_time)


@functools.lru_cache(maxsize=4)
def _convoy_at_time(distance: float, lim: Any, convoy: Any, dt: float, travel_time: float) -> Any:
    from .convoy_optimal import convoy_optimal_profile

    return convoy_optimal_profile(distance, lim, convoy, travel_time, dt=dt)


def pareto_study(distance: float = 720.0, vmax: float = 15.4, *, points: int = FRONT_POINTS, base: Any = None,
                 max_accel: float = DEFAULT_AMAX, max_decel: float = DEFAULT_DMAX,
                 max_jerk: float | None = DEFAULT_JMAX,
                 objective: str = "jerk", limits: Limits | None = None, convoy_aware: bool = True,
                 convoy_max_jerk: float | None = None, convoy_points: int = 0, overrides: Sequence[str] = (),
                 progress: Callable[[str], None] | None = None) -> list[ParetoPoint]:
    """Optimised front plus step, ramp and smooth, each driven through the base convoy.

    Parameters
    ----------
    distance : float [m]
    vmax : float [m/s]
    points : int
        Points requested from the optimiser's front, in [2, `MAX_POINTS`] (50: each point is an
        optimisation and a convoy simulation, about a second each; checked before any work).
    base : path or packaged scenario name, optional
        Scenario whose platoon and dt are used (default ``fig16``).
    max_accel, max_decel : float [m/s^2]
        Limits of the optimised front (default the paper's comfortable 2.5 m/s^2).
    max_jerk : float [m/s^3] or None
        Jerk limit of the front (default 0.4, module notes); None for none.
    objective : {"jerk", "peak-jerk", "vdv"}
        Comfort objective of the front.
    limits : Limits, optional
        Scoring limits.
    convoy_aware : bool
        Add the convoy-aware optimum (`evaluation.convoy_optimal`, kind ``"convoy-optimal"``,
        |j| <= `CONVOY_JMAX`, or 1.5 x the smooth profile's peak jerk where that is infeasible)
        within the smooth profile's travel time (default). Skipped when a vehicle of the base
        convoy saturates (the convoy is then not linear) or no such profile exists (limits tighter
        than the smooth profile's own).
    convoy_max_jerk : float [m/s^3], optional
        The lead's jerk limit for the convoy-aware profile instead of `CONVOY_JMAX` and its
        fallback: a limit the user sets is kept, and the profile skipped if it cannot be met. Also
        the cap of the convoy-aware front (default `CONVOY_JMAX`).
    convoy_points : int
        Points of the convoy-aware front (`convoy_front`: convoy-optimal leads over travel time,
        kind ``"convoy-front"``), in [0, `MAX_POINTS`]; 0 (default) for none. Skipped, like the
        convoy-aware profile, behind a saturating convoy.
    overrides : sequence of str
        ``key=value`` overrides of the base scenario (``evaluation pareto --set``), e.g.
        ``platoon.vehicles=10``.

    Returns
    -------
    list of ParetoPoint, the optimised ones in order of travel time, then the one at the smooth
    profile's travel time, the convoy-aware one, the convoy-aware front in order of travel time,
    step, ramp, smooth; each with ``dominated`` set (over all of them). `convoy_notes` says
    whether the lead's jerk cap binds at the convoy-aware optima.
    """
    import profiles
    from profiles.errors import InfeasibleProfileError
    from profiles.limits import ProfileLimits

    from profiles.ranges import check as check_range, check_integer

    points = check_integer("points", points, 2, MAX_POINTS, "each point is an optimisation and a convoy "
                           "simulation, about a second each", EvaluationError)
    distance = check_range("distance", distance, EvaluationError)
    vmax = check_range("vmax", vmax, EvaluationError)
    if objective not in ("jerk", "peak-jerk", "vdv", "time") or not isinstance(objective, str):
        raise EvaluationError(f"objective: must be one of jerk, peak-jerk, vdv, time, got {objective!r}")
    if convoy_max_jerk is not None:
        check_range("max_jerk", convoy_max_jerk, EvaluationError, "convoy_max_jerk")
    convoy_points = check_integer("convoy_points", convoy_points, 0, MAX_POINTS, "each point is a QP and a convoy "
                                  "simulation", EvaluationError)
    if isinstance(overrides, str) or not all(isinstance(o, str) for o in overrides):
        raise EvaluationError(f"overrides: must be a list of 'key=value' strings, got {overrides!r}")
    if not isinstance(convoy_aware, bool):
        raise EvaluationError(f"convoy_aware: must be True or False, got {convoy_aware!r}")
    if limits is not None and not isinstance(limits, Limits):
        raise EvaluationError(f"limits: must be an evaluation.scoring.Limits, got {type(limits).__name__}")
    if progress is not None and not callable(progress):
        raise EvaluationError(f"progress: must be callable, got {type(progress).__name__}")
    lim = ProfileLimits(vmax, max_accel, max_decel, max_jerk)  # ranges checked (ProfileError, a ValueError)
    convoy, dt = _base(base, overrides)
    say = progress or (lambda _msg: None)
    say(f"optimising a {points}-point '{objective}' front over {distance:g} m at vmax {vmax:g} m/s")
    fprofiles = _front(float(distance), lim, objective, points)
    out: list[ParetoPoint] = []
    for k, prof in enumerate(fprofiles, 1):
        say(f"[{k}/{len(fprofiles)}] convoy behind optimal profile T = {prof.travel_time:.2f} s")
        out.append(_drive(f"optimal {objective} T={prof.travel_time:.2f} s", "optimal", prof, convoy, dt, limits))
    hand = {kind: profiles.ANALYTIC[kind](distance, vmax) for kind in ("step", "ramp", "smooth")}
    t_smooth = hand["smooth"].travel_time
    if objective != "time" and fprofiles and fprofiles[0].travel_time <= t_smooth:
        say(f"optimal profile at the smooth profile's travel time {t_smooth:.2f} s")
        prof = _at_time(float(distance), lim, objective, t_smooth)
        out.append(_drive(f"optimal {objective} at smooth's T={t_smooth:.2f} s", "optimal", prof, convoy, dt, limits))
    if convoy_aware and not any(v.saturated for v in convoy.vehicles):
        say(f"convoy-aware optimal profile within the smooth profile's travel time {t_smooth:.2f} s")
        # |j_lead| <= CONVOY_JMAX, or, when that is too tight for this distance and speed, 1.5 x
        # the smooth profile's own peak jerk (which it reaches in the same time)
        prof = None
        caps = ((convoy_max_jerk,) if convoy_max_jerk is not None else
                tuple(dict.fromkeys((CONVOY_JMAX, max(CONVOY_JMAX, 1.5 * hand["smooth"].peak_jerk)))))
        for jcap in caps:
            try:
                prof = _convoy_at_time(float(distance), ProfileLimits(vmax, max_accel, max_decel, jcap), convoy,
                                       float(dt), t_smooth)
                break
            except InfeasibleProfileError as exc:  # e.g. accel limits below the smooth profile's own
                say(f"no convoy-aware profile with |j| <= {jcap:.3g} m/s^3: {exc}")
        if prof is not None:
            out.append(_drive(f"convoy-optimal at smooth's T<={t_smooth:.2f} s", "convoy-optimal", prof, convoy, dt,
                              limits))
            say(f"convoy-optimal at smooth's travel time: {prof.meta['note']}")
    if convoy_points and any(v.saturated for v in convoy.vehicles):
        say("convoy-aware front skipped: a vehicle of the base convoy has actuator limits (the convoy is not linear)")
    elif convoy_points:
        jcap = convoy_max_jerk if convoy_max_jerk is not None else CONVOY_JMAX
        say(f"convoy-aware front: {convoy_points} convoy-optimal leads with |j| <= {jcap:g} m/s^3, each verified "
            "by a full simulation")
        out.extend(convoy_front(float(distance), ProfileLimits(vmax, max_accel, max_decel, jcap), convoy, float(dt),
                                convoy_points, limits, say))
    for kind, prof in hand.items():
        say(f"convoy behind the {kind} profile")
        out.append(_drive(kind, kind, prof, convoy, dt, limits))
    recs = [p.as_dict() for p in out]
    flags = mark_dominated(recs)
    return [ParetoPoint(p.label, p.kind, p.profile, p.rows, p.summary, f) for p, f in zip(out, flags)]


def dominating_smooth(points: Sequence[ParetoPoint]) -> list[ParetoPoint]:
    """The optimised points (lead-only or convoy-aware) that strictly dominate the smooth profile (issue criterion)."""
    smooth = next(p for p in points if p.kind == "smooth").as_dict()
    return [p for p in points if p.kind in OPTIMISED_KINDS and strictly_dominates(p.as_dict(), smooth)]


__all__ = ["MAX_POINTS", "ParetoPoint", "dominates", "strictly_dominates", "mark_dominated", "pareto_study", "dominating_smooth",
           "DEFAULT_BASE", "CONVOY_JMAX", "OPTIMISED_KINDS", "CONVOY_KINDS", "convoy_front", "convoy_front_times",
           "convoy_notes", "CONVOY_FRONT_SPAN"]
