"""Convoy simulation: the sampled-data model of `platoon.zoh`, one vehicle at a time.

How the convoy is simulated
---------------------------
The convoy is a one-way cascade: vehicle i sees only vehicle i - 1. So each vehicle is simulated
over the whole horizon before the next, driven by its predecessor's samples, by one call of the
recursion of `platoon.recursion` (compiled by numba; a few nanoseconds per sample). The model and
its discretisation (exact ZOH of the lag, the delay an exact shift of m = phi / dt samples, the
feedforward filter) are described in `platoon.zoh`; the result is exactly the discrete system that
``tests/platoon/test_crosscheck.py`` simulates with `scipy.signal.dlsim` and python-control.

While vehicle i + 1 is stepped, vehicle i's absolute position, its gap to its predecessor and the
numbers of its summary are computed on a worker thread (`platoon.threads`), in one compiled pass
over its samples (`platoon.response.finish_pass`, the pass behind `vehicle_summary` too; one
pass instead of a NumPy pass per quantity, which cost as much as the recursion itself): the
compiled code releases the GIL, and scratch arrays alternate between even and odd vehicles,
vehicle i waiting for the finish of vehicle i - 2 before reusing them, so the threads never
share an array that either writes. Results are bit for bit those of one thread.
``on_vehicle`` runs there too, as each vehicle finishes, on its samples while they are still in
cache: a sweep measures every vehicle that way without storing any trajectory. Stepping two
vehicles in lockstep in one loop (vehicle i at sample k needs only vehicle i - 1's state at k)
or fusing the finish pass into the recursion's loop was measured and gains nothing: each loop is
bound by its floating-point operations, not by the latency of its dependency chain.

Why not one `lfilter` over the closed-loop transfer function U = D / (D + z^-m S) R (D the
plant's denominator (1 - 1/z)^2 (1 - p/z)): its coefficients sum to O(kP dt^3) while their
magnitudes are O(1), and the direct-form recursion amplifies rounding by that ratio
(sum |a_j| / |sum a_j| = 1e9 at 1 ms with the original gains, 2.5e10 with the new ones): command
errors of 3e-3 m/s^2 on US06 at 1 ms, against 1e-12 for the state-space recursion.

Actuator limits (saturation)
----------------------------
A vehicle with ``max_accel`` / ``max_decel`` clips its desired acceleration u_i as it is formed,
sample by sample, before it enters the delay line.

The lead and the horizon
------------------------
Vehicles start where the lead's first sample puts them in equilibrium: at rest at standstill
spacing, x_1(0) = x_d(0) - (L_0 + r_1), L_0 = L_1 for the virtual lead, behind a lead at rest;
at the lead's speed v0 and the spacing r + h v0 (+ L), with acceleration, feedforward filter and
delay line at the lead's initial acceleration, behind a lead already in motion. The default duration is the profile's plus a settling tail of
``20 s + 4 s x N``, long enough for the paper's string-stable settings (h = 0.6 s, both gain sets)
to bring the last vehicle to rest, so that ``arrival_time_s`` is set for every vehicle; a
string-unstable convoy (h = 0.3 s, Fig. 5) may still ring at the end, and its last vehicles then
have no arrival time (null), which says so. After the profile's
last sample the lead holds its final speed (at rest for the stop-to-stop profiles).

Far down a long convoy the front of the wave is so small that it underflows into subnormal
numbers, on which floating point runs about 100 times slower: each vehicle's input is set to zero
before its first sample above 1e-200 m/s^2 (`TINY`).
"""

from __future__ import annotations

import math
import threading
import weakref
from concurrent.futures import Future, wait
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from profiles import VelocityProfile
from profiles.profile import MAX_SAMPLES

from .model import Platoon, PlatoonError
from .recursion import stepper
from .response import ConvoyResponse, finish_pass, summary_of_stats
from .threads import Inline, completed, finisher, thread_scratch
from .zoh import Zoh, cruise_coefficients, delay_samples, feedback_coefficients, input_coefficients

