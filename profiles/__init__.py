"""Lead-vehicle velocity profiles between two stop signs, drive cycles and comfort measures.

The first package of the toolkit (Tamilarasan & Guvenc, SAE 2017-01-0111): `VelocityProfile`,
the paper's analytic profiles (`step`, `ramp`, `cubic`), EPA drive cycles (`profiles.cycles`),
comfort measures (`profiles.comfort`) and, in `profiles.optimal`, CasADi-optimised profiles.
It depends on neither `platoon` nor `evaluation`.
"""

from . import comfort, cycles
from .analytic import (ANALYTIC, PAPER_DISTANCE, PAPER_PEAK_ACCEL, PAPER_TEXT_RAMP_ACCEL, PAPER_VMAX,
                       TABLE2_TIMES, cubic, ramp, step)
from .errors import InfeasibleProfileError, ProfileError
from .profile import VelocityProfile, atomic_write_text

__all__ = ["VelocityProfile", "step", "ramp", "cubic", "ANALYTIC", "comfort", "cycles", "ProfileError",
           "InfeasibleProfileError", "TABLE2_TIMES", "PAPER_DISTANCE", "PAPER_VMAX", "PAPER_PEAK_ACCEL",
           "PAPER_TEXT_RAMP_ACCEL", "atomic_write_text"]
