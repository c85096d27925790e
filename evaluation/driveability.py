"""Driveability measures of one vehicle's acceleration trace, and of a convoy.

The paper (Tamilarasan & Guvenc 2017, section "Driveability measures") scores each convoy vehicle
on six measures taken from Wei et al. [1] and Jauch et al. [10, 13]: initial response time,
initial bump, kick, stumble, jerk and vibration dose value (VDV). It describes each in one or two
sentences and gives no formula except the VDV (its eq. 4); the primary sources are not at hand.
This module therefore fixes a precise, documented definition for each, chosen so that

* each follows the paper's wording as closely as the wording allows,
* each is a function of the trace alone (plus the request time and a few named parameters),
* each reacts the way the paper's discussion of its Figures 8-17 says it should (for example:
  later vehicles start later, so their bump is lower; a too steep rise overshoots, so its kick is
  higher).

All functions take a time grid t [s] (uniform, strictly increasing, >= 2 samples) and an
acceleration trace a [m/s^2] of the same length; non-finite or empty input raises
`EvaluationError`. Threshold crossings (response time, bump) are linearly interpolated between
samples; peaks and troughs are samples.

One pass per trace
------------------
Every public function validates its trace (`check_trace`). `driveability_measures` validates
once and takes all its measures from the same arrays (`measures_trusted`, also behind
`evaluation.compare.evaluate`): the index scans (crossings, first peak, troughs, event end, sign
reversals, the comfort-band count) run in one compiled function (`trace_scan`, numba), tested
equal to the NumPy code of the functions below bit for bit; without numba that NumPy code runs.

Glossary of parameters
----------------------
threshold [m/s^2]
    Acceleration that counts as "responding" (0.5 m/s^2, the paper's value).
t_request [s]
    Time at which motion is requested (the lead starts): the origin of response time and bump.
    Default: the first sample.
dead_band [m/s^2]
    Size of a change of acceleration below which it is treated as numerical ripple, not as a
    new peak, a new trough or a change of sign (default 0.05 m/s^2 for peaks and troughs, 0.1
    m/s^2 for sign reversals, both well below what an occupant perceives, ~0.1-0.2 m/s^2).
rest_band [m/s^2]
    |a| at or below this counts as "at rest in acceleration" (cruising or standing): default the
    sign dead band, 0.1 m/s^2. Used to end a kick or stumble event (below).
PLATEAU_TOLERANCE [m/s^2]
    1e-6 m/s^2: accelerations closer than this are equal, so a plateau (of a peak or a trough)
    counts as one extremum at its first sample. A plateau tilted by 1e-9 m/s^2 per second changes
    by 1e-6 m/s^2 only after 1000 s, so a flat top and a slightly tilted one give the same peak.

Kick and stumble: where the drop ends
-------------------------------------
Both are the drop from a peak (the first peak of the rise for the stumble, the global maximum
for the kick) to the first trough after it (`first_trough`): scanning forward from the peak,
the lowest acceleration before it rises again by more than the dead band. No fixed window is
used. An earlier version looked for the lowest value within 2 s of the peak, "the half-period of
the slowest lightly damped oscillation of the paper's loops"; that holds for the original gains
(kP 4, kD 2) but not for the paper's new gains (kP 0.1609, kD 0.6575, h = 0.6 s), whose
maximum-to-trough time is 5-9 s, so a 2 s window cut the drop off mid-fall (fig14 vehicle 5:
stumble 1.88 m/s^2 in 2 s, 7.01 m/s^2 to its trough). Measured on every packaged scenario
(`platoon.load_scenario(name).simulate()`, all five vehicles, stumble and kick together):

    ========  ==================  =========  ========================  ================  ===========
    scenario  gains, headway       peak ->    longest stay at rest       latest trough   lead first
                                   trough     between peak and trough    [s]             brakes [s]
                                   [s]        / rise time
    ========  ==================  =========  ========================  ================  ===========
    fig05     4, 2; h 0.3 s        1.4-1.8    0.06                       59.1 (*)        46.75
    fig06     4, 2; h 0.3 s        0.9-6.9    0.10                       14.2            46.75
    fig07     4, 2; h 0.6 s        1.3-1.4    0.00                        5.2            46.75
    fig09     4, 2; h 0.6 s        6.9-10.4   (ends at rest, below)      17.8            46.75
    fig14     new; h 0.6 s         5.1-5.2    0.08                       11.8            46.75
    fig16     new; h 0.6 s         8.0-9.2    0.12                       18.5            46.75
    fig18/20  4, 2; US06           1.6-3.1    0.03                       54.2 (US06)     13.38
    fig19/21  new; US06            2.8-7.5    0.20                       559 / 19.0      13.38
    ========  ==================  =========  ========================  ================  ===========

    (*) fig05 vehicle 4's global maximum itself lies in the oscillation after the stop-sign
    braking (h = 0.3 s is the paper's unstable case); its trough follows 1.5 s later.

The peak-to-trough time spans 0.9 to 10.4 s over these gain sets, so no single window fits
them all; the trough rule adapts to each trace. It needs one guard: a trace whose acceleration
falls from its peak to zero without rising again (the smooth profile with the original gains,
fig09 vehicle 1) would carry the scan through the cruise into the planned braking at the far
stop sign and only find its trough there (fig09 vehicle 1: stumble 3.41 m/s^2 = its peak plus
the braking). So the scan also ends at the end of the acceleration event: when a has stayed at
rest (|a| <= rest_band) for as long as the event's rise took, from the last sample at rest
before the peak to the peak (measured: 0.8-7.0 s). An oscillation passes through the rest band
in a fraction of that (at most 0.20 of it in the table), while the cruise before the stop-sign
braking lasts tens of seconds (fig09 vehicle 1: the event ends at 20.4 s, the lead brakes at
46.75 s; its stumble is 1.71 m/s^2, the drop to the cruise). Limits of the rule: a trip that
brakes without cruising (no stretch at rest) has its braking counted; in a drive cycle (US06)
the cycle's own decelerations count wherever they follow a peak without a stretch at rest,
since no rule on the trace alone can tell a planned deceleration from a shuffle. And the drop
ends at the first trough even when a larger one follows in the same event: with the original
gains the ramp's followers wobble on the acceleration plateau (fig07: first trough 1.3 s after
the peak) before the ramp's end drops them to about -0.5 m/s^2; that later drop (kick 3.6-4.4
m/s^2 if it were counted) is not in the kick. Taking the lowest a of the whole event instead
would count it, but would also carry a drive cycle's kick through tens of seconds of the
cycle's own decelerations (US06, new gains: up to 108 s after the maximum).

References
----------
* [1] Wei, X., Rizzoni, G. et al., Objective metrics of fuel economy, performance and
  driveability - a review, SAE 2004-01-1338 (cited by the paper; not at hand).
* [10, 13] Jauch, C. et al., EcoCAR 2 driveability modelling / control, E-COSM 2015, ACC 2016
  (cited by the paper; not at hand).
* ISO 2631-1:1997, whole-body vibration (VDV, frequency weightings; see `profiles.comfort`).
"""

