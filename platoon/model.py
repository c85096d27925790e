"""The convoy model of Tamilarasan & Guvenc (2017): vehicles, CACC controllers and platoons.

Model (paper eqs. 1-3, Table 1; structure of Naus et al. 2010 [6] and Ploeg et al. 2011)
------------------------------------------------------------------------------------------
Vehicle i = 1..N follows vehicle i-1; vehicle 0 is the lead.

* Vehicle, eq. (1): the low-level closed loop maps the desired acceleration u_i to position
  x_i through ``G_i(s) = exp(-phi_i s) / (s^2 (tau_i s + 1))``: a pure delay phi [s] (actuator
  and communication, lumped) and a first-order lag tau [s] from u to acceleration a.
* Spacing policy, eq. (3): the desired distance from the predecessor's front bumper to one's own
  is ``x_r,i = L_{i-1} + r_i + h_i v_i``. We take L as the **predecessor's** length (x is the
  front-bumper position), so the bumper-to-bumper gap ``d_i = x_{i-1} - x_i - L_{i-1}`` is
  desired to be ``r_i + h_i v_i`` and the spacing error is
  ``e_i = x_{i-1} - x_i - x_r,i = d_i - r_i - h_i v_i``.
* Controller, eq. (2) plus the CACC feedforward of Fig. 2:
  ``u_i = K_i(s) e_i + F_i(s) a_{i-1}`` with ``K_i(s) = kP + kD s`` and F one of

  ============  ============================  ================================================
  ``none``      F = 0                         (plain ACC: no communicated acceleration)
  ``filtered``  F = 1 / (h s + 1)             (Ploeg et al. 2011)
  ``ideal``     F = (tau s + 1) / (h s + 1)   (Naus et al. 2010: the inverse of H(s) G(s) s^2
                                               without its delay, H = 1 + h s)
  ============  ============================  ================================================

  Hence, with H(s) = 1 + h s, ``X_i = Gamma(s) X_{i-1}`` and
  ``Gamma(s) = G (K + s^2 F) / (1 + H K G)`` (`string_transfer`, one formula in
  `string_transfer_values`): the Gamma `platoon.design.stability` uses for string stability.

Which feedforward the paper used (the default)
-----------------------------------------------
The paper does not name F; ``DEFAULT_FEEDFORWARD = "filtered"`` is the only option that
reproduces its Figs 5 and 7 together (ramp at 3 m/s^2, original gains, 1 ms; asserted in
``tests/platoon/test_paper.py::test_only_filtered_feedforward_reproduces_figs_5_and_7``):

============  ==================================  ======================================
option        Fig. 5 (h 0.3): some follower       Fig. 7 (h 0.6): peaks "slightly higher
              above 15 m/s^2                      than 3 m/s^2"
============  ==================================  ======================================
``none``      yes (40.2 m/s^2)                    no: 3.36 .. 4.10 m/s^2 (+37 %)
``filtered``  yes (44.0 m/s^2)                    yes: 3.30 .. 3.64 m/s^2
``ideal``     no: 4.2 m/s^2 (string stable)       no: 2.90 .. 3.00 m/s^2 (never above)
============  ==================================  ======================================

``none`` is plain ACC, not the paper's CACC, and lets the new-gain convoy of Fig. 14 collide
(min gap -12.7 m); ``ideal`` cancels the vehicle lag so well that the h = 0.3 s convoy the paper
rejects for its oscillations is string stable.

The lead
--------
``lead="virtual"`` (default): vehicle 0 is a virtual vehicle that drives the desired profile
exactly, with vehicle 1's length; vehicle 1 follows it with its own controller, spacing policy and
feedforward like every other follower. ``lead="cruise"``: vehicle 1 has no predecessor and tracks
the desired speed v_d with a PD speed ("cruise") controller plus the desired acceleration as
feedforward, ``u_1 = a_d + k_c,P (v_d - v_1) + k_c,D (a_d - a_1)`` (the abstract's "PD type
cruise controller"), with gains ``Platoon.cruise_kp`` [1/s] and ``Platoon.cruise_kd`` [-].

Starting in motion, standstill, divergence
------------------------------------------
A lead that starts at speed v0 (a drive-cycle window, a highway trace) is followed by a convoy in
equilibrium: every follower at v0 with the spacing its policy asks for, r + h v0 (+ L), and its
filters and delay line at their steady state (`platoon.simulate`). The paper's linear model lets a
vehicle that overshoots its stop drive backwards; ``Vehicle(standstill="hold")`` adds a brake
hold instead. The hold stops the vehicle at once: its acceleration drops to zero within one
step, so the jerk at that sample is an impulse of a / dt (grid-dependent, like a ramp's corners),
and a held vehicle's peak jerk measures that stop, not its ride. A vehicle whose acceleration leaves the physical bound |a| <= 100 m/s^2 (or whose
input stops being finite) is reported as diverged and not simulated further.

Glossary (units)
----------------
length L [m], standstill_gap r [m], lag tau [s], delay phi [s], headway h [s], kp [1/s^2],
kd [1/s], max_accel / max_decel [m/s^2] (positive numbers).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

FEEDFORWARDS = ("none", "filtered", "ideal")
#: What a vehicle does when it comes to rest: "linear", the paper's linear model (it may drive
#: backwards after a stop), or "hold", a brake hold at standstill (module notes).
STANDSTILLS = ("linear", "hold")

#: Physical ranges of the parameters (so that no value overflows the arithmetic): lengths and
#: gaps [m], lag and headway [s], delay [s], actuator limits [m/s^2], gains [1/s^2, 1/s].
MAX_LENGTH = 1000.0
MAX_TIME_CONSTANT = 100.0
MAX_DELAY = 10.0
MAX_ACCEL = 1000.0
MAX_GAIN = 1e4
LEADS = ("virtual", "cruise")

#: The paper's "original" gains, taken from the literature: kP = 4 [1/s^2], kD = 2 [1/s].
ORIGINAL_GAINS = {"kp": 4.0, "kd": 2.0}
#: The paper's "new" gains from the parameter-space D-stability design (Fig. 12):
#: kP = 0.1609 [1/s^2], kD = 0.6575 [1/s].
NEW_GAINS = {"kp": 0.1609, "kd": 0.6575}
GAIN_SETS = {"original": ORIGINAL_GAINS, "new": NEW_GAINS}

#: Feedforward that reproduces the paper's results (evidence: tests/platoon/test_paper.py).
DEFAULT_FEEDFORWARD = "filtered"


class PlatoonError(ValueError):
    """A vehicle, controller or platoon parameter is out of range.

    ``problems`` holds (field, message) pairs, one per problem; ``str()`` is one line per problem.
    """

    def __init__(self, problems: list[tuple[str, str]]):
        self.problems = list(problems)
        super().__init__("\n".join(f"{f}: {m}" if f else m for f, m in self.problems))


def _num_problem(name: str, value: Any, unit: str, *, low: float = 0.0, strict: bool = True,
                 high: float | None = None, optional: bool = False) -> tuple[str, str] | None:
    """A (field, message) pair if value is not a finite real number in the range (low, high]."""
    if value is None and optional:
        return None
    bound = f" and <= {high:g}" if high is not None else ""
    limit = f"{'>' if strict else '>='} {low:g}{bound} {unit}".rstrip()
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        return name, f"must be a number {limit}, got {value!r}"
    if (not math.isfinite(value) or (value <= low if strict else value < low)
            or (high is not None and value > high)):
        return name, f"must be {limit}, got {float(value):g}"
    return None


def _as_floats(obj: Any, names: tuple[str, ...]) -> None:
    """Store validated numbers as Python floats: an np.float32 or np.longdouble parameter would
    otherwise carry its precision into every coefficient computed from it (NumPy 2 promotion)."""
    for name in names:
        value = getattr(obj, name)
        if value is not None:
            object.__setattr__(obj, name, float(value))


def _collect(*items: tuple[str, str] | None) -> list[tuple[str, str]]:
    return [p for p in items if p is not None]


@dataclass(frozen=True)
class Vehicle:
    """One vehicle's low-level dynamics and size (paper eq. 1 and Table 1).

    Parameters
    ----------
    length : float [m]
        Vehicle length L (Table 1: 10 m), >= 0. Used by the follower's spacing policy, eq. (3).
    standstill_gap : float [m]
        Desired bumper-to-bumper gap r to the predecessor at rest (Table 1: 10 m), > 0.
    lag : float [s]
        Time constant tau of the lag from desired to actual acceleration (Table 1: 0.5 s), > 0.
    delay : float [s]
        Lumped actuator and communication delay phi (Table 1: 0.1 s), >= 0.
    max_accel, max_decel : float [m/s^2], optional
        Actuator limits on the desired acceleration (positive numbers); ``None`` (default, as in
        the paper) for no limit.
    standstill : {"linear", "hold"}
        ``"linear"`` (default): the paper's linear model, which may drive backwards after a
        stop. ``"hold"``: a brake hold, as a real vehicle's: when the speed would fall below
        zero the vehicle stops and stays at rest while its applied command is <= 0.

    Ranges: length [0, 1000] m, standstill gap (0, 1000] m, lag (0, 100] s, delay [0, 10] s,
    actuator limits (0, 1000] m/s^2.
    """

    length: float = 10.0
    standstill_gap: float = 10.0
    lag: float = 0.5
    delay: float = 0.1
    max_accel: float | None = None
    max_decel: float | None = None
    standstill: str = "linear"

    def __post_init__(self) -> None:
        self.validate()
        _as_floats(self, ("length", "standstill_gap", "lag", "delay", "max_accel", "max_decel"))

    def problems(self) -> list[tuple[str, str]]:
        """(field, message) pairs naming every out-of-range parameter; empty when valid."""
        return _collect(
            _num_problem("length", self.length, "m", strict=False, high=MAX_LENGTH),
            _num_problem("standstill_gap", self.standstill_gap, "m", high=MAX_LENGTH),
            _num_problem("lag", self.lag, "s", high=MAX_TIME_CONSTANT),
            _num_problem("delay", self.delay, "s", strict=False, high=MAX_DELAY),
            _num_problem("max_accel", self.max_accel, "m/s^2", high=MAX_ACCEL, optional=True),
            _num_problem("max_decel", self.max_decel, "m/s^2", high=MAX_ACCEL, optional=True),
        ) + ([] if self.standstill in STANDSTILLS else
             [("standstill", f"must be one of {', '.join(STANDSTILLS)}, got {self.standstill!r}")])

    def validate(self) -> None:
        """Raise `PlatoonError` listing every problem."""
        probs = self.problems()
        if probs:
            raise PlatoonError(probs)

    @property
    def saturated(self) -> bool:
        """True when an actuator limit is set."""
        return self.max_accel is not None or self.max_decel is not None


@dataclass(frozen=True)
class Controller:
    """A CACC controller: PD feedback on the spacing error plus acceleration feedforward.

    Parameters
    ----------
    kp : float [1/s^2]
        Proportional gain kP of K(s) = kP + kD s, eq. (2), > 0.
    kd : float [1/s]
        Derivative gain kD, >= 0.
    headway : float [s]
        Desired time headway h of the spacing policy, eq. (3), >= 0 (> 0 for ``ideal``).
    feedforward : {"none", "filtered", "ideal"}
        F(s) applied to the predecessor's acceleration (module notes).

    Ranges: kp (0, 1e4] 1/s^2, kd [0, 1e4] 1/s, headway [0, 100] s.
    """

    kp: float
    kd: float
    headway: float
    feedforward: str = DEFAULT_FEEDFORWARD

    def __post_init__(self) -> None:
        self.validate()
        _as_floats(self, ("kp", "kd", "headway"))

    @classmethod
    def original(cls, headway: float = 0.6, feedforward: str = DEFAULT_FEEDFORWARD) -> "Controller":
        """The paper's original gains kP = 4, kD = 2 (from the literature)."""
        return cls(headway=headway, feedforward=feedforward, **ORIGINAL_GAINS)

    @classmethod
    def new(cls, headway: float = 0.6, feedforward: str = DEFAULT_FEEDFORWARD) -> "Controller":
        """The paper's D-stability gains kP = 0.1609, kD = 0.6575 (Fig. 12)."""
        return cls(headway=headway, feedforward=feedforward, **NEW_GAINS)

    def problems(self) -> list[tuple[str, str]]:
        """(field, message) pairs naming every out-of-range parameter; empty when valid."""
        probs = _collect(
            _num_problem("kp", self.kp, "1/s^2", high=MAX_GAIN),
            _num_problem("kd", self.kd, "1/s", strict=False, high=MAX_GAIN),
            _num_problem("headway", self.headway, "s", strict=False, high=MAX_TIME_CONSTANT),
        )
        if self.feedforward not in FEEDFORWARDS:
            probs.append(("feedforward", f"must be one of {', '.join(FEEDFORWARDS)}, got {self.feedforward!r}"))
        elif self.feedforward == "ideal" and not any(p[0] == "headway" for p in probs) and self.headway <= 0:
            probs.append(("headway", "must be > 0 s with feedforward ideal (F = (tau s + 1)/(h s + 1)), got 0"))
        return probs

    def validate(self) -> None:
        """Raise `PlatoonError` listing every problem."""
        probs = self.problems()
        if probs:
            raise PlatoonError(probs)


