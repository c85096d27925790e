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
`EvaluationError`. Times of events are linearly interpolated between samples.

Glossary of parameters
----------------------
threshold [m/s^2]
    Acceleration that counts as "responding" (0.5 m/s^2, the paper's value).
t_request [s]
    Time at which motion is requested (the lead starts): the origin of response time and bump.
    Default: the first sample.
dead_band [m/s^2]
    Size of a change of acceleration below which it is treated as numerical ripple, not as a
    new peak or a change of sign (default 0.05 m/s^2 for peaks, 0.1 m/s^2 for sign reversals,
    both well below what an occupant perceives, ~0.1-0.2 m/s^2).
window [s]
    How long after a peak a drop still counts as part of the same event (default 2 s: the
    half-period of the slowest lightly damped oscillation of the paper's loops, ~0.25 Hz, and
    short enough that the deliberate braking at the next stop sign, tens of seconds later, never
    enters a kick or stumble).

References
----------
[1] Wei, X., Rizzoni, G. et al., Objective metrics of fuel economy, performance and
    driveability - a review, SAE 2004-01-1338 (cited by the paper; not at hand).
[10, 13] Jauch, C. et al., EcoCAR 2 driveability modelling / control, E-COSM 2015, ACC 2016
    (cited by the paper; not at hand).
ISO 2631-1:1997, whole-body vibration (VDV, frequency weightings; see `profiles.comfort`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from profiles import comfort
from profiles.limits import COMFORT_ACCEL  # the paper's comfortable band, +-2.5 m/s^2

from .errors import EvaluationError

#: The paper's response threshold [m/s^2].
RESPONSE_THRESHOLD = 0.5
DEFAULT_PEAK_DEAD_BAND = 0.05
DEFAULT_SIGN_DEAD_BAND = 0.1
DEFAULT_WINDOW = 2.0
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
    if hit.size == 0:
        return math.inf, -1
    k = start + int(hit[0])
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
    tc, _ = _crossing_time(t, a, threshold, k0)
    return max(tc - t0, 0.0)


def first_peak(t: Any, a: Any, *, threshold: float = RESPONSE_THRESHOLD, dead_band: float = DEFAULT_PEAK_DEAD_BAND,
               t_request: float | None = None) -> tuple[float, float] | None:
    """The first peak of the acceleration rise: (time [s], value [m/s^2]), or None if no rise.

    Definition: scanning forward from the first time a reaches `threshold`, the first peak is the
    largest value reached before a first falls more than `dead_band` below its running maximum
    (or before the trace ends). The dead band keeps numerical ripple on a plateau from counting
    as a peak; a plateau followed by a fall has its peak at the plateau's first sample at the
    running maximum.
    """
    t, a, _ = check_trace(t, a)
    _, k0 = _request_index(t, t_request)
    _, kr = _crossing_time(t, a, threshold, k0)
    if kr < 0:
        return None
    seg = a[kr:]
    drop = np.maximum.accumulate(seg) - seg
    fall = np.flatnonzero(drop > dead_band)
    end = int(fall[0]) if fall.size else seg.size
    kp = kr + int(np.argmax(seg[:end]))
    return float(t[kp]), float(a[kp])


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
    peak = first_peak(t, a, threshold=threshold, dead_band=dead_band, t_request=t_request)
    if peak is None:
        return 0.0
    level = fraction * peak[1]
    a0 = float(np.interp(t0, t, a))
    tf, _ = _crossing_time(t, a, level, k0)
    if tf <= t0:
        return math.inf
    return float((level - a0) / (tf - t0))


def _drop_within(t: np.ndarray, a: np.ndarray, k: int, window: float) -> float:
    """a[k] minus the lowest a in [t[k], t[k] + window] [m/s^2]."""
    stop = int(np.searchsorted(t, t[k] + window + 1e-12, side="right"))
    return float(a[k] - a[k:stop].min())


def kick(t: Any, a: Any, *, window: float = DEFAULT_WINDOW) -> float:
    """Kick: the largest drop of acceleration after the vehicle reaches its maximum [m/s^2].

    The paper: "the maximum drop in the acceleration after the vehicle attains its maximum
    acceleration"; a too steep rise overshoots and then drops, so its kick is higher. Definition:

        kick = a_max - min { a(t) : t_max <= t <= t_max + window }

    where t_max is the last sample of the plateau at the global maximum a_max (samples within
    1e-6 m/s^2 of it, contiguous with the first maximum). The window (default 2 s, module notes)
    confines the drop to the event the maximum starts; without it the largest drop after the
    maximum of a stop-to-stop trip would always be the planned braking at the far stop sign,
    which says nothing about the kick.

    Returns
    -------
    float [m/s^2], >= 0.
    """
    t, a, _ = check_trace(t, a)
    _positive_window(window)
    km = int(np.argmax(a))
    below = np.flatnonzero(a[km:] < a[km] - 1e-6)
    ke = km + (int(below[0]) - 1 if below.size else a.size - km - 1)
    return float(a[km] - a[km:int(np.searchsorted(t, t[ke] + window + 1e-12, side="right"))].min())


def stumble(t: Any, a: Any, *, threshold: float = RESPONSE_THRESHOLD, dead_band: float = DEFAULT_PEAK_DEAD_BAND,
            window: float = DEFAULT_WINDOW, t_request: float | None = None) -> float:
    """Stumble: the drop of acceleration right after torque is first requested [m/s^2].

    The paper: "the drop in the acceleration when the torque is requested from the vehicle",
    which "will also capture the behaviour when the acceleration shuffles between positive and
    negative values"; it is highest for the first vehicle, which "makes an instant start".
    Definition: the drop from the first peak of the rise (`first_peak`) to the lowest
    acceleration within `window` seconds after it:

        stumble = a_p - min { a(t) : t_p <= t <= t_p + window }.

    A drop that carries the acceleration below zero (a shuffle into braking) is part of the
    drop, so the shuffling the paper mentions enlarges the stumble; the number of sign
    reversals is counted separately by `sign_reversals`. When the first peak is also the global
    maximum (a single-peaked rise) stumble and `kick` coincide; they differ when the first peak
    is followed by a dip and a higher second rise (a hesitation).

    Returns
    -------
    float [m/s^2], >= 0; 0 when the trace never reaches `threshold`.
    """
    t, a, _ = check_trace(t, a)
    _positive_window(window)
    peak = first_peak(t, a, threshold=threshold, dead_band=dead_band, t_request=t_request)
    if peak is None:
        return 0.0
    kp = int(np.searchsorted(t, peak[0] - 1e-12))
    return _drop_within(t, a, kp, window)


def sign_reversals(a: Any, *, dead_band: float = DEFAULT_SIGN_DEAD_BAND) -> int:
    """Number of reversals of the acceleration's sign beyond +-dead_band (shuffle count).

    Counts the changes between a > +dead_band and a < -dead_band, ignoring excursions inside
    the dead band. One stop-to-stop trip has one intended reversal (accelerate, then brake);
    each further reversal is an oscillation the occupant feels as shuffle.
    """
    _, arr, _ = check_trace(np.arange(np.size(a), dtype=float), a)
    sign = np.sign(arr) * (np.abs(arr) > dead_band)
    sign = sign[sign != 0]
    return int(np.count_nonzero(np.diff(sign))) if sign.size > 1 else 0


def _positive_window(window: float) -> None:
    if not (isinstance(window, (int, float)) and math.isfinite(window) and window > 0):
        raise EvaluationError(f"window: must be a finite number > 0 s, got {window!r}")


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
    moving = s > moving_speed
    if not np.any(moving):
        return math.inf
    return float((g[moving] / s[moving]).min())


__all__ = ["RESPONSE_THRESHOLD", "COMFORT_ACCEL", "check_trace", "response_time", "first_peak", "initial_bump",
           "kick", "stumble", "sign_reversals", "peak_jerk", "rms_jerk", "vdv", "rms_weighted_accel", "peak_abs_accel",
           "time_outside", "min_gap", "min_time_gap"]


# ---------------------------------------------------------------------------------------- one table row
#: The paper's six measures, in the order of its spider plots, keyed with their units.
PAPER_MEASURES = ("response_time_s", "initial_bump_mps3", "kick_mps2", "stumble_mps2", "peak_jerk_mps3", "vdv_mps175")


def driveability_measures(t: Any, a: Any, *, t_request: float | None = None) -> dict[str, float]:
    """The measures of one acceleration trace that only driveability needs, keyed with their units.

    ``response_time_s``, ``initial_bump_mps3``, ``kick_mps2``, ``stumble_mps2``, ``vdv_mps175``
    (the paper's six but jerk), ``rms_weighted_accel_mps2`` (ISO 2631-1 Wd),
    ``time_outside_comfort_s`` (|a| > 2.5 m/s^2) and ``sign_reversals``. Peak jerk and the other
    kinematic numbers of a simulated vehicle come from its `platoon.simulate` summary
    (`evaluation.compare.evaluate`), so that one definition serves both.
    """
    t, a, _ = check_trace(t, a)
    return {
        "response_time_s": response_time(t, a, t_request=t_request),
        "initial_bump_mps3": initial_bump(t, a, t_request=t_request),
        "kick_mps2": kick(t, a),
        "stumble_mps2": stumble(t, a, t_request=t_request),
        "vdv_mps175": vdv(t, a),
        "rms_weighted_accel_mps2": rms_weighted_accel(t, a),
        "time_outside_comfort_s": time_outside(t, a),
        "sign_reversals": sign_reversals(a),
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


__all__ += ["PAPER_MEASURES", "measure_trace", "driveability_measures"]