from __future__ import annotations

import functools
import math
import types as types_
from functools import lru_cache
from typing import Any

import numpy as np

from profiles import comfort
from profiles.limits import COMFORT_ACCEL  # the paper's comfortable band, +-2.5 m/s^2

from .errors import EvaluationError

#: The paper's response threshold [m/s^2].
RESPONSE_THRESHOLD = 0.5
DEFAULT_PEAK_DEAD_BAND = 0.05
DEFAULT_SIGN_DEAD_BAND = 0.1
#: Two accelerations closer than this [m/s^2] are equal: a plateau's samples (first peak, trough).
PLATEAU_TOLERANCE = 1e-6
#: Speed [m/s] above which a vehicle counts as moving for the time gap.
MOVING_SPEED = 1.0


# ---------------------------------------------------------------------------------------- input
def check_trace(t: Any, a: Any, name: str = "acceleration trace") -> tuple[np.ndarray, np.ndarray, float]:
    """Validate a trace; return (t [s], a [m/s^2], dt [s]) as float arrays.

    Raises `EvaluationError` for an empty, short, non-finite or mismatched trace or a grid that
    is not uniform and strictly increasing.
    """
    t = np.asarray(t, dtype=float)
    a = np.asarray(a, dtype=float)
    if a.ndim != 1 or a.size == 0:
        raise EvaluationError(f"{name}: empty trace (needs a 1-D array of at least 2 samples)")
    if a.size < 2:
        raise EvaluationError(f"{name}: needs at least 2 samples, got {a.size}")
    if t.shape != a.shape:
        raise EvaluationError(f"{name}: t and a must have the same length, got {t.size} and {a.size}")
    if not np.all(np.isfinite(a)):
        raise EvaluationError(f"{name}: acceleration contains NaN or infinite values "
                              f"(first at sample {int(np.flatnonzero(~np.isfinite(a))[0])})")
    if not np.all(np.isfinite(t)):
        raise EvaluationError(f"{name}: time contains NaN or infinite values")
    steps = np.diff(t)
    if np.any(steps <= 0):
        raise EvaluationError(f"{name}: time must be strictly increasing")
    dt = float((t[-1] - t[0]) / (t.size - 1))
    if np.any(np.abs(steps - dt) > 1e-6 * dt):
        raise EvaluationError(f"{name}: time grid must be uniform (resample first)")
    return t, a, dt


def _crossing_time(t: np.ndarray, a: np.ndarray, level: float, start: int = 0) -> tuple[float, int]:
    """First time at or after sample `start` that a >= level (linear interpolation), and its index.

    Returns (inf, -1) when a never reaches the level.
    """
    hit = np.flatnonzero(a[start:] >= level)
    return _crossing_at(t, a, level, start, start + int(hit[0]) if hit.size else -1)


def _crossing_at(t: np.ndarray, a: np.ndarray, level: float, start: int, k: int) -> tuple[float, int]:
    """`_crossing_time` given k, the first sample at or after `start` with a >= level (-1: none)."""
    if k < 0:
        return math.inf, -1
    if k == start or a[k] == a[k - 1]:
        return float(t[k]), k
    frac = (level - a[k - 1]) / (a[k] - a[k - 1])
    return float(t[k - 1] + frac * (t[k] - t[k - 1])), k


def _request_index(t: np.ndarray, t_request: float | None) -> tuple[float, int]:
    if t_request is None:
        return float(t[0]), 0
    if not math.isfinite(t_request) or t_request < t[0] or t_request > t[-1]:
        raise EvaluationError(f"t_request: must lie in the trace [{t[0]:g}, {t[-1]:g}] s, got {t_request!r}")
    return float(t_request), int(np.searchsorted(t, t_request - 1e-12))


