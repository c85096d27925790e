"""Kinematic limits of a lead-vehicle motion: speed, acceleration, deceleration and jerk.

`ProfileLimits` is the frozen struct the optimiser (`profiles.optimal`) takes, named after Ruckig's
``InputParameter`` fields (``max_velocity``, ``max_acceleration``, ``min_acceleration``,
``max_jerk``) with the toolkit's vocabulary: deceleration is a positive number, and a missing jerk
limit is ``None`` (unbounded jerk: the time-optimal motion is then the bang-bang-acceleration
ramp, whose jerk is infinite).
"""

from __future__ import annotations

from dataclasses import dataclass

from .ranges import check as _check

#: What a rest-to-rest optimal profile may minimise (`profiles.optimal`): travel time, the
#: integral of j^2, the peak |j|, or a vibration dose value surrogate.
OBJECTIVES = ("time", "jerk", "peak-jerk", "vdv")

#: The comfortable acceleration range the paper quotes ("between +-2.5 m/s^2", section "Simulation
#: Results of new controller") [m/s^2]; the command line's default acceleration and deceleration.
COMFORT_ACCEL = 2.5


@dataclass(frozen=True)
class ProfileLimits:
    """Limits of a rest-to-rest motion.

    Parameters
    ----------
    max_speed : float [m/s]
        Speed limit, in (0, 1000]. Speed is also kept >= 0 (no reversing).
    max_accel : float [m/s^2]
        Largest acceleration, in [1e-3, 1000].
    max_decel : float [m/s^2]
        Largest deceleration, as a positive number, in [1e-3, 1000].
    max_jerk : float [m/s^3] or None
        Largest |jerk|, in [1e-3, 1e4]; ``None`` for no jerk limit.

    Raises
    ------
    ProfileError
        When a value is outside its range (`profiles.ranges`); the message names the field, the
        range and its unit.
    """

    max_speed: float
    max_accel: float
    max_decel: float
    max_jerk: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "max_speed", _check("max_speed", self.max_speed))
        object.__setattr__(self, "max_accel", _check("max_accel", self.max_accel))
        object.__setattr__(self, "max_decel", _check("max_decel", self.max_decel))
        if self.max_jerk is not None:
            object.__setattr__(self, "max_jerk", _check("max_jerk", self.max_jerk))

    @classmethod
    def comfortable(cls, max_speed: float, max_jerk: float | None = None) -> "ProfileLimits":
        """Limits with the paper's comfortable +-2.5 m/s^2 (`COMFORT_ACCEL`) and the given speed [m/s]."""
        return cls(max_speed, COMFORT_ACCEL, COMFORT_ACCEL, max_jerk)

    def as_dict(self) -> dict[str, float | None]:
        """The limits keyed with their units (JSON-ready)."""
        return {"max_speed_mps": self.max_speed, "max_accel_mps2": self.max_accel,
                "max_decel_mps2": self.max_decel, "max_jerk_mps3": self.max_jerk}


__all__ = ["ProfileLimits", "COMFORT_ACCEL", "OBJECTIVES"]
