"""When a vehicle is at rest, and so when it arrives: one definition for the whole toolkit.

A vehicle is **at rest** at a sample when its motion has settled: its speed, acceleration and
jerk are all negligible, |v| <= `REST_SPEED` (1 cm/s, 0.036 km/h), |a| <= `REST_ACCEL`
(0.01 m/s^2, a tenth of what an occupant perceives) and |j| <= `REST_JERK` (0.01 m/s^3), jerk
being the forward difference of acceleration. It **arrives** at the first sample after which it
stays at rest to the end of the trace (`arrival_time`). The travel time of a lead profile
(`VelocityProfile.travel_time`), the arrival of every simulated vehicle (`platoon.simulate`
summaries) and so the evaluation rows all use this function.

Why three numbers: the linear convoy model brings a follower to rest asymptotically (it creeps
and rings at millimetres per second for tens of seconds), so the thresholds must be well above
numerical zero, or the arrival would measure the creep. A planned stop, on the other hand, ends
with a deliberate braking phase: the paper's cubic profile reaches rest with its speed falling as
the square of the time left (below 1 cm/s for its last 0.2 s) and its acceleration linearly, but
its jerk stays at 6 v / T_f^2 (0.51 m/s^3) until the stop, and a jerk-limited optimal profile
brakes at its jerk limit to the end. A vehicle still braking that hard is not at rest: with the
jerk condition every planned stop whose final jerk exceeds 0.01 m/s^3 (step, ramp, the cubic
with falls up to about 100 s, optimal profiles) arrives at its exact stop, to the sample. The
price is paid by followers that ring down: their jerk (about omega times their acceleration)
can outlast the speed and acceleration conditions, so their arrival is where the ringing, not
only the creep, has died away (fig05's vehicle 1: speed below 1 cm/s from 63.3 s, acceleration
below 0.01 m/s^2 from 65.3 s, jerk from 66.3 s, its arrival).
Arrival times are rounded to 1e-9 s, so that a grid time k dt prints as it reads.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

#: Largest |speed| [m/s] of a vehicle at rest.
REST_SPEED = 1e-2
#: Largest |acceleration| [m/s^2] of a vehicle at rest.
REST_ACCEL = 1e-2
#: Largest |jerk| [m/s^3] of a vehicle at rest.
REST_JERK = 1e-2

#: Samples examined per step of the backward search (a stopped convoy rests over a long tail).
_CHUNK = 1 << 14


def last_moving(v: np.ndarray, a: np.ndarray, dt: float, a_next: float | None = None) -> int:
    """Index of the last sample that is not at rest (module notes), -1 if every sample is.

    v [m/s] and a [m/s^2] on a uniform grid of step dt [s]; ``a_next`` [m/s^2], the acceleration
    one step past the last sample, gives the last sample's jerk (without it, that sample's jerk
    is taken as 0). Scanned backwards from the end, stopping at the first moving sample: compiled
    (`last_moving_steps`) where numba is available, else NumPy in chunks; the same index.
    """
    kernel = _rest_kernel()
    v, a = np.asarray(v, dtype=np.float64), np.asarray(a, dtype=np.float64)
    if kernel is not None and v.ndim == 1 and a.shape == v.shape:
        return int(kernel(v, a, REST_JERK * dt, 0.0 if a_next is None else float(a_next), a_next is not None,
                          REST_SPEED, REST_ACCEL))
    return _last_moving_numpy(v, a, dt, a_next)


def _last_moving_numpy(v: np.ndarray, a: np.ndarray, dt: float, a_next: float | None) -> int:
    """`last_moving` in NumPy, chunk by chunk from the end (a stopped convoy rests over a long tail)."""
    n = v.size
    jump = REST_JERK * dt  # |a[k+1] - a[k]| of a vehicle at rest
    if a_next is not None and n and (abs(v[-1]) > REST_SPEED or abs(a[-1]) > REST_ACCEL
                                     or abs(a_next - a[-1]) > jump):
        return n - 1
    hi = n
    while hi > 0:
        lo = max(0, hi - _CHUNK)
        vs, acc = v[lo:hi], a[lo:min(hi + 1, n)]
        moving = (np.abs(vs) > REST_SPEED) | (np.abs(acc[:hi - lo]) > REST_ACCEL)
        moving[:acc.size - 1] |= np.abs(np.diff(acc)) > jump
        idx = np.flatnonzero(moving)
        if idx.size:
            return lo + int(idx[-1])
        hi = lo
    return -1


def last_moving_steps(v, a, jump, a_next, has_next, rest_speed, rest_accel):
    """`last_moving` as one backward loop that stops at the first moving sample (numba kernel):
    |v| > rest_speed [m/s], |a| > rest_accel [m/s^2] or |a[k+1] - a[k]| > jump [m/s^2 a step],
    the last sample's jerk from a_next [m/s^2] when has_next (else taken as 0)."""
    n = v.shape[0]
    if n == 0:
        return -1
    k = n - 1
    if abs(v[k]) > rest_speed or abs(a[k]) > rest_accel or (has_next and abs(a_next - a[k]) > jump):
        return k
    for k in range(n - 2, -1, -1):
        if abs(v[k]) > rest_speed or abs(a[k]) > rest_accel or abs(a[k + 1] - a[k]) > jump:
            return k
    return -1


@lru_cache(maxsize=1)
def _rest_kernel():
    """`last_moving_steps` compiled by numba (`profiles._jit.jit_kernel`), or None: `last_moving`
    then scans in NumPy."""
    from ._jit import jit_kernel

    def signature(types):
        f8 = types.float64
        arr = types.Array(f8, 1, "A", readonly=True)
        return types.int64(arr, arr, f8, f8, types.boolean, f8, f8)

    return jit_kernel(last_moving_steps, signature)[0]


def arrival_time(t: np.ndarray, v: np.ndarray, a: np.ndarray, a_next: float | None = None) -> float | None:
    """Time [s] of the first sample after which the vehicle stays at rest to the end.

    t [s] uniform, v [m/s], a [m/s^2]; ``a_next`` as in `last_moving`. 0.0 when it never moves;
    None when it is not at rest at the last sample (still moving, or a trace that ends in motion
    such as a drive-cycle window).
    """
    t, v, a = np.asarray(t), np.asarray(v), np.asarray(a)
    if t.size == 0:
        return None
    return arrival_after(t, last_moving(v, a, grid_step(t), a_next))


def grid_step(t: np.ndarray) -> float:
    """The step [s] of a uniform grid t [s] as `arrival_time` takes it ((t[-1] - t[0]) / (n - 1);
    1 s for a single sample): a compiled scan that finds the last moving sample itself
    (`platoon.response`) uses the same jerk threshold, REST_JERK times this step, to the bit."""
    return float(t[-1] - t[0]) / (t.size - 1) if t.size > 1 else 1.0


def arrival_after(t: np.ndarray, last: int) -> float | None:
    """The arrival time [s] on the grid t [s] of a trace whose last sample not at rest is `last`
    (`last_moving`): None when that is the last sample, 0.0 when there is none (-1), else the
    next sample's time, rounded to 1e-9 s (module notes)."""
    if last == t.size - 1:
        return None
    return 0.0 if last < 0 else round(float(t[last + 1]), 9)


__all__ = ["REST_SPEED", "REST_ACCEL", "REST_JERK", "last_moving", "arrival_time", "arrival_after", "grid_step"]