#: Settling tail of the default duration: TAIL_BASE + TAIL_PER_VEHICLE * N [s].
TAIL_BASE = 20.0
TAIL_PER_VEHICLE = 4.0
#: A vehicle's input is zero before its first sample at least this large [m/s^2] (module notes).
TINY = 1e-200
#: A vehicle whose |acceleration| exceeds this [m/s^2] has diverged: no road vehicle reaches it,
#: and it is far above anything a stable convoy of the paper's gains produces (44 m/s^2 at most).
DIVERGENCE_ACCEL = 100.0
#: Budgets checked before anything is allocated: the stored trajectories (x, v, a, u of every
#: vehicle at every sample, float64) [bytes], and the work (vehicles x samples; at ~10-40 ns
#: per vehicle-step, a few minutes).
MAX_TRAJECTORY_BYTES = 2 * 10**9
MAX_VEHICLE_STEPS = 10**10


def default_duration(profile: VelocityProfile, platoon: Platoon) -> float:
    """Profile duration plus the settling tail TAIL_BASE + TAIL_PER_VEHICLE * N [s] (module notes);
    no tail for a profile that does not end at rest (a drive-cycle window)."""
    if profile.travel_time is None:
        return profile.duration
    return profile.duration + TAIL_BASE + TAIL_PER_VEHICLE * platoon.n


#: Recent `lead_on_grid` results by (id(profile), dt, duration), each with a weak reference that
#: proves the profile is still the same object (profiles are frozen, so a result stays valid):
#: sweeps simulate one profile many times.
_LEAD_CACHE: dict[tuple[int, float, float], tuple[Any, VelocityProfile]] = {}
_LEAD_CACHE_SIZE = 8
_LEAD_CACHE_LOCK = threading.Lock()  # eviction and insertion together: threads may simulate at once


def lead_on_grid(profile: VelocityProfile, dt: float, duration: float) -> VelocityProfile:
    """The desired profile on the grid k dt, 0 <= k dt <= duration, holding its final speed after its end."""
    key = (id(profile), float(dt), float(duration))
    hit = _LEAD_CACHE.get(key)
    if hit is not None and hit[0]() is profile:
        return hit[1]
    lead = _lead_on_grid(profile, dt, duration)
    try:
        ref = weakref.ref(profile)
    except TypeError:  # not weakly referenceable: not cached
        return lead
    with _LEAD_CACHE_LOCK:
        while key not in _LEAD_CACHE and len(_LEAD_CACHE) >= _LEAD_CACHE_SIZE:
            _LEAD_CACHE.pop(next(iter(_LEAD_CACHE)))
        _LEAD_CACHE[key] = (ref, lead)
    return lead


def _lead_on_grid(profile: VelocityProfile, dt: float, duration: float) -> VelocityProfile:
    if not (profile.is_uniform and abs(profile.duration / (profile.n_samples - 1) - dt) <= 1e-12 * dt):
        profile = profile.resample(dt)
    n = int(round(duration / dt)) + 1
    t = np.arange(n) * dt
    if n == profile.n_samples and np.array_equal(t, profile.t):
        return profile  # already on the grid (frozen, so shared as it is)
    k = min(n, profile.n_samples)
    x, v, a, j = (np.empty(n) for _ in range(4))
    x[:k], v[:k], a[:k], j[:k] = profile.x[:k], profile.v[:k], profile.a[:k], profile.j[:k]
    if n > k:
        v[k:] = profile.v[-1]
        x[k:] = profile.x[-1] + profile.v[-1] * (t[k:] - profile.t[-1])
        a[k:] = 0.0
        j[k:] = 0.0
    return VelocityProfile(t=t, x=x, v=v, a=a, j=j, name=profile.name, smoothness=profile.smoothness,
                           meta=profile.meta)


def _contiguous(arr: np.ndarray) -> np.ndarray:
    """arr as the compiled recursion reads it: float64, C-contiguous (copied if not)."""
    if arr.dtype == np.float64 and arr.flags.c_contiguous:
        return arr
    return np.array(arr, dtype=np.float64, order="C")


@dataclass(frozen=True)
class _Prev:
    """What a vehicle needs of its predecessor: absolute position x [m] (for the gap),
    displacement from its start xi [m], speed [m/s], acceleration [m/s^2], start x0 [m], length [m]."""

    x: np.ndarray
    xi: np.ndarray
    v: np.ndarray
    a: np.ndarray
    x0: float
    length: float