# ---------------------------------------------------------------------------------------- tip-in
def response_time(t: Any, a: Any, *, threshold: float = RESPONSE_THRESHOLD, t_request: float | None = None) -> float:
    """Initial response time: from the request until the acceleration first reaches `threshold` [s].

    The paper: "the time it takes for the vehicle acceleration to reach 0.5 m/s^2". Measured
    from the request (the lead's start), so in a convoy it includes the time the motion takes to
    propagate down the string, which is what the paper's convoy response time means.

    Parameters
    ----------
    t : array [s]
    a : array [m/s^2]
    threshold : float [m/s^2]
        Default 0.5 (the paper).
    t_request : float [s], optional
        Time of the request; default the first sample.

    Returns
    -------
    float [s]
        ``inf`` if the trace never reaches the threshold.
    """
    t, a, _ = check_trace(t, a)
    t0, k0 = _request_index(t, t_request)
    return _response_time(t, a, threshold, t0, k0)


def _response_time(t: np.ndarray, a: np.ndarray, threshold: float, t0: float, k0: int) -> float:
    """`response_time` of a validated trace, from the request at t0 [s] (sample k0)."""
    tc, _ = _crossing_time(t, a, threshold, k0)
    return max(tc - t0, 0.0)


def _plateau_start(seg: np.ndarray, value: float) -> int:
    """Index of the first sample of `seg` within `PLATEAU_TOLERANCE` of `value` (a plateau at its start)."""
    return int(np.flatnonzero(np.abs(seg - value) <= PLATEAU_TOLERANCE)[0])


def _check_band(name: str, value: float, *, allow_zero: bool = False) -> None:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if not ok or value < 0 or (value == 0 and not allow_zero):
        raise EvaluationError(f"{name}: must be a finite number {'>=' if allow_zero else '>'} 0 m/s^2, got {value!r}")


def _peak_index(t: np.ndarray, a: np.ndarray, threshold: float, dead_band: float, k0: int) -> int:
    """Sample index of the first peak of the rise at or after sample k0, or -1 (see `first_peak`)."""
    _check_band("dead_band", dead_band)
    _, kr = _crossing_time(t, a, threshold, k0)
    if kr < 0:
        return -1
    seg = a[kr:]
    fall = np.flatnonzero(np.maximum.accumulate(seg) - seg > dead_band)
    rise = seg[:int(fall[0]) if fall.size else seg.size]
    return kr + _plateau_start(rise, float(rise.max()))


def first_peak(t: Any, a: Any, *, threshold: float = RESPONSE_THRESHOLD, dead_band: float = DEFAULT_PEAK_DEAD_BAND,
               t_request: float | None = None) -> tuple[float, float] | None:
    """The first peak of the acceleration rise: (time [s], value [m/s^2]), or None if no rise.

    Definition: the rise starts at the first sample at or after the request where a reaches
    `threshold` [m/s^2] and ends at the first sample where a has fallen more than `dead_band`
    [m/s^2] below its running maximum (or at the end of the trace). The peak is the first sample
    of the rise within `PLATEAU_TOLERANCE` (1e-6 m/s^2) of the rise's largest a, so a plateau
    counts as one peak at its start: a flat top and the same top tilted by 1e-9 m/s^2 per second
    (either way) have the same peak, at the start of the top, with values equal to 1e-6 m/s^2. A
    top with ripple below the dead band peaks at its highest crest, within the ripple of the flat
    top's value. A rise that approaches its level asymptotically peaks where it comes within the
    tolerance of its largest value.
    """
    t, a, _ = check_trace(t, a)
    _, k0 = _request_index(t, t_request)
    kp = _peak_index(t, a, threshold, dead_band, k0)
    return None if kp < 0 else (float(t[kp]), float(a[kp]))


def initial_bump(t: Any, a: Any, *, threshold: float = RESPONSE_THRESHOLD, dead_band: float = DEFAULT_PEAK_DEAD_BAND,
                 t_request: float | None = None, fraction: float = 0.9) -> float:
    """Initial bump: mean gradient of the first acceleration rise, from the request [m/s^3].

    The paper: the "gradient of the acceleration rise, meaning the angle between the time axis
    and the initial acceleration profile slope"; a higher bump means the vehicle accelerates
    sooner and it is directly related to the response time; and the bump "is getting poorer as
    the vehicle position in the convoy changes ... because of the delay between the start of the
    convoy and the time taken for the last vehicle to start". So the gradient is measured from
    the request, not from the vehicle's own start:

        bump = (fraction * a_p - a(t_request)) / (t_f - t_request)

    where a_p is the first peak (`first_peak`) and t_f the first time a reaches
    ``fraction * a_p`` (default 90 %). Taking the chord to 90 % of the peak rather than to the
    peak itself keeps the number meaningful when a approaches a plateau asymptotically (the peak
    of such a rise is reached only at its end, long after the rise is over). For a linear rise
    a = k (t - d) starting d seconds after the request, bump = k * 0.9 a_p / (0.9 a_p + k d):
    k itself when d = 0.

    Returns
    -------
    float [m/s^3]
        0 when the trace never reaches `threshold` (no rise); ``inf`` when the first peak is
        reached at the request itself (an acceleration step).
    """
    t, a, _ = check_trace(t, a)
    if not 0 < fraction <= 1:
        raise EvaluationError(f"fraction: must be in (0, 1], got {fraction!r}")
    t0, k0 = _request_index(t, t_request)
    return _initial_bump(t, a, t0, k0, _peak_index(t, a, threshold, dead_band, k0), fraction)