@dataclass(frozen=True)
class Platoon:
    """N vehicles, each with its own controller, behind a lead (module notes).

    Parameters
    ----------
    vehicles : tuple of Vehicle
        Vehicles 1..N in convoy order (vehicle 1 directly behind the lead), N >= 1.
    controllers : tuple of Controller
        One per vehicle. With ``lead="cruise"`` vehicle 1's controller is not used.
    lead : {"virtual", "cruise"}
        How vehicle 1 follows the desired profile (module notes).
    cruise_kp : float [1/s]
        Speed gain of the cruise controller (``lead="cruise"`` only), > 0. Default 1 /s: with
        Table 1's vehicle the speed loop 0.5 s^2 + s + 1 has damping 0.71.
    cruise_kd : float [-]
        Acceleration-error gain of the cruise controller, >= 0.
    """

    vehicles: tuple[Vehicle, ...]
    controllers: tuple[Controller, ...]
    lead: str = "virtual"
    cruise_kp: float = 1.0
    cruise_kd: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "vehicles", tuple(self.vehicles))
        object.__setattr__(self, "controllers", tuple(self.controllers))
        self.validate()
        _as_floats(self, ("cruise_kp", "cruise_kd"))

    @classmethod
    def uniform(cls, n: int = 5, vehicle: Vehicle | None = None, controller: Controller | None = None,
                lead: str = "virtual", **kwargs: Any) -> "Platoon":
        """A homogeneous platoon of n vehicles (default: Table 1 vehicles, new gains, h = 0.6 s)."""
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise PlatoonError([("vehicles", f"must be an integer >= 1, got {n!r}")])
        vehicle = Vehicle() if vehicle is None else vehicle
        controller = Controller.new() if controller is None else controller
        return cls(vehicles=(vehicle,) * int(n), controllers=(controller,) * int(n), lead=lead, **kwargs)

    @property
    def n(self) -> int:
        """Number of vehicles N (the lead not counted)."""
        return len(self.vehicles)

    def problems(self) -> list[tuple[str, str]]:
        """(field, message) pairs; fields are prefixed ``vehicle 3: lag`` etc."""
        probs: list[tuple[str, str]] = []
        if len(self.vehicles) < 1:
            probs.append(("vehicles", "must hold at least 1 vehicle, got 0"))
        if len(self.controllers) != len(self.vehicles):
            probs.append(("controllers", f"must hold one controller per vehicle ({len(self.vehicles)}), "
                                         f"got {len(self.controllers)}"))
        for i, veh in enumerate(self.vehicles, start=1):
            if not isinstance(veh, Vehicle):
                probs.append((f"vehicle {i}", f"must be a Vehicle, got {type(veh).__name__}"))
        for i, ctl in enumerate(self.controllers, start=1):
            if not isinstance(ctl, Controller):
                probs.append((f"controller {i}", f"must be a Controller, got {type(ctl).__name__}"))
        if self.lead not in LEADS:
            probs.append(("lead", f"must be one of {', '.join(LEADS)}, got {self.lead!r}"))
        probs += _collect(_num_problem("cruise_kp", self.cruise_kp, "1/s", high=MAX_GAIN),
                          _num_problem("cruise_kd", self.cruise_kd, "", strict=False, high=MAX_GAIN))
        return probs

    def validate(self) -> None:
        """Raise `PlatoonError` listing every problem."""
        probs = self.problems()
        if probs:
            raise PlatoonError(probs)

    def with_controller(self, **changes: Any) -> "Platoon":
        """The same platoon with every controller changed, e.g. ``with_controller(headway=0.3)``."""
        return replace(self, controllers=tuple(replace(c, **changes) for c in self.controllers))

    def with_vehicle(self, **changes: Any) -> "Platoon":
        """The same platoon with every vehicle changed, e.g. ``with_vehicle(max_accel=3.0)``."""
        return replace(self, vehicles=tuple(replace(v, **changes) for v in self.vehicles))