@dataclass(frozen=True)
class _FinishJob:
    """One vehicle's absolute position, gap and summary (`_finish`), from its displacement xi and
    outs already holding v, a and u; a_next is a one sample past the horizon."""

    index: int
    t: np.ndarray
    dt: float
    x0: float
    prev_x: np.ndarray | None  # the predecessor's absolute position; None for a cruise lead
    prev_length: float
    outs: tuple  # (x, v, a, u): x [m] to fill, v, a, u written by the recursion
    xi: np.ndarray
    a_next: float
    valid: int  # samples simulated: all, or those before the vehicle diverged
    on_vehicle: "Callable[[VehicleSamples], Any] | None" = None
    lead: VelocityProfile | None = None


@dataclass(frozen=True)
class VehicleSamples:
    """What `simulate`'s ``on_vehicle`` sees of one finished vehicle (valid only during the call:
    without stored trajectories the arrays are scratch memory that the next vehicle reuses).

    index : vehicle number, 1..N; t : the grid [s]; dt : its step [s]; lead : the desired profile
    on the grid; valid : samples simulated (all, or those before the vehicle diverged; later ones
    are NaN); v [m/s], a [m/s^2] : the vehicle's samples; gap : bumper-to-bumper gap to the
    predecessor [m], x_{i-1} - x_i - L_{i-1}, over the first `valid` samples (None without a
    predecessor: a cruise lead, or nothing simulated).
    """

    index: int
    t: np.ndarray
    dt: float
    lead: VelocityProfile
    valid: int
    v: np.ndarray
    a: np.ndarray
    gap: np.ndarray | None


def _finish_position(job: _FinishJob) -> tuple[float | None, Any, tuple | None]:
    """x in time order (job.outs[0], absolute [m]), the min gap to the predecessor [m] (None
    without one), the result of ``on_vehicle`` (None without one), which runs here, on the thread
    that holds the gap, and the numbers of the summary (`finish_pass`: the same pass; None for a
    vehicle that diverged at its first sample)."""
    x, v, a, _ = job.outs
    k = job.valid
    gap_min = gap = None
    if k > 0:
        pred = job.prev_x is not None
        if pred and job.on_vehicle is not None:
            gap = thread_scratch().get("gap", (k,))
        a_next = job.a_next if k == a.size else a[k - 1]  # diverged: the summary of what came before
        scratch = thread_scratch().get("da", (a.size,))
        stats, low = finish_pass(job.t[:k], v[:k], a[:k], a_next,
                                 (job.xi, job.x0, job.prev_x if pred else None, job.prev_length, x, gap), scratch)
        if pred:
            gap_min = low - job.prev_length
    else:
        np.add(job.xi, job.x0, out=x)
        stats = None
    if job.on_vehicle is None:
        return gap_min, None, stats
    return gap_min, job.on_vehicle(VehicleSamples(index=job.index, t=job.t, dt=job.dt, lead=job.lead, valid=k,
                                                  v=v, a=a, gap=gap)), stats


def _finish_motion(job: _FinishJob, position: "tuple | Future") -> tuple[dict, float | None, float, Any]:
    """(summary, min gap [m] or None, a_next [m/s^2], on_vehicle's result); position may be the
    pending result of `_finish_position` on another thread (waited for only when the summary
    needs it)."""
    _, v, a, _ = job.outs
    if isinstance(position, Future):
        position = position.result()
    gap_min, extra, stats = position
    k = job.valid
    if k == a.size:
        summary = summary_of_stats(job.index, job.t, stats, job.a_next, a[-1], gap_min, job.dt)
    else:  # diverged at sample k: the summary of what came before, flagged
        a_last = a[k - 1] if k else 0.0
        summary = summary_of_stats(job.index, job.t[:k], stats, a_last, a_last, gap_min, job.dt,
                                   diverged_at=float(job.t[k]))
    return summary, gap_min, job.a_next, extra


def _finish(job: _FinishJob) -> tuple[dict, float | None, float, Any]:
    """Both halves of a vehicle's finish in turn. Reads only its own arrays and its predecessor's
    x (finished before it: the worker runs jobs in order)."""
    return _finish_motion(job, _finish_position(job))


def _submit_finish(pool, job: _FinishJob, done: list[Future], last: bool) -> None:
    """Append job's finish to done; the last vehicle's finish is all that is left, so it is split
    between the threads."""
    if last and not isinstance(pool, Inline):
        position = pool.submit(_finish_position, job)
        done.append(position)  # waited for by simulate's finally clause whatever happens next
        done[-1] = completed(_finish_motion(job, position))
    else:
        done.append(pool.submit(_finish, job))