def _initial_bump(t: np.ndarray, a: np.ndarray, t0: float, k0: int, kp: int, fraction: float) -> float:
    """`initial_bump` of a validated trace whose first peak is sample kp (-1: none), request at t0 [s]."""
    if kp < 0:
        return 0.0
    level = fraction * float(a[kp])
    a0 = float(np.interp(t0, t, a))
    tf, _ = _crossing_time(t, a, level, k0)
    if tf <= t0:
        return math.inf
    return float((level - a0) / (tf - t0))


def _event_end(t: np.ndarray, a: np.ndarray, kp: int, rest_band: float) -> int:
    """End (exclusive sample index) of the acceleration event whose peak is sample kp.

    The event ends once a has stayed at rest, |a| <= rest_band [m/s^2], for as long as its rise
    took (from the last sample at rest before kp, or the first sample, to kp) [s]; or with the trace.
    """
    _check_band("rest_band", rest_band, allow_zero=True)
    at_rest = np.abs(a) <= rest_band
    before = np.flatnonzero(at_rest[:kp + 1])
    rise = float(t[kp] - t[int(before[-1]) if before.size else 0])
    eps = 1e-9 * max(rise, 1.0)
    edges = np.flatnonzero(np.diff(np.concatenate(([0], at_rest[kp:].astype(np.int8), [0]))))
    starts, stops = kp + edges[::2], kp + edges[1::2]          # stretches at rest: [start, stop)
    long_enough = np.flatnonzero(t[stops - 1] - t[starts] >= rise - eps)
    if not long_enough.size:
        return int(a.size)
    ks = int(starts[long_enough[0]])
    return int(np.searchsorted(t, t[ks] + rise - eps)) + 1


def _trough_index(t: np.ndarray, a: np.ndarray, kp: int, dead_band: float, rest_band: float) -> int:
    """Sample index of the first trough after the peak at sample kp (see `first_trough`)."""
    _check_band("dead_band", dead_band)
    seg = a[kp:_event_end(t, a, kp, rest_band)]
    rises = np.flatnonzero(seg - np.minimum.accumulate(seg) > dead_band)
    fall = seg[:int(rises[0]) if rises.size else seg.size]
    return kp + _plateau_start(fall, float(fall.min()))


def first_trough(t: Any, a: Any, t_peak: float, *, dead_band: float = DEFAULT_PEAK_DEAD_BAND,
                 rest_band: float = DEFAULT_SIGN_DEAD_BAND) -> tuple[float, float]:
    """The first trough after a peak at `t_peak` [s]: (time [s], value [m/s^2]).

    Definition (module notes, "Kick and stumble"): scanning forward from the peak, the trough is
    the lowest a before a first rises more than `dead_band` [m/s^2] above its running minimum.
    The scan also stops at the end of the trace and at the end of the event: once a has stayed at
    rest, |a| <= `rest_band` [m/s^2], for as long as the event's rise took (from the last sample
    at rest before the peak to the peak). A flat bottom counts as one trough at its start
    (`PLATEAU_TOLERANCE`).
    """
    t, a, _ = check_trace(t, a)
    if not (isinstance(t_peak, (int, float)) and t[0] <= t_peak <= t[-1]):
        raise EvaluationError(f"t_peak: must lie in the trace [{t[0]:g}, {t[-1]:g}] s, got {t_peak!r}")
    kp = min(int(np.searchsorted(t, t_peak - 1e-9 * max(1.0, abs(t_peak)))), t.size - 1)
    kt = _trough_index(t, a, kp, dead_band, rest_band)
    return float(t[kt]), float(a[kt])


def kick(t: Any, a: Any, *, dead_band: float = DEFAULT_PEAK_DEAD_BAND, rest_band: float = DEFAULT_SIGN_DEAD_BAND) -> float:
    """Kick: the drop of acceleration from the vehicle's maximum to the first trough after it [m/s^2].

    The paper: "the maximum drop in the acceleration after the vehicle attains its maximum
    acceleration"; a too steep rise overshoots and then drops, so its kick is higher. Definition:

        kick = a_max - a_trough

    where a_max is the global maximum of the trace, taken at the start of its plateau (the first
    sample within `PLATEAU_TOLERANCE` of it, as in `first_peak`), and a_trough the first trough
    after it (`first_trough`: the lowest a before a rises again by more than `dead_band`
    [m/s^2], before the event ends at rest (|a| <= `rest_band` [m/s^2] for as long as the rise
    took) or the trace ends). Ending the drop at the first trough keeps the planned braking at
    the far stop sign, and in a drive cycle the cycle's later decelerations, out of the kick
    (module notes).

    Returns
    -------
    float [m/s^2], >= 0.
    """
    t, a, _ = check_trace(t, a)
    return _kick(t, a, dead_band, rest_band)


def _kick(t: np.ndarray, a: np.ndarray, dead_band: float, rest_band: float) -> float:
    """`kick` of a validated trace."""
    km = _plateau_start(a, float(a.max()))
    return float(a[km] - a[_trough_index(t, a, km, dead_band, rest_band)])


