"""The input side of `evaluation.driveability`: the measures' constants, the validation of a
trace (`check_trace`) and the level crossings, request index and plateaus every measure shares.

Units: t [s], a [m/s^2]; a crossing is linearly interpolated between samples (module notes of
`evaluation.driveability`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .errors import EvaluationError

#: The paper's response threshold [m/s^2].
RESPONSE_THRESHOLD = 0.5
DEFAULT_PEAK_DEAD_BAND = 0.05
DEFAULT_SIGN_DEAD_BAND = 0.1
#: The longest stay at rest [s] that ends a kick or stumble event: the event ends once the
#: acceleration has stayed in the rest band for as long as its rise took, but at most this long
#: (`evaluation.driveability` module notes, "Kick and stumble").
EVENT_REST_MAX = 5.0
#: A rise that never reaches the response threshold starts where a first reaches this [m/s^2],
#: the rest band's edge (`evaluation.driveability.first_peak`): so a gentle lead's followers keep
#: a first peak, and their bump and stumble do not drop to 0 as the lead's peak acceleration
#: falls below the threshold (module notes, "A rise below the threshold").
RISE_FLOOR = DEFAULT_SIGN_DEAD_BAND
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


def _plateau_start(seg: np.ndarray, value: float) -> int:
    """Index of the first sample of `seg` within `PLATEAU_TOLERANCE` of `value` (a plateau at its start)."""
    return int(np.flatnonzero(np.abs(seg - value) <= PLATEAU_TOLERANCE)[0])


def _check_max_rest(max_rest: float) -> None:
    if not (isinstance(max_rest, (int, float)) and not isinstance(max_rest, bool) and max_rest > 0):
        raise EvaluationError(f"max_rest: must be a number of seconds > 0 (inf: no limit), got {max_rest!r}")


def _check_band(name: str, value: float, *, allow_zero: bool = False) -> None:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if not ok or value < 0 or (value == 0 and not allow_zero):
        raise EvaluationError(f"{name}: must be a finite number {'>=' if allow_zero else '>'} 0 m/s^2, got {value!r}")


__all__ = ["RESPONSE_THRESHOLD", "DEFAULT_PEAK_DEAD_BAND", "DEFAULT_SIGN_DEAD_BAND", "RISE_FLOOR", "EVENT_REST_MAX",
           "PLATEAU_TOLERANCE", "MOVING_SPEED",
           "check_trace"]