def _check(profile: VelocityProfile, platoon: Platoon, dt: Any, duration: Any, store: bool) -> tuple[float, float]:
    """Validated (dt [s], duration [s]) as floats; `PlatoonError` naming every problem."""
    if not isinstance(profile, VelocityProfile):
        raise PlatoonError([("profile", f"must be a VelocityProfile, got {type(profile).__name__}")])
    if not isinstance(platoon, Platoon):
        raise PlatoonError([("platoon", f"must be a Platoon, got {type(platoon).__name__}")])
    if isinstance(dt, (bool, np.bool_)) or not isinstance(dt, (int, float, np.integer, np.floating)) \
            or not math.isfinite(dt) or dt <= 0:
        raise PlatoonError([("dt", f"must be a finite number > 0 s, got {dt!r}")])
    dt = float(dt)
    platoon.validate()
    probs = []
    for i, veh in enumerate(platoon.vehicles, start=1):
        try:
            delay_samples(veh.delay, dt, i)
        except PlatoonError as exc:
            probs += exc.problems
    if duration is None:
        duration = default_duration(profile, platoon)
    elif (isinstance(duration, (bool, np.bool_)) or not isinstance(duration, (int, float, np.integer, np.floating))
          or not math.isfinite(duration)):
        probs.append(("duration", f"must be a finite number of seconds, got {duration!r}"))
    elif duration < profile.duration - 1e-9:
        probs.append(("duration", f"must be >= the profile's duration {profile.duration:g} s, got {duration:g} s"))
    if probs:
        raise PlatoonError(probs)
    n = int(round(duration / dt)) + 1
    if n > MAX_SAMPLES:
        raise PlatoonError([("duration / dt", f"{duration:g} s at dt = {dt:g} s is {n:,} samples, more than the "
                                              f"budget of {MAX_SAMPLES:,}; use a coarser dt or a shorter duration")])
    if platoon.n * n > MAX_VEHICLE_STEPS:
        raise PlatoonError([("vehicles x samples", f"{platoon.n:,} vehicles x {n:,} samples = {platoon.n * n:.3g} "
                                                   f"vehicle-steps, more than the budget of {MAX_VEHICLE_STEPS:.0e}; "
                                                   "use a coarser dt, a shorter duration or fewer vehicles")])
    if store and 4 * 8 * platoon.n * n > MAX_TRAJECTORY_BYTES:
        need = 4 * 8 * platoon.n * n / 1e9
        raise PlatoonError([("vehicles x samples", f"the trajectories of {platoon.n:,} vehicles x {n:,} samples "
                                                   f"need {need:.3g} GB, more than the budget of "
                                                   f"{MAX_TRAJECTORY_BYTES / 1e9:g} GB; use a coarser dt, a shorter "
                                                   "duration, fewer vehicles, or summaries only (store=False)")])
    return dt, float(duration)


