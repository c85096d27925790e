"""Lead-vehicle velocity profiles between two stop signs, drive cycles and comfort measures.

The first package of the toolkit (Tamilarasan & Guvenc, SAE 2017-01-0111): `VelocityProfile`,
the paper's analytic profiles (`step`, `ramp`, `cubic`), EPA drive cycles (`profiles.cycles`),
comfort measures (`profiles.comfort`), Table 2 (`table2`), the exact kinematics of
piecewise-constant jerk (`profiles.kinematics`), and CasADi/IPOPT-optimised profiles and Pareto
fronts (`optimise`, `solve_profile`, `minimum_time` under `ProfileLimits`; fronts in `profiles.front`). It depends on neither
`platoon` nor `evaluation`.
"""

from importlib import import_module
from typing import Any

from ._version import __version__
from .analytic import (ANALYTIC, PAPER_DISTANCE, PAPER_PEAK_ACCEL, PAPER_TEXT_RAMP_ACCEL, PAPER_VMAX,
                       TABLE2_TIMES, cubic, ramp, step, table2)
from .errors import InfeasibleProfileError, ProfileError
from .fileio import atomic_dir, atomic_write_text
from .limits import COMFORT_ACCEL, ProfileLimits
from .profile import VelocityProfile

# Loaded on first use, not with every `import profiles` (which a command's --help pays for):
# the comfort filters import scipy.signal (seconds on a busy machine), the drive cycles
# scipy.interpolate, the optimiser casadi.
_LAZY_MODULES = ("comfort", "cycles", "kinematics", "front", "optimal", "ocp")
_LAZY = {"optimise": "optimal", "solve_profile": "optimal", "minimum_time": "optimal",
         "OptimisationError": "ocp", "build_ocp": "ocp", "OCP": "ocp", "Front": "front", "FrontPoint": "front"}


def __getattr__(name: str) -> Any:
    if name in _LAZY_MODULES:
        return import_module(f".{name}", __name__)
    if name in _LAZY:
        return getattr(import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module 'profiles' has no attribute {name!r}")


__all__ = ["VelocityProfile", "step", "ramp", "cubic", "ANALYTIC", "ProfileError", "InfeasibleProfileError",
           "TABLE2_TIMES", "table2", "PAPER_DISTANCE", "PAPER_VMAX", "PAPER_PEAK_ACCEL", "PAPER_TEXT_RAMP_ACCEL",
           "atomic_write_text", "atomic_dir", "ProfileLimits", "COMFORT_ACCEL", "__version__", *_LAZY_MODULES,
           *_LAZY]
