"""Comfort and convoy measures of `evaluation.driveability`: jerk, VDV (eq. 4 of the paper),
ISO 2631-1 weighted r.m.s., peak |a|, time outside the comfort band, min gap and min time gap.

Each validates its trace (`evaluation._traces.check_trace`) and defers to `profiles.comfort`
for the signal processing, so that a measure here and the same number in a table row
(`driveability.measures_trusted`) are one implementation.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from profiles import comfort
from profiles.limits import COMFORT_ACCEL  # the paper's comfortable band, +-2.5 m/s^2

from . import _scans as scans
from .errors import EvaluationError
from ._traces import MOVING_SPEED, check_trace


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
    return comfort.rms(comfort.weighted(a, dt, weighting))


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
    kernel = scans._gap_kernel()
    if kernel is not None and g.ndim == 1:
        return float(kernel(g, s, float(moving_speed)))
    moving = s > moving_speed
    if not np.any(moving):
        return math.inf
    return float((g[moving] / s[moving]).min())


__all__ = ["peak_jerk", "rms_jerk", "vdv", "rms_weighted_accel", "peak_abs_accel", "time_outside", "min_gap",
           "min_time_gap"]