def simulate(profile: VelocityProfile, platoon: Platoon, dt: float = 1e-3, duration: float | None = None,
             store: bool = True, *, on_vehicle: "Callable[[VehicleSamples], Any] | None" = None) -> ConvoyResponse:
    """Simulate the convoy following the desired lead profile (module notes).

    Parameters
    ----------
    profile : VelocityProfile
        Desired motion of the lead (resampled to dt if its grid differs).
    platoon : Platoon
        Vehicles, controllers and lead mode.
    dt : float [s]
        Step, > 0; every vehicle's delay must be a whole number of steps.
    duration : float [s], optional
        Simulated horizon, >= the profile's duration; default `default_duration`.
    store : bool
        Keep trajectories (default). False keeps only per-vehicle summaries, min gaps and collision
        flags: memory O(samples) instead of O(vehicles x samples), for sweeps.
    on_vehicle : callable, optional
        Called once per vehicle, in order, as soon as it is finished, with its `VehicleSamples`
        (on the simulator's worker thread when there is one); its results are the response's
        ``vehicle_results``. A sweep measures each vehicle here, from memory still in cache and
        without storing trajectories (`evaluation.compare.run_scenario` with ``store=False``).

    Returns
    -------
    ConvoyResponse
        The same result bit for bit from run to run, on one thread or two.

    Raises
    ------
    PlatoonError
        Invalid profile, platoon, dt or duration, or a delay that is not a whole number of steps;
        one line per problem.
    """
    dt, duration = _check(profile, platoon, dt, duration, store)
    steps = stepper()
    lead = lead_on_grid(profile, dt, duration)
    t = lead.t
    n = t.size
    N = platoon.n
    if store:
        X, V, A, U = (np.empty((N, n)) for _ in range(4))
    scratch = thread_scratch()
    pool = finisher()
    done: list[Future] = []  # vehicle i's finish (`_finish`), in order
    prev = _Prev(x=lead.x, xi=lead.x - lead.x[0], v=lead.v, a=lead.a, x0=float(lead.x[0]),
                 length=platoon.vehicles[0].length)
    # A lead already in motion: the convoy starts in equilibrium at its speed (module notes).
    v0 = float(lead.v[0])
    a0 = float(lead.a[0]) if v0 != 0.0 else 0.0
    try:
        for i, (veh, ctl) in enumerate(zip(platoon.vehicles, platoon.controllers)):
            lo = -veh.max_decel if veh.max_decel is not None else -math.inf
            hi = veh.max_accel if veh.max_accel is not None else math.inf
            cruise = i == 0 and platoon.lead == "cruise"
            if cruise:
                q = 0.0
                cr, feedback = cruise_coefficients(platoon.cruise_kp, platoon.cruise_kd)
                cr, x0 = (*cr, 0.0), prev.x0
            else:
                q, cr = input_coefficients(veh, ctl, dt)
                feedback = feedback_coefficients(ctl)
                # the spacing policy at v0, so that the spacing error starts at zero; kP h v0 in
                # the input makes up for measuring each vehicle's position from its own start
                cr = (*cr, float(ctl.kp * ctl.headway * v0))
                x0 = prev.x0 - prev.length - veh.standstill_gap - ctl.headway * v0
            slot = i % 2  # scratch of vehicle i - 2 is reused: wait for its finish
            if i >= 2:
                done[i - 2].result()
            if store:
                outs = (X[i], V[i], A[i], U[i])
            else:
                outs = tuple(scratch.get(f"{name}{slot}", (n,)) for name in ("x", "v", "a", "u"))
            xi = scratch.get(f"xi{slot}", (n,))
            a_next, k_stop = steps(_contiguous(prev.xi), _contiguous(prev.v), _contiguous(prev.a), cr, feedback,
                                   Zoh.of(veh.lag, dt).coefficients(), float(q), delay_samples(veh.delay, dt, i + 1),
                                   float(lo), float(hi), TINY, (v0, a0, a0, a0), veh.standstill == "hold",
                                   DIVERGENCE_ACCEL, xi, outs[1], outs[2], outs[3])
            job = _FinishJob(index=i + 1, t=t, dt=float(dt), x0=x0, prev_x=None if cruise else prev.x,
                             prev_length=prev.length, outs=outs, xi=xi, a_next=float(a_next), valid=int(k_stop),
                             on_vehicle=on_vehicle, lead=lead)
            _submit_finish(pool, job, done, last=i == N - 1)
            prev = _Prev(x=outs[0], xi=xi, v=outs[1], a=outs[2], x0=x0, length=veh.length)
    finally:  # a failed run leaves no job behind that could still write scratch the next run reuses
        wait(done)
    results = [fut.result() for fut in done]
    summaries = tuple(res[0] for res in results)
    min_gap = np.array([np.inf if res[1] is None else res[1] for res in results])
    kw = dict(x=X, v=V, a=A, u=U, a_next=np.array([res[2] for res in results])) if store else {}
    if on_vehicle is not None:
        kw["vehicle_results"] = tuple(res[3] for res in results)
    return ConvoyResponse(t=t, lead=lead, platoon=platoon, dt=float(dt), min_gap=min_gap,
                          collided=min_gap <= 0.0, summaries=summaries, **kw)


__all__ = ["simulate", "VehicleSamples", "default_duration", "lead_on_grid", "TAIL_BASE", "TAIL_PER_VEHICLE", "TINY", "DIVERGENCE_ACCEL",
           "MAX_TRAJECTORY_BYTES", "MAX_VEHICLE_STEPS"]