def stumble(t: Any, a: Any, *, threshold: float = RESPONSE_THRESHOLD, dead_band: float = DEFAULT_PEAK_DEAD_BAND,
            rest_band: float = DEFAULT_SIGN_DEAD_BAND, t_request: float | None = None) -> float:
    """Stumble: the drop of acceleration right after torque is first requested [m/s^2].

    The paper: "the drop in the acceleration when the torque is requested from the vehicle",
    which "will also capture the behaviour when the acceleration shuffles between positive and
    negative values"; it is highest for the first vehicle, which "makes an instant start".
    Definition: the drop from the first peak of the rise (`first_peak`) to the first trough after
    it (`first_trough`, the same trough rule as `kick`):

        stumble = a_p - a_trough.

    A drop that carries the acceleration below zero (a shuffle into braking) is part of the
    drop, so the shuffling the paper mentions enlarges the stumble; the number of sign
    reversals is counted separately by `sign_reversals`. When the first peak is also the global
    maximum (a single-peaked rise) stumble and `kick` are the same number; they differ when the
    first peak is followed by a dip and a higher second rise (a hesitation).

    Returns
    -------
    float [m/s^2], >= 0; 0 when the trace never reaches `threshold`.
    """
    t, a, _ = check_trace(t, a)
    _, k0 = _request_index(t, t_request)
    return _stumble(t, a, _peak_index(t, a, threshold, dead_band, k0), dead_band, rest_band)


def _stumble(t: np.ndarray, a: np.ndarray, kp: int, dead_band: float, rest_band: float) -> float:
    """`stumble` of a validated trace whose first peak is sample kp (-1: none)."""
    if kp < 0:
        return 0.0
    return float(a[kp] - a[_trough_index(t, a, kp, dead_band, rest_band)])


def sign_reversals(a: Any, *, dead_band: float = DEFAULT_SIGN_DEAD_BAND) -> int:
    """Number of reversals of the acceleration's sign beyond +-dead_band (shuffle count).

    Counts the changes between a > +dead_band and a < -dead_band, ignoring excursions inside
    the dead band. One stop-to-stop trip has one intended reversal (accelerate, then brake);
    each further reversal is an oscillation the occupant feels as shuffle.
    """
    _, arr, _ = check_trace(np.arange(np.size(a), dtype=float), a)
    return _sign_reversals(arr, dead_band)


def _sign_reversals(arr: np.ndarray, dead_band: float) -> int:
    """`sign_reversals` of a validated trace."""
    sign = np.sign(arr) * (np.abs(arr) > dead_band)
    sign = sign[sign != 0]
    return int(np.count_nonzero(np.diff(sign))) if sign.size > 1 else 0


# ---------------------------------------------------------------------------------------- comfort
def peak_jerk(t: Any, a: Any) -> float:
    """Largest |jerk| [m/s^3], jerk = forward difference of a over dt (`profiles.comfort.peak_jerk`)."""
    _, a, dt = check_trace(t, a)
    return comfort.peak_jerk(a, dt)


def rms_jerk(t: Any, a: Any) -> float:
    """Root-mean-square jerk over the trace [m/s^3] (`profiles.comfort.rms_jerk`)."""
    _, a, dt = check_trace(t, a)
    return comfort.rms_jerk(a, dt)


def vdv(t: Any, a: Any, *, weighting: str | None = "band") -> float:
    """Vibration dose value, eq. (4) of the paper [m/s^1.75] (`profiles.comfort.vdv`).

    Default weighting: the paper's 1-32 Hz band limiting after Horste. Note that the band
    removes almost all of a stop-to-stop trip's acceleration (its content lies below 1 Hz), so
    the VDV measures the fast transients (acceleration steps, oscillations), not the trip.
    """
    _, a, dt = check_trace(t, a)
    return comfort.vdv(a, dt, weighting)


def rms_weighted_accel(t: Any, a: Any, *, weighting: str | None = "wd") -> float:
    """Frequency-weighted r.m.s. acceleration a_w [m/s^2], ISO 2631-1 section 6.4 (default Wd, x axis).

    The quantity the ISO 2631-1 Annex C comfort bands (0.315, 0.63, 1, 1.6, 2.5 m/s^2) refer to.
    """
    _, a, dt = check_trace(t, a)
    aw = comfort.weighted(a, dt, weighting)
    return float(np.sqrt(np.mean(aw**2)))


def peak_abs_accel(t: Any, a: Any) -> float:
    """Largest |a| [m/s^2]."""
    _, a, _ = check_trace(t, a)
    return float(np.abs(a).max())


def time_outside(t: Any, a: Any, *, limit: float = COMFORT_ACCEL) -> float:
    """Time spent with |a| > limit [s] (rectangle rule: dt per sample outside).

    Default limit: the paper's comfortable band +-2.5 m/s^2.
    """
    _, a, dt = check_trace(t, a)
    if not (math.isfinite(limit) and limit >= 0):
        raise EvaluationError(f"limit: must be a finite number >= 0 m/s^2, got {limit!r}")
    return _time_outside(a, dt, limit)


def _time_outside(a: np.ndarray, dt: float, limit: float) -> float:
    """`time_outside` of a validated trace [s]."""
    return float(np.count_nonzero(np.abs(a) > limit) * dt)


