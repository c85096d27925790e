"""The paper's numbers and the toolkit's defaults, in a module that imports nothing heavy.

The command lines read these to build their parsers, so ``--help`` does not load numpy; the
library modules that use them (`profiles.analytic`, `profiles.cycles`) import them from here and
re-export them under their old names.
"""

from __future__ import annotations

#: Distance between the paper's two stop signs [m].
PAPER_DISTANCE = 720.0
#: The paper's speed limit, 35 mph [m/s].
PAPER_VMAX = 15.4
#: Peak acceleration and deceleration of the default ramp and cubic [m/s^2] (`profiles.analytic`
#: derives it from Table 2).
PAPER_PEAK_ACCEL = 1.72
#: Acceleration the paper's text names for its ramp [m/s^2] (gives 51.89 s, not Table 2's time).
PAPER_TEXT_RAMP_ACCEL = 3.0
#: Travel times of Table 2 [s].
TABLE2_TIMES = {"step": 46.1582, "ramp": 55.7001, "smooth": 60.2573}
#: Step of a profile's grid [s] unless one is asked for.
DEFAULT_DT = 1e-3
#: Conversion to m/s of each speed unit a speed trace may use.
SPEED_UNITS = {"mps": 1.0, "kmh": 1.0 / 3.6, "mph": 0.44704}
#: How a 1 Hz speed schedule is brought onto a fine grid (`profiles.cycles.resample`).
CYCLE_METHODS = ("smoothed", "pchip", "linear")
#: Points of a travel-time front (`profiles optimise --points`, `evaluation pareto --points`,
#: `evaluation report --points`): one default for the same flag everywhere.
FRONT_POINTS = 20
