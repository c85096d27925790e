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
`evaluation.compare.evaluate`): one compiled pass over every sample filters the trace by the band
and by Wd without storing it, sums what the VDV and the weighted r.m.s. need, and counts the
samples outside the comfort band and the sign reversals (`profiles.comfort.trace_pass`); the
index scans that stop early (crossings, first peak, troughs, event end) run in another compiled
function (`evaluation._scans.trace_scan`). Both are tested equal to the NumPy code of the functions
below bit for bit; without numba that NumPy code runs. The comfort and convoy measures live in
`evaluation._comfort_measures`, the validation and crossings in `evaluation._traces`, all
importable from here.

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

A rise below the threshold
--------------------------
The first peak (behind the bump and the stumble) is looked for from the first sample that
reaches the response threshold, 0.5 m/s^2, which keeps ripple before the rise out of it. A lead
gentle enough never brings a vehicle there: behind fig16's convoy the jerk-optimal lead of
720 m (0.51 m/s^2 at its peak at 90 s) takes vehicle 1 past 0.5 m/s^2 at 91 s and not at 92 s.
Such a rise used to have no peak, so its stumble fell from 0.54 m/s^2 (91 s) to 0 (92 s) and
its bump from 0.034 m/s^3 to 0: its score jumped from 6.308 to 6.467 (the worst vehicle's from
6.306 to 6.460). The rise of a trace that never reaches the threshold now starts where it
first reaches `RISE_FLOOR` = 0.1 m/s^2, the rest band's edge (stumble 0.53 m/s^2, bump 0.033
m/s^3 and score 6.318 at 92 s; the worst vehicle's 6.297 -> 6.307). That continues the
threshold's rise where the trace climbs from 0.1 m/s^2 to its peak without dipping by more
than the dead band on the way; a rise that dips there still has an earlier first peak below
the threshold than above it. Its response time stays infinite (it never responds in the
paper's sense) and scores 0, as response times above the limit's worst already do. A trace
that never reaches 0.1 m/s^2 has no rise: bump and stumble 0.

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
before the peak to the peak (measured: 0.8-7.0 s), but at most `EVENT_REST_MAX` = 5 s. An
oscillation passes through the rest band in a fraction of that (at most 0.20 of it in the
table, 0.74 s at most; the longest stay at rest before a trough is fig09 vehicle 1's 3.9 s,
on its way down to the cruise), while the cruise before the stop-sign braking lasts tens of
seconds (fig09 vehicle 1: the event ends at 20.4 s, the lead brakes at 46.75 s; its stumble is
1.71 m/s^2, the drop to the cruise). The cap is for slow leads, whose rise outlasts their
cruise: behind fig16's convoy the jerk-optimal lead of 79.4 s rises for 12.3 s and cruises for
11.2 s, and without the cap the first three vehicles' kicks jumped from 0.74-0.78 m/s^2
(77.85 s) to 1.34 m/s^2 (the far stop's braking counted, their kick scores 8.5 -> 7.3); with
it they fall smoothly with the travel time (vehicle 1: 0.70 at 77.85 s, 0.67 at 79.4 s, 0.56
at 90 s; the slow leads' stays at rest before a trough, up to 1.3 s, stay below it). Limits
of the rule: a trip that brakes without cruising (no stretch at rest as long as the cap) has
its braking counted; in a drive cycle (US06)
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

import math
from typing import Any

import numpy as np

from profiles import comfort
from profiles.limits import COMFORT_ACCEL  # the paper's comfortable band, +-2.5 m/s^2

from . import _scans as scans
from ._comfort_measures import (_min_time_gap, _time_outside, min_gap, min_time_gap, peak_abs_accel, peak_jerk,  # noqa: F401
                               rms_jerk, rms_weighted_accel, time_outside, vdv)
from .errors import EvaluationError
from ._scans import _gap_kernel, _scan_kernel, time_gap_scan, trace_scan  # noqa: F401  (their home: evaluation._scans)
from ._traces import (DEFAULT_PEAK_DEAD_BAND, DEFAULT_SIGN_DEAD_BAND, EVENT_REST_MAX, MOVING_SPEED, PLATEAU_TOLERANCE,  # noqa: F401
                     RESPONSE_THRESHOLD, RISE_FLOOR, _check_band, _check_max_rest, _crossing_at, _crossing_time, _plateau_start, _request_index,
                     check_trace)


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


def _peak_index(t: np.ndarray, a: np.ndarray, threshold: float, dead_band: float, k0: int) -> int:
    """Sample index of the first peak of the rise at or after sample k0, or -1 (see `first_peak`)."""
    _check_band("dead_band", dead_band)
    _, kr = _crossing_time(t, a, threshold, k0)
    if kr < 0 and RISE_FLOOR < threshold:  # a rise below the threshold (module notes)
        _, kr = _crossing_time(t, a, RISE_FLOOR, k0)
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
    `threshold` [m/s^2] (where it never does, the first where a reaches `RISE_FLOOR`, 0.1
    m/s^2: a gentle rise still has a peak) and ends at the first sample where a has fallen more
    than `dead_band` [m/s^2] below its running maximum (or at the end of the trace). The peak is
    the first sample of the rise within `PLATEAU_TOLERANCE` (1e-6 m/s^2) of the rise's largest
    a, so a plateau counts as one peak at its start: a flat top and the same top tilted by 1e-9
    m/s^2 per second (either way) have the same peak, at the start of the top, with values equal
    to 1e-6 m/s^2. A top with ripple below the dead band peaks at its highest crest, within the
    ripple of the flat top's value. A rise that approaches its level asymptotically peaks where
    it comes within the tolerance of its largest value.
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
        0 when the trace has no rise (never reaches `RISE_FLOOR`); ``inf`` when the first peak is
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


def _event_end(t: np.ndarray, a: np.ndarray, kp: int, rest_band: float, max_rest: float = EVENT_REST_MAX) -> int:
    """End (exclusive sample index) of the acceleration event whose peak is sample kp.

    The event ends once a has stayed at rest, |a| <= rest_band [m/s^2], for as long as its rise
    took (from the last sample at rest before kp, or the first sample, to kp) but at most
    max_rest [s]; or with the trace.
    """
    _check_band("rest_band", rest_band, allow_zero=True)
    _check_max_rest(max_rest)
    at_rest = np.abs(a) <= rest_band
    before = np.flatnonzero(at_rest[:kp + 1])
    need = min(float(t[kp] - t[int(before[-1]) if before.size else 0]), max_rest)
    eps = 1e-9 * max(need, 1.0)
    edges = np.flatnonzero(np.diff(np.concatenate(([0], at_rest[kp:].astype(np.int8), [0]))))
    starts, stops = kp + edges[::2], kp + edges[1::2]          # stretches at rest: [start, stop)
    long_enough = np.flatnonzero(t[stops - 1] - t[starts] >= need - eps)
    if not long_enough.size:
        return int(a.size)
    ks = int(starts[long_enough[0]])
    return int(np.searchsorted(t, t[ks] + need - eps)) + 1


def _trough_index(t: np.ndarray, a: np.ndarray, kp: int, dead_band: float, rest_band: float,
                  max_rest: float = EVENT_REST_MAX) -> int:
    """Sample index of the first trough after the peak at sample kp (see `first_trough`)."""
    _check_band("dead_band", dead_band)
    seg = a[kp:_event_end(t, a, kp, rest_band, max_rest)]
    rises = np.flatnonzero(seg - np.minimum.accumulate(seg) > dead_band)
    fall = seg[:int(rises[0]) if rises.size else seg.size]
    return kp + _plateau_start(fall, float(fall.min()))


def first_trough(t: Any, a: Any, t_peak: float, *, dead_band: float = DEFAULT_PEAK_DEAD_BAND,
                 rest_band: float = DEFAULT_SIGN_DEAD_BAND, max_rest: float = EVENT_REST_MAX) -> tuple[float, float]:
    """The first trough after a peak at `t_peak` [s]: (time [s], value [m/s^2]).

    Definition (module notes, "Kick and stumble"): scanning forward from the peak, the trough is
    the lowest a before a first rises more than `dead_band` [m/s^2] above its running minimum.
    The scan also stops at the end of the trace and at the end of the event: once a has stayed at
    rest, |a| <= `rest_band` [m/s^2], for as long as the event's rise took (from the last sample
    at rest before the peak to the peak), but at most `max_rest` [s] (default `EVENT_REST_MAX`,
    5 s; ``inf``: as long as the rise). A flat bottom counts as one trough at its start
    (`PLATEAU_TOLERANCE`).
    """
    t, a, _ = check_trace(t, a)
    if not (isinstance(t_peak, (int, float)) and t[0] <= t_peak <= t[-1]):
        raise EvaluationError(f"t_peak: must lie in the trace [{t[0]:g}, {t[-1]:g}] s, got {t_peak!r}")
    kp = min(int(np.searchsorted(t, t_peak - 1e-9 * max(1.0, abs(t_peak)))), t.size - 1)
    kt = _trough_index(t, a, kp, dead_band, rest_band, max_rest)
    return float(t[kt]), float(a[kt])


def kick(t: Any, a: Any, *, dead_band: float = DEFAULT_PEAK_DEAD_BAND, rest_band: float = DEFAULT_SIGN_DEAD_BAND,
         max_rest: float = EVENT_REST_MAX) -> float:
    """Kick: the drop of acceleration from the vehicle's maximum to the first trough after it [m/s^2].

    The paper: "the maximum drop in the acceleration after the vehicle attains its maximum
    acceleration"; a too steep rise overshoots and then drops, so its kick is higher. Definition:

        kick = a_max - a_trough

    where a_max is the global maximum of the trace, taken at the start of its plateau (the first
    sample within `PLATEAU_TOLERANCE` of it, as in `first_peak`), and a_trough the first trough
    after it (`first_trough`: the lowest a before a rises again by more than `dead_band`
    [m/s^2], before the event ends at rest (|a| <= `rest_band` [m/s^2] for as long as the rise
    took, at most `max_rest` [s]) or the trace ends). Ending the drop at the first trough keeps
    the planned braking at the far stop sign, and in a drive cycle the cycle's later
    decelerations, out of the kick (module notes).

    Returns
    -------
    float [m/s^2], >= 0.
    """
    t, a, _ = check_trace(t, a)
    return _kick(t, a, dead_band, rest_band, max_rest)


def _kick(t: np.ndarray, a: np.ndarray, dead_band: float, rest_band: float, max_rest: float = EVENT_REST_MAX) -> float:
    """`kick` of a validated trace."""
    km = _plateau_start(a, float(a.max()))
    return float(a[km] - a[_trough_index(t, a, km, dead_band, rest_band, max_rest)])


def stumble(t: Any, a: Any, *, threshold: float = RESPONSE_THRESHOLD, dead_band: float = DEFAULT_PEAK_DEAD_BAND,
            rest_band: float = DEFAULT_SIGN_DEAD_BAND, max_rest: float = EVENT_REST_MAX,
            t_request: float | None = None) -> float:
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
    float [m/s^2], >= 0; 0 when the trace has no rise (`first_peak`: it never reaches `RISE_FLOOR`).
    """
    t, a, _ = check_trace(t, a)
    _, k0 = _request_index(t, t_request)
    return _stumble(t, a, _peak_index(t, a, threshold, dead_band, k0), dead_band, rest_band, max_rest)


def _stumble(t: np.ndarray, a: np.ndarray, kp: int, dead_band: float, rest_band: float,
             max_rest: float = EVENT_REST_MAX) -> float:
    """`stumble` of a validated trace whose first peak is sample kp (-1: none)."""
    if kp < 0:
        return 0.0
    return float(a[kp] - a[_trough_index(t, a, kp, dead_band, rest_band, max_rest)])


def sign_reversals(a: Any, *, dead_band: float = DEFAULT_SIGN_DEAD_BAND) -> int:
    """Number of reversals of the acceleration's sign beyond +-dead_band (shuffle count).

    Counts the changes between a > +dead_band and a < -dead_band, ignoring excursions inside
    the dead band. One stop-to-stop trip has one intended reversal (accelerate, then brake);
    each further reversal is an oscillation the occupant feels as shuffle.
    """
    _, arr, _ = check_trace(np.arange(np.size(a), dtype=float), a)
    return _sign_reversals(arr, dead_band)


def _sign_reversals(arr: np.ndarray, dead_band: float) -> int:
    """`sign_reversals` of a validated trace (`profiles.comfort.sign_changes`, whose compiled
    twin runs in `trace_pass`)."""
    return comfort.sign_changes(arr, dead_band)


__all__ = ["RESPONSE_THRESHOLD", "PLATEAU_TOLERANCE", "EVENT_REST_MAX", "RISE_FLOOR", "COMFORT_ACCEL", "MOVING_SPEED", "check_trace", "response_time", "first_peak",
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
    None where the grid is too coarse), e.g. for several vehicles in one call. Otherwise
    `profiles.comfort.trace_pass` filters, sums and counts in one pass; the VDV and the weighted
    r.m.s. are then eq. (4) and ISO 2631-1 eq. (1) of sums taken in sample order (the last bits
    of `comfort.dose` and `comfort.rms`, which sum in that order too).
    """
    band_ok, wd_ok = weightings_needed(dt)
    first, second = ("band" if band_ok else None), ("wd" if wd_ok else None)
    if weighted is None:  # filtered, summed and counted in one pass, the filtered traces never stored
        tp = comfort.trace_pass(a, dt, first, second, COMFORT_ACCEL, DEFAULT_SIGN_DEAD_BAND)
    else:
        tp = comfort.trace_pass(a, dt, None, None, COMFORT_ACCEL, DEFAULT_SIGN_DEAD_BAND)._replace(
            dose_sum=comfort.power_sums(weighted[0])[0] if band_ok else None,
            square_sum=comfort.power_sums(weighted[1])[1] if wd_ok else None)
    scan = scans._scan_kernel()
    if scan is None:  # numba missing: the measure functions' own NumPy code
        kp = _peak_index(t, a, RESPONSE_THRESHOLD, DEFAULT_PEAK_DEAD_BAND, k0)
        response, bump = _response_time(t, a, RESPONSE_THRESHOLD, t0, k0), _initial_bump(t, a, t0, k0, kp, 0.9)
        kick_, stumble_ = _kick(t, a, DEFAULT_PEAK_DEAD_BAND, DEFAULT_SIGN_DEAD_BAND), \
            _stumble(t, a, kp, DEFAULT_PEAK_DEAD_BAND, DEFAULT_SIGN_DEAD_BAND)
    else:
        kr, kp, kb, km, kt_max, kt_peak = scan(t, a, k0, tp.peak, RESPONSE_THRESHOLD, RISE_FLOOR, DEFAULT_PEAK_DEAD_BAND,
                                               DEFAULT_SIGN_DEAD_BAND, EVENT_REST_MAX, PLATEAU_TOLERANCE, 0.9)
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
    return {
        "response_time_s": response,
        "initial_bump_mps3": bump,
        "kick_mps2": kick_,
        "stumble_mps2": stumble_,
        "vdv_mps175": comfort.dose_of_sum(tp.dose_sum, dt) if band_ok else None,
        "rms_weighted_accel_mps2": comfort.rms_of_sum(tp.square_sum, a.size) if wd_ok else None,
        "time_outside_comfort_s": float(tp.outside * dt),  # `_time_outside`'s product
        "sign_reversals": tp.sign_changes,
    }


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