# ---------------------------------------------------------------------------------------- convoy
def min_gap(gap: Any) -> float:
    """Smallest bumper-to-bumper gap over a trace or a (vehicles, samples) array [m]."""
    g = np.asarray(gap, dtype=float)
    if g.size == 0:
        raise EvaluationError("gap: empty trace")
    if not np.all(np.isfinite(g)):
        raise EvaluationError("gap: contains NaN or infinite values")
    return float(g.min())


def min_time_gap(gap: Any, v: Any, *, moving_speed: float = MOVING_SPEED) -> float:
    """Smallest time gap gap / v over the samples where the follower moves (v > moving_speed) [s].

    The time gap is the time the follower needs to reach where its predecessor's rear bumper is
    now; below ~1 s human drivers are considered to tailgate. ``inf`` if the follower never moves.
    """
    g = np.asarray(gap, dtype=float)
    s = np.asarray(v, dtype=float)
    if g.shape != s.shape or g.size == 0:
        raise EvaluationError(f"gap and v: need equal, non-empty shapes, got {g.shape} and {s.shape}")
    if not (np.all(np.isfinite(g)) and np.all(np.isfinite(s))):
        raise EvaluationError("gap and v: contain NaN or infinite values")
    return _min_time_gap(g, s, moving_speed)


def _min_time_gap(g: np.ndarray, s: np.ndarray, moving_speed: float) -> float:
    """`min_time_gap` of validated, equal-shaped gap [m] and speed [m/s] traces [s] (compiled:
    `time_gap_scan`, where numba is available)."""
    kernel = _gap_kernel()
    if kernel is not None and g.ndim == 1:
        return float(kernel(g, s, float(moving_speed)))
    moving = s > moving_speed
    if not np.any(moving):
        return math.inf
    return float((g[moving] / s[moving]).min())


__all__ = ["RESPONSE_THRESHOLD", "PLATEAU_TOLERANCE", "COMFORT_ACCEL", "check_trace", "response_time", "first_peak",
           "initial_bump", "first_trough", "kick", "stumble", "sign_reversals", "peak_jerk", "rms_jerk", "vdv", "rms_weighted_accel", "peak_abs_accel",
           "time_outside", "min_gap", "min_time_gap"]


# ---------------------------------------------------------------------------------------- one table row
#: The paper's six measures, in the order of its spider plots, keyed with their units.
PAPER_MEASURES = ("response_time_s", "initial_bump_mps3", "kick_mps2", "stumble_mps2", "peak_jerk_mps3", "vdv_mps175")


#: The keys of `driveability_measures`, in order.
DRIVEABILITY_KEYS = ("response_time_s", "initial_bump_mps3", "kick_mps2", "stumble_mps2", "vdv_mps175",
                     "rms_weighted_accel_mps2", "time_outside_comfort_s", "sign_reversals")


def driveability_measures(t: Any, a: Any, *, t_request: float | None = None) -> dict[str, float | None]:
    """The measures of one acceleration trace that only driveability needs, keyed with their units.

    ``response_time_s``, ``initial_bump_mps3``, ``kick_mps2``, ``stumble_mps2``, ``vdv_mps175``
    (the paper's six but jerk), ``rms_weighted_accel_mps2`` (ISO 2631-1 Wd),
    ``time_outside_comfort_s`` (|a| > 2.5 m/s^2) and ``sign_reversals``. Peak jerk and the other
    kinematic numbers of a simulated vehicle come from its `platoon.simulate` summary
    (`evaluation.compare.evaluate`), so that one definition serves both.

    The VDV and the weighted r.m.s. need the sample rates of their ISO 2631-1 filters
    (`profiles.comfort.min_sample_rate`: 320 Hz for the 1-32 Hz band, 1 kHz for Wd); on a
    coarser grid they are None (null in JSON, no score) rather than a wrong number.
    """
    t, a, dt = check_trace(t, a)
    t0, k0 = _request_index(t, t_request)
    return measures_trusted(t, a, dt, t0, k0)


def weightings_needed(dt: float) -> tuple[bool, bool]:
    """Whether a grid of step dt [s] is fine enough for the VDV's band filter and for Wd (the
    gates of `driveability_measures`)."""
    fs = 1.0 / dt * (1 + 1e-9)
    return fs >= comfort.min_sample_rate("band"), fs >= comfort.min_sample_rate("wd")


