"""Minimum travel time of a rest-to-rest motion, in closed form (ruckig is the oracle in the tests).

Problem: from rest at 0 to rest at D [m] under 0 <= v <= V_max [m/s], -d <= a <= a_max [m/s^2]
and, optionally, |j| <= J [m/s^3]. The time-optimal motion (the rest-to-rest case of the
seven-phase profile of Kroeger 2010 / Berscheid & Kroeger 2021, "ruckig") rises to a peak speed
V_p, cruises there if V_p = V_max, and falls back to rest; each change of speed is as fast as the
limits allow::

    rise 0 -> V under (a, J):  V >= a^2/J:  +J for a/J, a for V/a - a/J, -J for a/J   (T = V/a + a/J)
                               V <  a^2/J:  +J for sqrt(V/J), -J for sqrt(V/J)        (T = 2 sqrt(V/J))
                               no J:        a for V/a                                 (T = V/a)

The acceleration of a rise is symmetric in time, so it covers V T_rise / 2. The distance of the
rise and fall to V, s(V) = V (T_rise(V) + T_fall(V)) / 2, is continuous and strictly increasing;
if s(V_max) <= D the motion cruises for (D - s(V_max)) / V_max, else V_p solves s(V_p) = D. In
u = sqrt(V) each branch of s is a polynomial of degree <= 4 with non-negative coefficients,
solved by Newton's method safeguarded by bisection on the branch's bracket, to rounding.
Without a jerk limit the result is the trapezoid (or triangle) T = D/V + V/(2a) + V/(2d).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .limits import ProfileLimits

#: Phase jerks of the seven phases, in units of J: rise (+, 0, -), cruise (0), fall (-, 0, +).
PHASE_SIGNS = (1.0, 0.0, -1.0, 0.0, -1.0, 0.0, 1.0)


@dataclass(frozen=True, eq=False)
class TimeOptimal:
    """The time-optimal rest-to-rest motion.

    ``travel_time`` [s]; ``durations`` [s] of the seven phases of the module notes (some zero);
    ``jerks`` [m/s^3] of the phases (``None`` without a jerk limit: the acceleration jumps);
    ``peak_speed`` [m/s]; ``distance`` [m]; ``limits``.
    """

    travel_time: float
    durations: np.ndarray
    jerks: np.ndarray | None
    peak_speed: float
    distance: float
    limits: ProfileLimits

    def breakpoints(self, rel: float = 1e-9) -> np.ndarray:
        """Phase boundaries [s] from 0 to T, phases shorter than rel x T left out."""
        d = self.durations[self.durations > rel * self.travel_time]
        b = np.concatenate(([0.0], np.cumsum(d)))
        b[-1] = self.travel_time
        return b


def _rise(v: float, acc: float, jerk: float | None) -> tuple[float, float]:
    """(jerk phase, constant-acceleration phase) [s] of the fastest change of speed by v [m/s]."""
    if jerk is None:
        return 0.0, v / acc
    if v * jerk >= acc * acc:
        return acc / jerk, v / acc - acc / jerk
    return math.sqrt(v / jerk), 0.0


def _distance(v: float, lim: ProfileLimits) -> float:
    """s(v) of the module notes [m]."""
    ra, ca = _rise(v, lim.max_accel, lim.max_jerk)
    rd, cd = _rise(v, lim.max_decel, lim.max_jerk)
    return v * (2 * ra + ca + 2 * rd + cd) / 2


def _poly(lim: ProfileLimits, u: float) -> tuple[float, float]:
    """s(u^2) and ds/du on the branch that holds at speed u^2 (module notes)."""
    J = lim.max_jerk
    s, ds = 0.0, 0.0
    for acc in (lim.max_accel, lim.max_decel):
        if J is None or u * u * J >= acc * acc:  # T_side = u^2/acc + acc/J: s_side = u^4/(2 acc) + u^2 acc/(2 J)
            k = 0.0 if J is None else acc / J
            s += u**4 / (2 * acc) + u * u * k / 2
            ds += 2 * u**3 / acc + u * k
        else:  # T_side = 2 u / sqrt(J): s_side = u^3 / sqrt(J)
            s += u**3 / math.sqrt(J)
            ds += 3 * u * u / math.sqrt(J)
    return s, ds


def _peak_speed(distance: float, lim: ProfileLimits) -> float:
    """V_p solving s(V_p) = distance below V_max (Newton in u = sqrt(V), bisection-safeguarded)."""
    J = lim.max_jerk
    knots = sorted({0.0, lim.max_speed} | ({a * a / J for a in (lim.max_accel, lim.max_decel)} if J else set()))
    knots = [k for k in knots if k <= lim.max_speed]
    lo, hi = 0.0, math.sqrt(lim.max_speed)
    for k in knots[1:]:  # the branch holding the root: s is increasing, so the first knot past it
        if _distance(k, lim) >= distance:
            hi = math.sqrt(k)
            break
        lo = math.sqrt(k)
    u = hi
    for _ in range(200):
        s, ds = _poly(lim, u)
        f = s - distance
        if f > 0:
            hi = u
        else:
            lo = u
        step = u - f / ds if ds > 0 else 0.5 * (lo + hi)
        nxt = step if lo < step < hi else 0.5 * (lo + hi)
        if nxt == u or hi - lo <= 4 * math.ulp(hi):
            break
        u = nxt
    return u * u


def time_optimal(distance: float, limits: ProfileLimits) -> TimeOptimal:
    """The time-optimal rest-to-rest motion over `distance` [m] under `limits` (module notes).

    Exact to rounding (about 1e-15 relative); agrees with ruckig to better than 1e-9 (tested).
    Inputs are assumed valid (`profiles.ocp.build_ocp` checks them).
    """
    lim = limits
    if _distance(lim.max_speed, lim) <= distance:
        vp = lim.max_speed
        cruise = (distance - _distance(vp, lim)) / vp
    else:
        vp, cruise = _peak_speed(distance, lim), 0.0
    ra, ca = _rise(vp, lim.max_accel, lim.max_jerk)
    rd, cd = _rise(vp, lim.max_decel, lim.max_jerk)
    durations = np.array([ra, ca, ra, max(cruise, 0.0), rd, cd, rd])
    jerks = None if lim.max_jerk is None else lim.max_jerk * np.array(PHASE_SIGNS)
    return TimeOptimal(float(durations.sum()), durations, jerks, vp, distance, lim)


def minimum_time(distance: float, limits: ProfileLimits) -> float:
    """Minimum rest-to-rest travel time [s] over `distance` [m] under `limits` (module notes)."""
    return time_optimal(distance, limits).travel_time


__all__ = ["TimeOptimal", "time_optimal", "minimum_time", "PHASE_SIGNS"]
