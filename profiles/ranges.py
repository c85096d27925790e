"""Physical ranges of every numeric input, and the budgets of requests whose size is known up front.

One table for the library and the command line: a function checks its argument with
``RANGES["vmax"].check(value)`` and the matching flag parses with ``profiles.cliutil.ranged("vmax")``,
so both give the same message, naming the parameter (or flag) and the range::

    vmax: must be a finite number in (0, 1000] m/s, got 1e+308

Why these bounds: they are wide enough for any road vehicle (and a good deal beyond) and narrow
enough that no formula of the toolkit overflows or divides by zero inside them (squares of speeds,
ratios of speed to acceleration, grids of duration / dt samples). A value outside is a mistyped
flag, not a motion.

=================  ==================  ===========================================================
quantity           range               why
=================  ==================  ===========================================================
speed              (0, 1000] m/s       3600 km/h: beyond every road vehicle; v^2 stays finite
distance           [1e-3, 1e7] m       1 mm to 10 000 km (a continent); D / v stays finite
acceleration       [1e-3, 1000] m/s^2  1 mm/s^2 (a motion of days) to 100 g
jerk               [1e-3, 1e4] m/s^3   1e4 m/s^3 is a crash pulse; below 1e-3 nothing converges
dt                 [1e-9, 10] s        a grid step; below 1 ns the one-sample impulses of a
                                       step profile (v / dt^2) overflow; the sample budget
                                       (`profile.MAX_SAMPLES`) refuses fine grids of long
                                       motions before anything is allocated
phase duration     [1e-3, 1e5] s       rise / fall of the smooth profile: 1 ms to a day
travel time        (0, 1e6] s          a requested arrival time of the optimiser
slack              (1, 100]            end of a front as a multiple of the minimum time
=================  ==================  ===========================================================

Budgets (`BUDGETS`): intervals of the optimiser's transcription <= 5000 (its problem has ~8
variables and constraints per interval and IPOPT's factorisation grows faster than linearly: 5000
intervals already take minutes); points of a front <= 500 (each is one solve); IPOPT iterations
per solve <= 100 000.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Any

from .errors import ProfileError


def _g(x: float) -> str:
    return f"{x:g}"


@dataclass(frozen=True)
class Range:
    """A closed or half-open interval of finite numbers, with its unit.

    ``check(value, name)`` returns the value as a float or raises `error` (a ValueError subclass)
    with ``"<name>: must be a finite number in <range> <unit>, got <value>"``.
    """

    low: float
    high: float
    unit: str = ""
    low_open: bool = False
    high_open: bool = False

    def text(self) -> str:
        """The interval as written in messages, e.g. ``(0, 1000] m/s``."""
        s = f"{'(' if self.low_open else '['}{_g(self.low)}, {_g(self.high)}{')' if self.high_open else ']'}"
        return f"{s} {self.unit}" if self.unit else s

    def contains(self, v: float) -> bool:
        return (math.isfinite(v) and (v > self.low if self.low_open else v >= self.low)
                and (v < self.high if self.high_open else v <= self.high))

    def check(self, value: Any, name: str, error: type[ValueError] = ProfileError) -> float:
        """`value` as a float if it is a real number in the range, else `error` naming `name`."""
        if isinstance(value, bool) or isinstance(value, (str, bytes)):
            raise error(f"{name}: must be a finite number in {self.text()}, got {value!r}")
        try:
            v = float(value)
        except (TypeError, ValueError, OverflowError):
            raise error(f"{name}: must be a finite number in {self.text()}, got {value!r}") from None
        if not self.contains(v):
            raise error(f"{name}: must be a finite number in {self.text()}, got {v:g}")
        return v


SPEED = Range(0.0, 1000.0, "m/s", low_open=True)
DISTANCE = Range(1e-3, 1e7, "m")
ACCEL = Range(1e-3, 1000.0, "m/s^2")
JERK = Range(1e-3, 1e4, "m/s^3")
DT = Range(1e-9, 10.0, "s")
PHASE_TIME = Range(1e-3, 1e5, "s")
TRAVEL_TIME = Range(0.0, 1e6, "s", low_open=True)
SLACK = Range(1.0, 100.0, "", low_open=True)

#: The range of each numeric parameter of `profiles`, by parameter name.
RANGES: dict[str, Range] = {
    "distance": DISTANCE, "vmax": SPEED, "max_speed": SPEED,
    "accel": ACCEL, "decel": ACCEL, "peak_accel": ACCEL, "peak_decel": ACCEL, "max_accel": ACCEL,
    "max_decel": ACCEL, "amax": ACCEL, "dmax": ACCEL,
    "max_jerk": JERK, "jmax": JERK,
    "dt": DT, "rise_time": PHASE_TIME, "fall_time": PHASE_TIME,
    "travel_time": TRAVEL_TIME, "time": TRAVEL_TIME, "slack": SLACK,
}

#: Most intervals of the optimiser's transcription (module notes).
MAX_INTERVALS = 5000
#: Most points of one front (each point is one IPOPT solve).
MAX_POINTS = 500
#: Most IPOPT iterations per solve.
MAX_ITER = 100_000
#: Budgets of integer requests: name -> (low, high, why).
BUDGETS: dict[str, tuple[int, int, str]] = {
    "n_intervals": (10, MAX_INTERVALS, "the transcription's size; more than 5000 intervals take IPOPT minutes "
                                       "and gain nothing on a 1 ms grid"),
    "points": (1, MAX_POINTS, "each point of a front is one IPOPT solve"),
    "max_iter": (1, MAX_ITER, "IPOPT's iteration cap per solve"),
}


def check(name: str, value: Any, error: type[ValueError] = ProfileError, label: str | None = None) -> float:
    """`value` checked against ``RANGES[name]``; the message names `label` (default `name`)."""
    return RANGES[name].check(value, label or name, error)


def check_integer(name: str, value: Any, low: int, high: int, why: str = "",
                  error: type[ValueError] = ProfileError) -> int:
    """`value` as an int in [low, high] (bools and non-integral numbers refused), else `error`."""
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool)
    try:
        ok = ok and float(value).is_integer()
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok or not (low <= value <= high):
        note = f" ({why})" if why and ok and value > high else ""
        raise error(f"{name}: must be an integer in [{low}, {high}]{note}, got {value!r}")
    return int(value)


def check_budget(name: str, value: Any, error: type[ValueError] = ProfileError, label: str | None = None) -> int:
    """`value` checked against ``BUDGETS[name]``; the message says why the budget exists."""
    low, high, why = BUDGETS[name]
    return check_integer(label or name, value, low, high, why, error)


__all__ = ["Range", "RANGES", "BUDGETS", "MAX_INTERVALS", "MAX_POINTS", "MAX_ITER", "check", "check_integer",
           "check_budget", "SPEED", "DISTANCE", "ACCEL", "JERK", "DT", "PHASE_TIME", "TRAVEL_TIME", "SLACK"]