def measures_trusted(t: np.ndarray, a: np.ndarray, dt: float, t0: float, k0: int,
                     weighted: tuple[np.ndarray | None, np.ndarray | None] | None = None) -> dict[str, float | None]:
    """`driveability_measures` of a trace already validated (`check_trace`: float arrays, uniform
    grid of step dt [s]) with its request at t0 [s], sample k0 (`_request_index`).

    The one implementation behind `driveability_measures` and `evaluation.compare.evaluate`: each
    measure computed once from the same arrays, the first peak shared by bump and stumble.
    `weighted`, optional: the trace already filtered by the band and by Wd (`comfort.filter_trusted`,
    None where the grid is too coarse), e.g. for several vehicles in one call.
    """
    band_ok, wd_ok = weightings_needed(dt)
    if weighted is None and band_ok and wd_ok:
        weighted = comfort.filter_pair_trusted(a, dt, "band", "wd")
    elif weighted is None:
        weighted = (comfort.filter_trusted(a, dt, "band") if band_ok else None,
                    comfort.filter_trusted(a, dt, "wd") if wd_ok else None)
    aw_band, aw_wd = weighted
    scan = _scan_kernel()
    if scan is None:  # numba missing: the measure functions' own NumPy code
        kp = _peak_index(t, a, RESPONSE_THRESHOLD, DEFAULT_PEAK_DEAD_BAND, k0)
        response, bump = _response_time(t, a, RESPONSE_THRESHOLD, t0, k0), _initial_bump(t, a, t0, k0, kp, 0.9)
        kick_, stumble_ = _kick(t, a, DEFAULT_PEAK_DEAD_BAND, DEFAULT_SIGN_DEAD_BAND), \
            _stumble(t, a, kp, DEFAULT_PEAK_DEAD_BAND, DEFAULT_SIGN_DEAD_BAND)
        outside, reversals = _time_outside(a, dt, COMFORT_ACCEL), _sign_reversals(a, DEFAULT_SIGN_DEAD_BAND)
    else:
        kr, kp, kb, km, kt_max, kt_peak, n_out, reversals = scan(
            t, a, k0, float(a.max()), RESPONSE_THRESHOLD, DEFAULT_PEAK_DEAD_BAND, DEFAULT_SIGN_DEAD_BAND,
            PLATEAU_TOLERANCE, 0.9, COMFORT_ACCEL)
        response = max(_crossing_at(t, a, RESPONSE_THRESHOLD, k0, kr)[0] - t0, 0.0)
        if kp < 0:
            bump = stumble_ = 0.0
        else:
            level = 0.9 * float(a[kp])
            tf, _ = _crossing_at(t, a, level, k0, kb)
            # a(t0) from the two samples around it: np.interp over the whole trace finds the same
            # segment and returns the same number, after a pass over all of it
            lo = max(k0 - 1, 0)
            a0 = float(np.interp(t0, t[lo:k0 + 2], a[lo:k0 + 2]))
            bump = math.inf if tf <= t0 else float((level - a0) / (tf - t0))
            stumble_ = float(a[kp] - a[kt_peak])
        kick_ = float(a[km] - a[kt_max])
        outside = float(n_out * dt)
    return {
        "response_time_s": response,
        "initial_bump_mps3": bump,
        "kick_mps2": kick_,
        "stumble_mps2": stumble_,
        "vdv_mps175": comfort.dose(aw_band, dt) if band_ok else None,
        "rms_weighted_accel_mps2": float(np.sqrt(np.mean(aw_wd**2))) if wd_ok else None,
        "time_outside_comfort_s": outside,
        "sign_reversals": int(reversals),
    }


# ---------------------------------------------------------------------------------------- compiled scan
def trace_scan(t, a, k0, amax, threshold, dead_band, rest_band, tol, fraction, limit):
    """The sample indices and counts behind the measures of one trace, in a few loops that stop
    where the definitions stop (numba kernel of `measures_trusted`; tested equal to the NumPy
    functions above on every packaged trace and on random ones).

    amax is the trace's maximum, a.max() (NumPy's vectorised pass is faster than a loop). Returns
    (kr, kp, kb, km, kt_max, kt_peak, n_outside, reversals): kr the first sample at or
    after k0 with a >= threshold (-1: none; `_crossing_time`), kp the first peak (`_peak_index`),
    kb the first sample at or after k0 reaching fraction * a[kp] (the bump's level), km the
    global maximum's plateau start (`kick`), kt_max and kt_peak the first troughs after km and
    kp (`_trough_index`; -1 where kp is -1), n_outside the samples with |a| > limit
    (`_time_outside`), reversals the sign reversals beyond +-rest_band (`_sign_reversals`, whose
    dead band is the rest band's default, 0.1 m/s^2).
    """
    n = a.shape[0]
    kr = -1
    for k in range(k0, n):
        if a[k] >= threshold:
            kr = k
            break
    kp = -1
    kb = -1
    if kr >= 0:
        kp = _rise_peak(a, kr, dead_band, tol)
        level = fraction * a[kp]
        for k in range(k0, n):
            if a[k] >= level:
                kb = k
                break
    km = _first_near(a, 0, n, amax, tol)  # amax = a.max(), NumPy's (vectorised) pass
    kt_max = _trough(t, a, km, dead_band, rest_band, tol)
    if kp == km:  # a single-peaked rise: one trough serves both
        kt_peak = kt_max
    else:
        kt_peak = _trough(t, a, kp, dead_band, rest_band, tol) if kp >= 0 else -1
    n_outside = 0
    for k in range(n):  # a loop of its own: it vectorises
        n_outside += abs(a[k]) > limit
    reversals = 0
    last = 0
    for k in range(n):  # branches: a vehicle's trace stays on one side for long (2x faster than branch free)
        x = a[k]
        if x > rest_band:
            reversals += last < 0
            last = 1
        elif x < -rest_band:
            reversals += last > 0
            last = -1
    return kr, kp, kb, km, kt_max, kt_peak, n_outside, reversals


def _first_near(a, lo, hi, value, tol):
    """First index in [lo, hi) with |a - value| <= tol (`_plateau_start`); hi - 1 if none (cannot
    happen: value is a sample of the range)."""
    for k in range(lo, hi):
        if abs(a[k] - value) <= tol:
            return k
    return hi - 1


