"""Optimal rest-to-rest lead profiles and their travel-time / comfort Pareto fronts (CasADi-declared convex programs).

Answers "how much travel time does comfort cost between these two stop signs?": `optimise`
returns a front of optimal profiles, each a full `VelocityProfile`, from the minimum feasible
travel time to a slack bound; `solve_profile` returns one profile; `minimum_time` the minimum
travel time. The problem and its transcriptions are in `profiles.ocp`.

Method
------
1. Minimum time: the closed form of `profiles.mintime` (the rest-to-rest seven-phase motion with
   a jerk limit, the trapezoid or triangle without one), equal to ruckig's to rounding; its phase
   boundaries give the mesh.
2. Comfort at a travel time T (`profiles.ocp`): the time-optimal mesh, subdivided into N
   intervals and stretched by T / T_min, so the slowed time-optimal motion is feasible on it
   (the problem is feasible for every T >= T_min). There the problem is convex and is solved as
   what it is: integral j^2 as a QP (DAQP), peak |j| as an LP (HiGHS), the VDV surrogate by
   a banded primal-dual interior point (`profiles._vdv_ipm`; IPOPT its fallback) started from
   the jerk QP's optimum on the same mesh. Without a jerk limit the ramp's
   mesh is infeasible just above T_min (its corners need acceleration jumps); when the solver
   proves it infeasible the mesh of a jerk-limited time-optimal motion arriving by T is used
   instead (`_finite_jerk_time_optimal`).
3. Front, by the epsilon-constraint method: minimise the comfort objective subject to
   T <= T_k on an even grid of T_k from T_min to ``slack`` x T_min. The constraint is imposed as
   T = T_k: every comfort objective is non-increasing in T (a motion arriving at T' < T_k,
   preceded by a wait at the start stop, is a motion of duration T_k with the same objective:
   waiting at rest adds no jerk and no acceleration), so the bound is active and fixing it loses
   nothing while keeping the problem convex. In T-normalised variables the constraint matrix is
   the same for every T_k (`profiles.ocp` notes): it is built once per mesh, and each solve only
   changes bounds, starting from the previous point's working set (QP) or basis (LP). Points
   dominated in (travel time, reported objective) are dropped. Without a jerk limit the
   objective is unbounded at T_min itself, so the grid starts one step above it.

Reported numbers (`profiles.front.FrontPoint.from_motion`): peak acceleration and deceleration,
peak |j| and the integral of j^2 are exact functions of the piecewise-constant jerk (its node
accelerations and interval jerks); the travel time is the profile's on its grid (the first
sample at rest for good); the VDV is `profiles.comfort.vdv` (1-32 Hz band limiting, eq. (4) of
the paper) of the profile sampled exactly (not interpolated) at 1 ms, also for the ``"vdv"``
objective, which optimises a surrogate. A front point holds its motion (`profiles.front.JerkMotion`)
and samples the 1 ms profile on first access of ``.profile`` (the same arrays as sampling it at
once): the travel time and VDV need only the grid's acceleration and its last samples' speed, so
the measures cost ~1.4 ms a point instead of ~17 ms (`benchmarks/bench_optimise.py`): a
front measures its points after its solves (`FrontPoint.from_motions`), through one pair of
buffers, the grid's acceleration in one compiled pass (`profiles.kinematics.accel_grid`). The fronts
themselves (`Front`, `FrontPoint`) and the comparison with the paper's profiles live in
`profiles.front`.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from . import comfort, kinematics, mintime
from .defaults import FRONT_POINTS
from .errors import InfeasibleProfileError, ProfileError
from .front import OBJECTIVE_MEASURE, Front, FrontPoint, JerkMotion
from .limits import ProfileLimits
from .ocp import (ACCEPTED_STATUSES, COMFORT_OBJECTIVES, OBJECTIVES, OCP, MeshSolution, OptimisationError,
                  build_ocp)
from .profile import VelocityProfile
from .qp import INFEASIBLE
from .ranges import check as check_range, check_budget

#: Intervals of the comfort problems (default).
DEFAULT_INTERVALS = 200
#: Doublings of the stand-in jerk limit tried by `_finite_jerk_time_optimal`.
_FALLBACK_DOUBLINGS = 16
#: Default upper end of a front, as a multiple of the minimum travel time.
DEFAULT_SLACK = 1.5
#: Grid of the resampled profiles [s].
DEFAULT_DT = 1e-3
#: Iteration cap of each comfort solve (DAQP, HiGHS simplex or IPOPT iterations; the VDV's
#: interior point has its own, `profiles.vdv_ocp.IPM_MAX_ITER`, past which IPOPT gets this one).
DEFAULT_MAX_ITER = 3000
#: Phases shorter than this fraction of the minimum time are merged into their neighbours when
#: the mesh is laid out (a phase of 1e-12 T would get an interval of its own).
_PHASE_REL = 1e-9

def _motion(sol: MeshSolution, name: str, meta: dict, dt: float = DEFAULT_DT) -> JerkMotion:
    """The mesh solution as a motion to be sampled on a uniform grid of step dt [s] (lazily: `FrontPoint`)."""
    return JerkMotion(sol.h, sol.u, sol.x, sol.v, sol.a, dt, name, meta)


@functools.lru_cache(maxsize=64)
def _time_optimal(distance: float, limits: ProfileLimits) -> mintime.TimeOptimal:
    return mintime.time_optimal(distance, limits)


def _ramp_time(distance: float, lim: ProfileLimits) -> float:
    """Minimum time without the jerk limit [s]: a lower bound on every travel time."""
    return mintime.minimum_time(distance, ProfileLimits(lim.max_speed, lim.max_accel, lim.max_decel))


def minimum_time(distance: float, limits: ProfileLimits) -> float:
    """Minimum travel time of a rest-to-rest motion over `distance` under `limits` [s].

    Parameters
    ----------
    distance : float [m]
        Distance between the stops, > 0.
    limits : ProfileLimits
        Speed [m/s], acceleration and deceleration [m/s^2], optional jerk [m/s^3] limits.

    Notes
    -----
    The closed form of `profiles.mintime` (exact to rounding; equal to ruckig's to 1e-9, tested):
    the seven-phase motion with a jerk limit, the ramp's D/v + v/(2a) + v/(2d) (or its triangle
    on short trips) without one.
    """
    ocp = build_ocp(distance, limits, "time")
    return _time_optimal(ocp.distance, ocp.limits).travel_time


def _phase_motion(opt: mintime.TimeOptimal) -> MeshSolution:
    """The jerk-limited time-optimal motion as a MeshSolution on its phases (end state exact)."""
    keep = opt.durations > 0
    h, u = opt.durations[keep], opt.jerks[keep]
    x, v, a = kinematics.node_states(u, h)
    x[-1], v[-1], a[-1] = opt.distance, 0.0, 0.0
    return MeshSolution(h, x, v, a, u, "analytic", 0, 0.0, opt.travel_time)


def _mesh(bps: np.ndarray, n: int) -> np.ndarray:
    """Fractions (sum 1) of an n-interval mesh that subdivides the pieces between breakpoints."""
    lengths = np.diff(bps)
    if lengths.size > n:
        raise ProfileError(f"n_intervals: need at least {lengths.size} intervals for this motion, got {n}")
    total = lengths.sum()
    counts = np.maximum(1, np.floor(n * lengths / total).astype(int))
    while counts.sum() > n:
        counts[np.argmin(np.where(counts > 1, lengths / counts, np.inf))] -= 1
    while counts.sum() < n:
        counts[np.argmax(lengths / counts)] += 1
    return np.repeat(lengths / counts, counts) / total


def _time_point(distance: float, limits: ProfileLimits, dt: float) -> tuple[FrontPoint, mintime.TimeOptimal]:
    import time

    t0 = time.perf_counter()
    opt = _time_optimal(distance, limits)
    wall = time.perf_counter() - t0
    meta = {"kind": "optimal", "objective": "time", "status": "analytic", "iterations": 0,
            "solve_time_s": wall, "travel_time_exact_s": opt.travel_time, "limits": limits.as_dict(),
            "distance_m": distance}
    name = f"optimal-time-{opt.travel_time:.3f}s"
    if opt.jerks is None:
        from .analytic import ramp

        p = ramp(distance, limits.max_speed, accel=limits.max_accel, decel=limits.max_decel, dt=dt)
        prof = VelocityProfile(t=p.t, x=p.x, v=p.v, a=p.a, j=p.j, name=name, smoothness=1, meta={**p.meta, **meta})
        return FrontPoint.from_profile(prof, "min-time"), opt
    sol = _phase_motion(opt)
    return FrontPoint.from_motion(_motion(sol, name, meta, dt), "min-time"), opt


def _check_dt(dt: float, objective: str) -> float:
    dt = check_range("dt", dt)
    need = comfort.min_sample_rate("band")
    if objective == "vdv" and 1.0 / dt < need * (1 - 1e-9):
        raise ProfileError(f"dt: the vdv objective reports VDV on the profile's grid, which needs dt <= {1 / need:g} s, "
                           f"got {dt:g} s")
    return dt


def _check_grid(ocp: OCP, dt: float, longest: float | None) -> None:
    """ProfileError, before any solve, if the profiles' grid would be too coarse or too large.

    The closed-form minimum time without a jerk limit (`_ramp_time`) is a lower bound on every
    travel time: below `MIN_MOTION_SAMPLES` steps of dt the motion is not resolved; `longest` [s]
    (the end of the front, or the requested travel time) must fit `MAX_SAMPLES`.
    """
    from .profile import MIN_MOTION_SAMPLES, grid_size

    t_low = _ramp_time(ocp.distance, ocp.limits)
    if t_low / dt < MIN_MOTION_SAMPLES * (1 - 1e-9):
        raise ProfileError(f"distance: {ocp.distance:g} m takes at least {t_low:.3g} s under these limits, fewer than "
                           f"{MIN_MOTION_SAMPLES} samples of dt = {dt:g} s; use a longer distance or dt <= "
                           f"{t_low / MIN_MOTION_SAMPLES:.3g} s")
    grid_size(max(t_low, longest or 0.0), dt)


def _check_intervals(n: int) -> int:
    """n_intervals within its budget, [10, MAX_INTERVALS] (`profiles.ranges`)."""
    return check_budget("n_intervals", n)


def _check_points(points: int) -> int:
    """points within its budget, [1, MAX_POINTS] (`profiles.ranges`)."""
    return check_budget("points", points)


def _check_max_iter(max_iter: int) -> int:
    return check_budget("max_iter", max_iter)


@functools.lru_cache(maxsize=64)
def _mesh_key(bps: bytes, n: int) -> bytes:
    """`_mesh` of the breakpoints (as bytes) as bytes, computed once per front, not per point."""
    return _mesh(np.frombuffer(bps), n).tobytes()


@functools.lru_cache(maxsize=16)
def _mesh_problem(objective: str, fractions: bytes):
    """The convex problem of `objective` on a mesh (fractions as bytes: hashable), built once."""
    from .ocp import ConvexMesh, JerkQP, PeakJerkLP

    mesh = ConvexMesh(np.frombuffer(fractions))
    return PeakJerkLP(mesh) if objective == "peak-jerk" else JerkQP(mesh)


def _comfort_attempt(ocp: OCP, bps: np.ndarray, T: float, n: int, prev: MeshSolution | None, warm: bool,
                     max_iter: int) -> MeshSolution:
    key = _mesh_key(np.asarray(bps, dtype=float).tobytes(), n)
    problem = _mesh_problem(ocp.objective, key)
    same = prev is not None and prev.extra.get("mesh") == key
    if ocp.objective == "peak-jerk":  # a front's first solve starts cold: same input, same output
        sol = problem.solve(ocp, T, max_iter=max_iter, warm=prev.extra.get("lp") if (warm and same) else None)
    else:
        qp_warm = prev.extra.get("qp") if (warm and same) else None
        sol = problem.solve(ocp, T, warm=qp_warm, max_iter=max_iter)
    if ocp.objective == "vdv":  # from the jerk optimum on the same mesh (profiles.ocp notes)
        from .vdv_ocp import vdv_transcription

        w = {"lam_x": prev.extra["lam_x"], "lam_g": prev.extra["lam_g"]} if (warm and same and prev.extra.get("lam_x")
                                                                              is not None) else None
        qp = sol.extra["qp"]
        sol = vdv_transcription(n, max_iter).solve(ocp, sol.h, sol, warm=w)
        sol.extra["qp"] = qp
    sol.extra["mesh"] = key
    return sol


def _finite_jerk_time_optimal(distance: float, limits: ProfileLimits, T: float) -> mintime.TimeOptimal:
    """A jerk-limited time-optimal motion arriving no later than T [s] (limits without a jerk limit).

    Without a jerk limit the ramp's mesh is infeasible just above the minimum time (its corners
    need acceleration jumps, which a mesh interval can only approximate). The time-optimal motion
    under a jerk limit J with T_min(J) <= T, stretched to T, is a finite-jerk motion within all
    limits; its mesh makes the comfort problem feasible. J is chosen so that T_min(J) lies
    halfway between the ramp's time and T, which leaves the stretched motion strictly inside the
    limits (a motion arriving just by T would leave the problem's feasible set a sliver, which an
    active-set solver may declare empty): from T_min(J) ~ T_ramp + (a + d) / (2 J) (cruise at
    vmax, both acceleration limits reached), doubled until it fits.
    """
    from .ranges import JERK

    t_ramp = _ramp_time(distance, limits)
    target = T - 0.5 * (T - t_ramp)
    jerk = (limits.max_accel + limits.max_decel) / max(T - t_ramp, 1e-12 * T)
    for _ in range(_FALLBACK_DOUBLINGS):
        jerk = min(jerk, JERK.high)  # the stand-in limit stays in the range a user may give
        opt = _time_optimal(distance, ProfileLimits(limits.max_speed, limits.max_accel, limits.max_decel, jerk))
        if opt.travel_time <= target:
            return opt
        if jerk >= JERK.high:
            break
        jerk *= 2
    raise InfeasibleProfileError(
        f"infeasible: {T:.4f} s is within {T - t_ramp:.3g} s of the minimum travel time {t_ramp:.4f} s, which only "
        f"infinite jerk attains; a finite-jerk profile (|j| <= {jerk:g} m/s^3) needs at least "
        f"{opt.travel_time * (1 + 1e-6):.4f} s (or ask for the minimum itself)")


def _comfort_solve(ocp: OCP, opt: mintime.TimeOptimal, T: float, n: int, prev: MeshSolution | None,
                   warm: bool, max_iter: int = DEFAULT_MAX_ITER) -> MeshSolution:
    """One comfort solve at travel time T [s] on the stretched time-optimal mesh (verified)."""
    try:
        sol = _comfort_attempt(ocp, opt.breakpoints(_PHASE_REL), T, n, prev, warm, max_iter)
    except OptimisationError as exc:
        if ocp.limits.max_jerk is not None or exc.status != INFEASIBLE:
            raise
        fallback = _finite_jerk_time_optimal(ocp.distance, ocp.limits, T)
        sol = _comfort_attempt(ocp, fallback.breakpoints(_PHASE_REL), T, n, None, False, max_iter)
    if not sol.success:  # IPOPT (the vdv fallback) reports its failures by status
        raise OptimisationError(f"optimise: IPOPT failed at travel time {T:.4f} s: {sol.status}", sol.status)
    return sol


def _comfort_motion(ocp: OCP, sol: MeshSolution, n: int, dt: float, extra_meta: dict | None = None) -> JerkMotion:
    T = sol.travel_time
    meta = {"kind": "optimal", "objective": ocp.objective, "status": sol.status, "iterations": sol.iterations,
            "solve_time_s": sol.solve_time_s, "travel_time_exact_s": T, "objective_value": sol.objective_value,
            "n_intervals": n, "limits": ocp.limits.as_dict(), "distance_m": ocp.distance, **(extra_meta or {})}
    return _motion(sol, f"optimal-{ocp.objective}-{T:.3f}s", meta, dt)


def _comfort_profile(ocp: OCP, sol: MeshSolution, n: int, dt: float, extra_meta: dict | None = None) -> VelocityProfile:
    return _comfort_motion(ocp, sol, n, dt, extra_meta).profile()


def solve_profile(distance: float, limits: ProfileLimits, objective: str = "jerk", travel_time: float | None = None,
                  *, n_intervals: int = DEFAULT_INTERVALS, dt: float = DEFAULT_DT,
                  max_iter: int = DEFAULT_MAX_ITER) -> VelocityProfile:
    """One optimal rest-to-rest profile.

    Parameters
    ----------
    distance : float [m]
        Distance between the stops, > 0.
    limits : ProfileLimits
        Speed [m/s], acceleration and deceleration [m/s^2], optional jerk [m/s^3] limits.
    objective : {"jerk", "peak-jerk", "vdv", "time"}
        What to minimise at the given travel time (``"time"``: the minimum-time profile).
    travel_time : float [s], optional
        Travel time of the profile; ``None`` for the minimum travel time (where the time-optimal
        motion is the only feasible one, whatever the objective). With ``"time"`` it is only
        checked for feasibility: the profile arrives at the minimum time.
    n_intervals : int
        Intervals of the comfort problem's mesh, in [10, 5000] (budget: `profiles.ranges.MAX_INTERVALS`).
    dt : float [s]
        Step of the returned profile's grid, in (0, 10].
    max_iter : int
        Iteration cap of the comfort solve (DAQP, HiGHS simplex or IPOPT iterations; the VDV's
        interior point stops at `profiles.vdv_ocp.IPM_MAX_ITER` and hands over to IPOPT), in [1, 100000].

    Returns
    -------
    VelocityProfile
        On a uniform grid, computed exactly from the piecewise-constant jerk (smoothness 2; the
        jerk-unlimited minimum-time ramp has smoothness 1). ``meta`` carries ``status``
        ("Solve_Succeeded" once verified, "analytic" for the closed-form minimum-time motion),
        ``iterations``, ``solve_time_s`` [s], ``travel_time_exact_s`` [s] and the limits.

    Raises
    ------
    InfeasibleProfileError
        If `travel_time` is below the minimum travel time (the message gives it), or, without a
        jerk limit, so close above it that only infinite jerk attains it (the message gives the
        least travel time a finite-jerk profile needs).
    ProfileError
        For any input out of its range (`profiles.ranges`), checked before any solve, and when the
        profile's grid at dt would hold fewer than 100 samples of the motion or more than
        `profiles.profile.MAX_SAMPLES`.
    OptimisationError
        If the solver fails or its answer fails verification (``.status`` holds the status, the
        message the travel time; `profiles.qp`).
    """
    ocp = build_ocp(distance, limits, objective)
    dt = _check_dt(dt, objective)
    n_intervals = _check_intervals(n_intervals)
    max_iter = _check_max_iter(max_iter)
    T = None if travel_time is None else check_range("travel_time", travel_time)
    _check_grid(ocp, dt, T)
    opt = _time_optimal(ocp.distance, ocp.limits)
    if T is not None:
        if T < opt.travel_time * (1 - 1e-9):
            digits = 4 if f"{opt.travel_time:.4f}" != f"{T:.4f}" else 8
            raise InfeasibleProfileError(
                f"infeasible: the minimum travel time under these limits is {opt.travel_time:.{digits}f} s "
                f"(asked for {T:.{digits}f} s)")
    if objective == "time" or travel_time is None or T <= opt.travel_time * (1 + 1e-7):
        return _time_point(ocp.distance, ocp.limits, dt)[0].profile
    sol = _comfort_solve(ocp, opt, T, n_intervals, None, warm=False, max_iter=max_iter)
    return _comfort_profile(ocp, sol, n_intervals, dt)


def optimise(distance: float, limits: ProfileLimits, objective: str = "jerk", points: int = FRONT_POINTS, *,
             slack: float = DEFAULT_SLACK, n_intervals: int = DEFAULT_INTERVALS, warm_start: bool = True,
             dt: float = DEFAULT_DT, max_iter: int = DEFAULT_MAX_ITER) -> Front:
    """The Pareto front of travel time against a comfort objective (epsilon-constraint method).

    Parameters
    ----------
    distance : float [m]
        Distance between the stops, > 0.
    limits : ProfileLimits
        Speed [m/s], acceleration and deceleration [m/s^2], optional jerk [m/s^3] limits.
    objective : {"jerk", "peak-jerk", "vdv", "time"}
        Comfort objective: integral of j^2 dt, peak |j|, or VDV (optimised through a surrogate,
        reported exactly); ``"time"`` gives a front of one point, the minimum-time profile.
    points : int
        Number of travel times T_k, evenly spread from the minimum time to ``slack`` x it, in
        [1, 500] (budget: `profiles.ranges.MAX_POINTS`, each point is one solve).
    slack : float
        Upper end of the front as a multiple of the minimum travel time, in (1, 100].
    n_intervals : int
        Intervals of the comfort transcription, in [10, 5000] (budget: `profiles.ranges.MAX_INTERVALS`).
    warm_start : bool
        Start each solve from the previous one (default: DAQP's working set and factorisation,
        IPOPT's multipliers when it is the VDV's fallback;
        HiGHS always keeps its basis); ``False`` solves each point cold.
    dt : float [s]
        Step of the returned profiles' grid.
    max_iter : int
        Iteration cap of each comfort solve.

    Returns
    -------
    Front
        The non-dominated points in increasing travel time.

    Raises
    ------
    OptimisationError
        If a solve fails or fails verification on any point (no partial front is returned).
    """
    ocp = build_ocp(distance, limits, objective)
    points = _check_points(points)
    n_intervals = _check_intervals(n_intervals)
    dt = _check_dt(dt, objective)
    slack = check_range("slack", slack)
    max_iter = _check_max_iter(max_iter)
    if not isinstance(warm_start, bool):
        raise ProfileError(f"warm_start: must be True or False, got {warm_start!r}")
    # the front ends at slack x the minimum time, which is within ~(a + d)/(2 J) of the ramp's time
    t_low = _ramp_time(ocp.distance, ocp.limits)
    jl = ocp.limits.max_jerk
    _check_grid(ocp, dt, slack * (t_low + (0.0 if jl is None else (ocp.limits.max_accel + ocp.limits.max_decel) / jl)))
    opt = _time_optimal(ocp.distance, ocp.limits)
    T0 = opt.travel_time
    meta = {"slack": slack, "n_intervals": n_intervals, "warm_start": warm_start}
    jerk_limited = ocp.limits.max_jerk is not None
    # the minimum-time point is on the front only with a jerk limit (or alone, for "time")
    first = _time_point(ocp.distance, ocp.limits, dt)[0] if (objective == "time" or jerk_limited) else None
    if objective == "time":
        return Front((first,), objective, ocp.distance, ocp.limits, T0, 0, meta)
    if jerk_limited:
        times = np.linspace(T0, slack * T0, points) if points > 1 else np.array([T0])
    else:
        times = T0 + (slack - 1) * T0 * np.arange(1, points + 1) / points
    head: list[FrontPoint] = []
    motions: list[JerkMotion] = []
    prev: MeshSolution | None = None
    for k, T in enumerate(times):
        if jerk_limited and k == 0:
            head.append(first.relabelled("opt-01"))
            continue
        sol = _comfort_solve(ocp, opt, float(T), n_intervals, prev, warm_start, max_iter)
        motions.append(_comfort_motion(ocp, sol, n_intervals, dt))
        prev = sol
    # the measures after the solves, all points through the same buffers (`FrontPoint.from_motions`)
    labels = [f"opt-{k + 1:02d}" for k in range(len(head), len(head) + len(motions))]
    solved = head + FrontPoint.from_motions(motions, labels)
    keep, best = [], math.inf
    for p in solved:  # increasing time: a point is dominated iff an earlier one is no worse
        m = getattr(p, OBJECTIVE_MEASURE[objective])
        if m < best:
            keep.append(p)
            best = m
    return Front(tuple(keep), objective, ocp.distance, ocp.limits, T0, len(solved) - len(keep), meta)


__all__ = ["optimise", "solve_profile", "minimum_time", "ProfileLimits", "OptimisationError", "OBJECTIVES",
           "COMFORT_OBJECTIVES", "ACCEPTED_STATUSES", "DEFAULT_INTERVALS", "DEFAULT_SLACK"]