def _feedforward_values(s: np.ndarray, lag: Any, headway: Any, feedforward: str) -> np.ndarray:
    """F(s) of a feedforward option (module notes); lag tau [s] and headway h [s] broadcast with s."""
    if feedforward == "none":
        return np.zeros(np.broadcast(s, lag, headway).shape, dtype=complex)
    if feedforward == "filtered":
        return 1.0 / (headway * s + 1.0)
    if feedforward == "ideal":
        return (lag * s + 1.0) / (headway * s + 1.0)
    raise PlatoonError([("feedforward", f"must be one of {', '.join(FEEDFORWARDS)}, got {feedforward!r}")])


def feedforward_response(s: Any, vehicle: Vehicle, controller: Controller) -> np.ndarray:
    """F(s) of the controller's feedforward option at complex frequencies s [rad/s] (module notes)."""
    s = np.asarray(s, dtype=complex)
    return _feedforward_values(s, vehicle.lag, controller.headway, controller.feedforward)


def string_transfer_values(s: Any, lag: Any, delay: Any, kp: Any, kd: Any, headway: Any,
                           feedforward: str = DEFAULT_FEEDFORWARD) -> np.ndarray:
    """Gamma(s) of `string_transfer` for parameter arrays (NumPy broadcasting over all of them).

    The one formula of Gamma in the toolkit, evaluated cleared of the vehicle's poles,

        Gamma(s) = e^(-phi s) (K + s^2 F) / (s^2 (tau s + 1) + H K e^(-phi s)),

    which is finite at s = 0 (Gamma(0) = 1 for every feedforward option). Vectorised analyses
    (sup |Gamma| over a grid of gains) call it directly; `string_transfer` is its scalar-parameter
    form for one vehicle and controller.

    Parameters
    ----------
    s : complex array [rad/s]
        Frequencies, e.g. ``1j * w``.
    lag, delay : float or array [s]
        tau and phi of eq. (1).
    kp, kd : float or array [1/s^2], [1/s]
        PD gains of eq. (2).
    headway : float or array [s]
        h of eq. (3).
    feedforward : {"none", "filtered", "ideal"}
        F(s) (module notes).
    """
    s = np.asarray(s, dtype=complex)
    e = np.exp(-np.multiply(delay, s))
    k = kp + np.multiply(kd, s)
    hs = 1.0 + np.multiply(headway, s)
    f = _feedforward_values(s, lag, headway, feedforward)
    return e * (k + s * s * f) / (s * s * (np.multiply(lag, s) + 1.0) + hs * k * e)


def string_transfer(s: Any, vehicle: Vehicle, controller: Controller) -> np.ndarray:
    """Gamma(s) = X_i / X_{i-1} = G (K + s^2 F) / (1 + H K G), with the exact delay.

    Parameters
    ----------
    s : complex array [rad/s]
        Frequencies, e.g. ``1j * w``.
    vehicle, controller : Vehicle, Controller
        Vehicle i and its controller.
    """
    return string_transfer_values(s, vehicle.lag, vehicle.delay, controller.kp, controller.kd, controller.headway,
                                  controller.feedforward)


__all__ = ["Vehicle", "Controller", "Platoon", "PlatoonError", "FEEDFORWARDS", "STANDSTILLS", "LEADS", "ORIGINAL_GAINS",
           "NEW_GAINS", "GAIN_SETS", "DEFAULT_FEEDFORWARD", "feedforward_response", "string_transfer",
           "string_transfer_values"]