def _rise_peak(a, kr, dead_band, tol):
    """`_peak_index` from the crossing at kr: the rise ends before a first falls more than
    dead_band below its running maximum; the peak is the plateau start of the rise's maximum."""
    n = a.shape[0]
    top = a[kr]
    end = n
    for k in range(kr, n):
        if a[k] > top:
            top = a[k]
        if top - a[k] > dead_band:
            end = k
            break
    top = a[kr]
    for k in range(kr, end):
        if a[k] > top:
            top = a[k]
    return _first_near(a, kr, end, top, tol)


def _trough(t, a, kp, dead_band, rest_band, tol):
    """`_trough_index`: the first trough after sample kp, within the event (`_event_end`)."""
    n = a.shape[0]
    last_rest = 0
    for k in range(kp, -1, -1):
        if abs(a[k]) <= rest_band:
            last_rest = k
            break
    rise = t[kp] - t[last_rest]
    eps = 1e-9 * max(rise, 1.0)
    end = n
    k = kp
    while k < n:  # stretches at rest [start, stop) from kp on: the first one as long as the rise
        if abs(a[k]) <= rest_band:
            start = k
            while k < n and abs(a[k]) <= rest_band:
                k += 1
            if t[k - 1] - t[start] >= rise - eps:
                target = t[start] + rise - eps
                lo, hi = 0, n  # np.searchsorted(t, target) (side "left") over the whole grid
                while lo < hi:
                    mid = (lo + hi) // 2
                    if t[mid] < target:
                        lo = mid + 1
                    else:
                        hi = mid
                end = lo + 1
                break
        else:
            k += 1
    low = a[kp]
    stop = end
    for k in range(kp, end):
        if a[k] < low:
            low = a[k]
        if a[k] - low > dead_band:
            stop = k
            break
    low = a[kp]
    for k in range(kp, stop):
        if a[k] < low:
            low = a[k]
    return _first_near(a, kp, stop, low, tol)


def time_gap_scan(g, s, moving_speed):
    """min of g / s over the samples with s > moving_speed, inf if none (numba kernel of
    `_min_time_gap`: the same quotients, so the same minimum)."""
    low = math.inf
    for k in range(g.shape[0]):
        if s[k] > moving_speed:
            q = g[k] / s[k]
            if q < low:
                low = q
    return low


@lru_cache(maxsize=1)
def _gap_kernel():
    """`time_gap_scan` compiled by numba, or None (see `_scan_kernel`)."""
    from profiles._jit import jit_kernel

    def signature(types):
        arr = types.Array(types.float64, 1, "A", readonly=True)
        return types.float64(arr, arr, types.float64)

    return jit_kernel(time_gap_scan, signature)[0]


@lru_cache(maxsize=1)
def _scan_kernel():
    """`trace_scan` compiled by numba (machine code cached on disk), or None when numba is
    missing, disabled or fails: `measures_trusted` then runs the NumPy functions."""
    try:
        import numba
        from numba import types
    except Exception:
        return None
    if numba.config.DISABLE_JIT:
        return None
    f8, i8 = types.float64, types.int64
    arr = types.Array(f8, 1, "C", readonly=True)
    anyarr = types.Array(f8, 1, "A", readonly=True)
    try:
        jit = functools.partial(numba.njit, cache=True, nogil=True)
        try:
            helpers = {"_first_near": jit(types.intp(anyarr, i8, i8, f8, f8))(_first_near)}
        except RuntimeError:  # no writable cache location: compile for this process only
            jit = functools.partial(numba.njit, nogil=True)
            helpers = {"_first_near": jit(types.intp(anyarr, i8, i8, f8, f8))(_first_near)}
        g = dict(globals(), **helpers)
        rise = jit(types.intp(anyarr, i8, f8, f8))(_with_globals(_rise_peak, g))
        g["_rise_peak"] = rise
        g["_trough"] = jit(types.intp(anyarr, anyarr, i8, f8, f8, f8))(_with_globals(_trough, g))
        sig = types.UniTuple(types.intp, 8)(anyarr, anyarr, i8, f8, f8, f8, f8, f8, f8, f8)
        return jit(sig)(_with_globals(trace_scan, g))
    except Exception:
        return None


def _with_globals(fn, g):
    """fn with its global names looked up in g (numba resolves a callee by its global name when
    it compiles the caller, so the compiled helpers are put there, not into this module)."""
    return types_.FunctionType(fn.__code__, g, fn.__name__, fn.__defaults__, fn.__closure__)


def measure_trace(t: Any, a: Any, *, t_request: float | None = None) -> dict[str, float]:
    """Every per-vehicle measure of one acceleration trace [m/s^2] on the grid t [s], keyed with its unit.

    For a trace of your own (a measured vehicle): `driveability_measures` plus ``peak_jerk_mps3``,
    ``peak_jerk_mps2_per_ms`` (the paper's convention: peak jerk times 1 ms), ``rms_jerk_mps3``
    and ``peak_abs_accel_mps2``, from the forward differences of the trace.
    """
    t, a, _ = check_trace(t, a)
    pj = peak_jerk(t, a)
    return {**driveability_measures(t, a, t_request=t_request), "peak_jerk_mps3": pj,
            "peak_jerk_mps2_per_ms": pj * 1e-3, "rms_jerk_mps3": rms_jerk(t, a), "peak_abs_accel_mps2": peak_abs_accel(t, a)}


__all__ += ["PAPER_MEASURES", "DRIVEABILITY_KEYS", "measure_trace", "driveability_measures", "measures_trusted",
            "weightings_needed"]
