"""When a vehicle is at rest, and so when it arrives: one definition for the whole toolkit.

A vehicle is **at rest** at a sample when its speed and its acceleration are both negligible:
|v| <= `REST_SPEED` (1 cm/s, 0.036 km/h) and |a| <= `REST_ACCEL` (0.01 m/s^2, a tenth of
what an occupant perceives). It **arrives** at the first sample after which it stays at rest to
the end of the trace (`arrival_time`); the travel time of a lead profile
(`VelocityProfile.travel_time`), the arrival of every simulated vehicle (`platoon.simulate`
summaries) and the evaluation rows all use this function.

Why two numbers: the linear convoy model brings a follower to rest asymptotically (it creeps at
millimetres per second for tens of seconds), so a speed threshold must be well above numerical
zero; a smooth lead profile such as the paper's cubic reaches rest with its speed falling as the
square of the time left (below 1 cm/s for its last 0.2 s), so speed alone would end it early.
Requiring the acceleration to be small as well moves the cubic's arrival by 19 ms only, and
leaves the ramp's and step's, which stop with an acceleration jump, exact.
"""

from __future__ import annotations

import numpy as np

#: Largest |speed| [m/s] of a vehicle at rest.
REST_SPEED = 1e-2
#: Largest |acceleration| [m/s^2] of a vehicle at rest.
REST_ACCEL = 1e-2

#: Samples examined per step of the backward search (a stopped convoy rests over a long tail).
_CHUNK = 1 << 14


def last_moving(v: np.ndarray, a: np.ndarray) -> int:
    """Index of the last sample that is not at rest (module notes), -1 if every sample is."""
    hi = v.size
    while hi > 0:
        lo = max(0, hi - _CHUNK)
        vs, acc = v[lo:hi], a[lo:hi]
        idx = np.flatnonzero((np.abs(vs) > REST_SPEED) | (np.abs(acc) > REST_ACCEL))
        if idx.size:
            return lo + int(idx[-1])
        hi = lo
    return -1


def arrival_time(t: np.ndarray, v: np.ndarray, a: np.ndarray) -> float | None:
    """Time [s] of the first sample after which the vehicle stays at rest to the end.

    0.0 when it never moves; None when it is not at rest at the last sample (still moving, or a
    trace that ends in motion such as a drive-cycle window).
    """
    last = last_moving(np.asarray(v), np.asarray(a))
    if last == v.size - 1:
        return None
    return 0.0 if last < 0 else float(t[last + 1])


__all__ = ["REST_SPEED", "REST_ACCEL", "last_moving", "arrival_time"]
