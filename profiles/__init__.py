"""Lead-vehicle velocity profiles between two stop signs, drive cycles and comfort measures.

The first package of the toolkit (Tamilarasan & Guvenc, SAE 2017-01-0111): `VelocityProfile`,
the paper's analytic profiles (`step`, `ramp`, `cubic`), EPA drive cycles (`profiles.cycles`),
comfort measures (`profiles.comfort`), Table 2 (`table2`), the exact kinematics of
piecewise-constant jerk (`profiles.kinematics`), and CasADi/IPOPT-optimised profiles and Pareto
fronts (`optimise`, `solve_profile`, `minimum_time` under `ProfileLimits`; fronts in `profiles.front`). It depends on neither
`platoon` nor `evaluation`.
"""

from ._lazy import lazy_names
from ._version import __version__

# Every name is loaded on first use, not with `import profiles`: a command's --help must not pay
# for numpy (the analytic profiles), scipy.signal (the comfort filters, seconds on a busy
# machine), scipy.interpolate (the drive cycles) or casadi (the optimiser).
_LAZY_MODULES = ("analytic", "comfort", "cycles", "kinematics", "front", "optimal", "ocp", "profile", "limits",
                 "fileio", "errors")
_LAZY = {**{name: "analytic" for name in ("ANALYTIC", "PAPER_DISTANCE", "PAPER_PEAK_ACCEL", "PAPER_TEXT_RAMP_ACCEL",
                                         "PAPER_VMAX", "TABLE2_TIMES", "cubic", "ramp", "step", "table2")},
         "InfeasibleProfileError": "errors", "ProfileError": "errors",
         "atomic_dir": "fileio", "atomic_write_text": "fileio",
         "COMFORT_ACCEL": "limits", "ProfileLimits": "limits", "VelocityProfile": "profile",
         "optimise": "optimal", "solve_profile": "optimal", "minimum_time": "optimal",
         "OptimisationError": "ocp", "build_ocp": "ocp", "OCP": "ocp", "Front": "front", "FrontPoint": "front"}


__getattr__, __dir__ = lazy_names(__name__, _LAZY, _LAZY_MODULES)

__all__ = ["__version__", *_LAZY_MODULES, *_LAZY]
