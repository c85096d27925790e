"""Travel-time / comfort Pareto fronts: their points, and where the paper's profiles stand on them.

A `Front` (built by `profiles.optimal.optimise`) holds optimal rest-to-rest profiles in increasing
travel time, each a `FrontPoint`: the profile on its grid and its headline measures, keyed with
their units (`MEASURES`). This module needs no solver: it reads profiles, so fronts can be
inspected, compared and plotted without CasADi. An optimal point is built from its motion
(`FrontPoint.from_motion`, a `JerkMotion`): its measures are computed at once, its 1 ms profile
is sampled on first access (issue 13: post-processing within ~2 ms a point).

Measures (the same keys in Python, JSON and CSV)
------------------------------------------------
``travel_time_s`` [s]
    When the motion arrives, `VelocityProfile.travel_time` (`profiles.rest`: the first sample at
    rest for good), the same number every other table gives for the same profile; a planned
    stop arrives at the first grid sample at or after its exact end, which the solver's report
    keeps as ``meta["travel_time_exact_s"]``.
``peak_accel_mps2``, ``peak_decel_mps2`` [m/s^2]
    Largest acceleration and largest deceleration (positive), as `VelocityProfile.peak_accel`
    and `peak_decel`; ``inf`` when the speed jumps.
``peak_jerk_mps3`` [m/s^3]
    Largest |jerk|; ``inf`` when the acceleration jumps.
``jerk_sq_integral_m2ps5`` [m^2/s^5]
    Integral of j^2 dt; ``inf`` when the acceleration jumps.
``vdv_mps175`` [m/s^1.75]
    Vibration dose value of the acceleration with the 1-32 Hz band limiting
    (`profiles.comfort.vdv`, eq. (4) of the paper); NaN when the grid is too coarse for the filter.

Where a reference stands (`standing`)
-------------------------------------
A reference profile (`references`: the paper's step, ramp and smooth profiles at their defaults)
is dominated by a front point that arrives no later and has a strictly lower measure of the
front's objective; the best such point (lowest measure) is named. A reference faster than the
front's minimum time cannot be dominated: it breaks a limit of the front (named when it is the
acceleration, deceleration or jerk limit).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .limits import ProfileLimits
from .profile import VelocityProfile

#: The measures of a point: (key, heading with unit), in table order.
MEASURES = (("travel_time_s", "travel time [s]"), ("peak_accel_mps2", "peak accel [m/s^2]"),
            ("peak_decel_mps2", "peak decel [m/s^2]"), ("peak_jerk_mps3", "peak jerk [m/s^3]"),
            ("jerk_sq_integral_m2ps5", "integral j^2 [m^2/s^5]"), ("vdv_mps175", "VDV [m/s^1.75]"))
#: Which measure each objective is judged by (a `FrontPoint` attribute).
OBJECTIVE_MEASURE = {"time": "travel_time_s", "jerk": "jerk_sq_integral_m2ps5", "peak-jerk": "peak_jerk_mps3",
                     "vdv": "vdv_mps175"}
#: Heading (with unit) of each objective's measure.
OBJECTIVE_LABEL = {obj: dict(MEASURES)[key] for obj, key in OBJECTIVE_MEASURE.items()}


@dataclass(frozen=True, eq=False)
class JerkMotion:
    """A piecewise-constant-jerk motion and the grid it is sampled on: the recipe of a lazy profile.

    ``h`` [s] (N) interval lengths, ``u`` [m/s^3] (N) their jerks, ``x`` [m], ``v`` [m/s], ``a``
    [m/s^2] (N + 1) node states (a solver's, end state exact); ``dt`` [s] the step of the
    profile's grid; ``name`` and ``meta`` those of the profile.
    """

    h: np.ndarray
    u: np.ndarray
    x: np.ndarray
    v: np.ndarray
    a: np.ndarray
    dt: float
    name: str = ""
    meta: dict = field(default_factory=dict)

    def profile(self) -> VelocityProfile:
        """The motion sampled exactly on its uniform grid (`profiles.kinematics.sample_uniform`), smoothness 2."""
        from . import kinematics

        t, x, v, a, j = kinematics.sample_uniform(self.h, self.u, self.dt, self.x, self.v, self.a)
        return VelocityProfile(t=t, x=x, v=v, a=a, j=j, name=self.name, smoothness=2, meta=self.meta)


#: Samples at the end of the grid searched first for the arrival (`_arrival`); the whole grid
#: only when all of them are at rest.
_TAIL = 256


def _arrival(m: JerkMotion, n: int, acc: np.ndarray) -> float:
    """`VelocityProfile.travel_time` of ``m.profile()`` [s] (NaN for None), from the grid's tail.

    ``n`` samples t_i = i dt (`profiles.kinematics.accel_grid`), ``acc`` their acceleration.
    `profiles.rest.last_moving` flags each sample from its own speed and acceleration and the next
    sample's: the last flagged sample found among the last `_TAIL` is the last of the grid, so the
    speed is only sampled there (`profiles.kinematics.sample`, the same values as the profile's).
    """
    from . import kinematics
    from .rest import last_moving

    step = m.dt
    dt = float((n - 1) * step) / (n - 1)  # as `profiles.rest.arrival_time` computes it from the times
    lo = max(0, n - _TAIL)
    while True:
        t = np.arange(lo, n) * step  # the grid's times from lo on, the same products as np.arange(n) * dt
        v = kinematics.sample(t, m.h, m.u, m.x, m.v, m.a)[1]
        last = last_moving(v, acc[lo:], dt)
        if last >= 0 or lo == 0:
            break
        lo = 0
    last = lo + last if last >= 0 else -1
    if last == n - 1:
        return math.nan
    return 0.0 if last < 0 else round(float((last + 1) * step), 9)


def _vdv(acc: np.ndarray, dt: float, out: np.ndarray | None = None) -> float:
    """`profiles.comfort.vdv` [m/s^1.75] of a uniform trace of step dt [s]; NaN when dt is NaN
    (not uniform) or too coarse for the band-limiting filter.

    With ``out`` (a buffer for the filtered trace, as long) the trace is trusted (a solver's
    verified, finite motion): `profiles.comfort.filter_trusted` and `profiles.comfort.dose`,
    the two steps of `profiles.comfort.vdv` without its checks, the same numbers.
    """
    from . import comfort  # scipy.signal: loaded when a point is measured, not with the CLI's parser

    fine = not math.isnan(dt) and 1.0 / dt >= comfort.min_sample_rate("band") * (1 - 1e-9)
    if not fine:
        return math.nan
    if out is None:
        return comfort.vdv(acc, dt)
    return comfort.dose(comfort.filter_trusted(acc, dt, "band", out=out), dt)


class Scratch:
    """Two float64 buffers (the grid's acceleration and its filtered trace), grown on demand.

    A front's points reuse them: fresh arrays of a 1 ms grid (~70 000 samples, 0.5 MB) cost their
    first-touch page faults on every point, about a third of a point's measures (measured).
    """

    def __init__(self, n: int = 0) -> None:
        self._acc, self._out = np.empty(n), np.empty(n)

    def buffers(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """(acceleration, filtered) buffers of at least n samples."""
        if self._acc.size < n:
            self._acc, self._out = np.empty(n), np.empty(n)
        return self._acc, self._out


class _LazyProfile:
    """The `FrontPoint.profile` field: given a `VelocityProfile`, or a `JerkMotion` sampled on first access.

    A data descriptor, so the frozen dataclass's ``__init__`` stores through it (``dataclasses``
    supports descriptor-typed fields); raising AttributeError on class access gives no default.
    """

    def __get__(self, obj: Any, objtype: Any = None) -> VelocityProfile:
        if obj is None:
            raise AttributeError("profile")
        p = obj.__dict__["_profile"]
        if isinstance(p, JerkMotion):  # built once, then kept (the same object on every access)
            p = p.profile()
            obj.__dict__["_profile"] = p
        return p

    def __set__(self, obj: Any, value: Any) -> None:
        if not isinstance(value, (VelocityProfile, JerkMotion)):
            raise TypeError(f"FrontPoint.profile: must be a VelocityProfile or JerkMotion, got {type(value).__name__}")
        obj.__dict__["_profile"] = value


@dataclass(frozen=True, eq=False)
class FrontPoint:
    """One profile of a front (or a reference profile) and its measures (module notes).

    Attributes
    ----------
    profile : VelocityProfile
        The motion on its grid (1 ms by default). Given as a `JerkMotion` (`from_motion`), it is
        sampled on first access (the same arrays as sampling it at once; the measures do not need
        it), so a front costs its solves, not 60 000 samples a point nobody reads.
    travel_time_s, peak_accel_mps2, peak_decel_mps2, peak_jerk_mps3, jerk_sq_integral_m2ps5, vdv_mps175
        The measures of the module notes, with the units their names carry.
    status : str
        The solver's status ("Solve_Succeeded" when verified, "analytic" for closed-form motions).
    iterations : int
        Solver iterations (DAQP, HiGHS simplex, the VDV's interior point or IPOPT).
    solve_time_s : float [s]
        Wall time of the solve(s) behind this point.
    label : str
        Name in tables and files (``opt-01`` ..., ``min-time``, ``step`` ...).
    """

    profile: VelocityProfile = _LazyProfile()  # type: ignore[assignment]
    travel_time_s: float
    peak_accel_mps2: float
    peak_decel_mps2: float
    peak_jerk_mps3: float
    jerk_sq_integral_m2ps5: float
    vdv_mps175: float
    status: str
    iterations: int
    solve_time_s: float
    label: str = ""

    @property
    def motion(self) -> JerkMotion | None:
        """The piecewise-constant-jerk motion the point was built from (`from_motion`), else None."""
        return self.__dict__.get("_motion")

    @property
    def meta(self) -> dict:
        """The profile's ``meta`` (the solver's report), without sampling a lazy profile."""
        m = self.motion
        return m.meta if m is not None else self.profile.meta

    def relabelled(self, label: str) -> "FrontPoint":
        """The same point under another label (a lazy profile stays lazy: `dataclasses.replace` would sample it)."""
        new = object.__new__(FrontPoint)
        new.__dict__.update(self.__dict__)
        new.__dict__["label"] = label
        return new

    @classmethod
    def from_profile(cls, profile: VelocityProfile, label: str = "") -> "FrontPoint":
        """The point of a profile; travel time and solver report read from its ``meta`` when there."""
        m = profile.meta
        T = profile.travel_time
        dt = profile.duration / (profile.n_samples - 1) if profile.is_uniform else math.nan
        return cls(profile=profile, travel_time_s=math.nan if T is None else float(T),
                   peak_accel_mps2=profile.peak_accel, peak_decel_mps2=profile.peak_decel,
                   peak_jerk_mps3=profile.peak_jerk, jerk_sq_integral_m2ps5=profile.jerk_sq_integral,
                   vdv_mps175=_vdv(profile.a, dt), status=str(m.get("status", "analytic" if "kind" in m else "")),
                   iterations=int(m.get("iterations", 0)), solve_time_s=float(m.get("solve_time_s", 0.0)),
                   label=label)

    @classmethod
    def from_motion(cls, motion: JerkMotion, label: str = "", scratch: "Scratch | None" = None) -> "FrontPoint":
        """The point of a piecewise-constant-jerk motion, its measures exact, its profile lazy (module notes).

        Parameters
        ----------
        motion : JerkMotion
            The mesh, jerks and node states, and the grid the profile is to be sampled on.
        label : str
        scratch : Scratch, optional
            Buffers for the grid's acceleration and its filtered trace, shared by the points of a
            front (`from_motions`); by default fresh arrays.

        Notes
        -----
        The acceleration is linear on each interval, so its extremes are at nodes: peak
        acceleration max a_k, peak deceleration max -a_k; peak jerk max |j_k| over intervals of
        positive length; integral of j^2 dt = sum j_k^2 h_k. The sampled profile can only miss
        an extreme between samples (by at most peak jerk x dt); these are the exact values.
        The travel time and VDV are those of `from_profile` on the sampled profile, bit for bit,
        from the grid's acceleration alone (`profiles.kinematics.accel_grid`: one compiled pass,
        then the 1 kHz filter) and its speed over the last samples (`_arrival`).
        """
        from . import kinematics

        h, j, a_nodes = (np.asarray(q, dtype=float) for q in (motion.h, motion.u, motion.a))
        if scratch is None:
            scratch = Scratch()
        from .profile import grid_size

        acc_buf, out_buf = scratch.buffers(grid_size(float(np.sum(h)), motion.dt))  # the grid's n, as `grid_runs` counts it
        n, acc = kinematics.accel_grid(h, j, motion.dt, a_nodes, out=acc_buf)
        # `from_profile`'s step (the grid is uniform: its last time over n - 1)
        dt = float((n - 1) * motion.dt) / (n - 1)
        live = h > 0
        m = motion.meta
        point = cls(profile=motion, travel_time_s=_arrival(motion, n, acc),
                    peak_accel_mps2=max(float(a_nodes.max()), 0.0), peak_decel_mps2=max(float(-a_nodes.min()), 0.0),
                    peak_jerk_mps3=float(np.abs(j[live]).max(initial=0.0)),
                    jerk_sq_integral_m2ps5=float(np.sum(j * j * h)), vdv_mps175=_vdv(acc, dt, out_buf[:n]),
                    status=str(m.get("status", "analytic" if "kind" in m else "")),
                    iterations=int(m.get("iterations", 0)), solve_time_s=float(m.get("solve_time_s", 0.0)),
                    label=label)
        point.__dict__["_motion"] = motion
        return point

    @classmethod
    def from_motions(cls, motions: "list[JerkMotion]", labels: "list[str]") -> "list[FrontPoint]":
        """`from_motion` of each motion with its label, the buffers shared (the same numbers)."""
        from .profile import grid_size

        scratch = Scratch(max((grid_size(float(np.sum(m.h)), m.dt) for m in motions), default=0))
        return [cls.from_motion(m, label, scratch) for m, label in zip(motions, labels)]

    def measures(self) -> dict[str, float]:
        """The measures keyed as in `MEASURES` (``inf`` for unbounded ones, NaN for VDV not computed)."""
        return {key: getattr(self, key) for key, _ in MEASURES}

    def to_dict(self, timing: bool = True) -> dict[str, Any]:
        """Label, measures and solver report (no arrays); ``solve_time_s`` only with `timing`.

        Values are Python numbers, ``inf``/NaN included: write JSON with `profiles.output.to_json`.
        """
        d = {"label": self.label, **self.measures(), "status": self.status, "iterations": self.iterations}
        if timing:
            d["solve_time_s"] = self.solve_time_s
        return d


@dataclass(frozen=True, eq=False)
class Front:
    """A travel-time / comfort Pareto front, points in increasing travel time.

    Attributes
    ----------
    points : tuple of FrontPoint
        The non-dominated optimal profiles.
    objective : str
        The comfort objective minimised (or ``"time"``: one point).
    distance_m : float [m]
    limits : ProfileLimits
    minimum_time_s : float [s]
        Minimum feasible travel time under the limits.
    dominated : int
        Number of solved points dropped as dominated.
    meta : dict
        How the front was computed (``slack``, ``n_intervals``, ``warm_start`` ...).
    """

    points: tuple[FrontPoint, ...]
    objective: str
    distance_m: float
    limits: ProfileLimits
    minimum_time_s: float
    dominated: int = 0
    meta: dict = field(default_factory=dict)

    @property
    def profiles(self) -> tuple[VelocityProfile, ...]:
        """The optimal profiles, in increasing travel time."""
        return tuple(p.profile for p in self.points)

    def measure(self) -> np.ndarray:
        """The objective's measure of each point (see `OBJECTIVE_MEASURE`)."""
        return np.array([getattr(p, OBJECTIVE_MEASURE[self.objective]) for p in self.points])

    def to_dict(self, timing: bool = True) -> dict[str, Any]:
        """Summary keyed with units (no profile arrays); write JSON with `profiles.output.to_json`."""
        return {"objective": self.objective, "distance_m": self.distance_m, "limits": self.limits.as_dict(),
                "minimum_time_s": self.minimum_time_s, "dominated_dropped": self.dominated, **self.meta,
                "front": [p.to_dict(timing) for p in self.points]}


def references(distance: float, vmax: float, dt: float | None = None) -> tuple[FrontPoint, ...]:
    """The paper's step, ramp and smooth profiles at their defaults (`profiles.analytic`) as points.

    On a grid of step dt [s]; by default 1 ms, or finer for a trip so short that the step profile
    (the fastest, D / vmax) would span fewer than `profiles.profile.MIN_MOTION_SAMPLES` samples.
    """
    from . import analytic
    from .profile import MIN_MOTION_SAMPLES
    from .ranges import check

    distance, vmax = check("distance", distance), check("vmax", vmax)
    if dt is None:
        dt = min(analytic.DEFAULT_DT, distance / vmax / MIN_MOTION_SAMPLES)
    return tuple(FrontPoint.from_profile(make(distance, vmax, dt=dt), name)
                 for name, make in (("step", analytic.step), ("ramp", analytic.ramp), ("smooth", analytic.cubic)))


def _broken_limits(ref: FrontPoint, limits: ProfileLimits) -> list[str]:
    tol = 1 + 1e-6
    over = []
    if ref.peak_accel_mps2 > limits.max_accel * tol:
        over.append("acceleration")
    if ref.peak_decel_mps2 > limits.max_decel * tol:
        over.append("deceleration")
    if limits.max_jerk is not None and ref.peak_jerk_mps3 > limits.max_jerk * tol:
        over.append("jerk")
    return over


def standing(ref: FrontPoint, front: Front) -> tuple[str, str | None]:
    """Where a reference point stands against the front (module notes).

    Returns a sentence (e.g. "dominated by opt-07: 0.512 s sooner, 23.4 % less integral j^2")
    and the label of the dominating point, or None when no point dominates it.
    """
    key = OBJECTIVE_MEASURE[front.objective]
    what = OBJECTIVE_LABEL[front.objective].split(" [")[0]
    T, m = ref.travel_time_s, getattr(ref, key)
    over = _broken_limits(ref, front.limits)
    names = " and ".join(over) if len(over) < 3 else f"{', '.join(over[:-1])} and {over[-1]}"
    outside = f" (exceeds the {names} limit{'s' if len(over) > 1 else ''})" if over else ""
    if T < front.minimum_time_s * (1 - 1e-9):
        return f"faster than the minimum time {front.minimum_time_s:.3f} s under the limits{outside}", None
    if front.objective == "time":
        return f"{T - front.minimum_time_s:.3f} s slower than the minimum time{outside}", None
    earlier = [p for p in front.points if p.travel_time_s <= T * (1 + 1e-9)]
    best = min(earlier, key=lambda p: getattr(p, key), default=None)
    if best is not None and getattr(best, key) < m:
        gain = f"finite {what} instead of inf" if math.isinf(m) else f"{100 * (1 - getattr(best, key) / m):.1f} % less {what}"
        sooner = "same travel time" if T - best.travel_time_s < 5e-4 else f"{T - best.travel_time_s:.3f} s sooner"
        return f"dominated by {best.label}: {sooner}, {gain}{outside}", best.label
    return f"not dominated by the front{outside}", None


__all__ = ["Front", "FrontPoint", "JerkMotion", "MEASURES", "OBJECTIVE_MEASURE", "OBJECTIVE_LABEL", "references", "standing"]
