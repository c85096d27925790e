"""CACC convoy simulation after Tamilarasan & Guvenc (SAE 2017-01-0111).

`Vehicle`, `Controller` and `Platoon` describe the convoy (paper eqs. 1-3, Table 1; see
`platoon.model`); `simulate` runs it against a desired lead profile with an exact ZOH
discretisation (`platoon.zoh`, `platoon.recursion`, `platoon.simulate`) and returns a
`ConvoyResponse` (`platoon.response`); `load_scenario` reads the YAML scenarios of ``scenarios/``,
one per paper figure (`platoon.scenario`). Depends on `profiles`, never on `evaluation`.
"""

from profiles import __version__

from .model import (DEFAULT_FEEDFORWARD, FEEDFORWARDS, GAIN_SETS, LEADS, NEW_GAINS, ORIGINAL_GAINS, Controller,
                    Platoon, PlatoonError, Vehicle, string_transfer)
from .response import ConvoyResponse, VehicleTrace
from .composition import ScenarioError
from .scenario import Scenario, load_scenario
from .simulate import simulate

__all__ = ["__version__", "Vehicle", "Controller", "Platoon", "PlatoonError", "simulate", "ConvoyResponse", "VehicleTrace",
           "Scenario", "ScenarioError", "load_scenario", "string_transfer", "FEEDFORWARDS", "LEADS",
           "ORIGINAL_GAINS", "NEW_GAINS", "GAIN_SETS", "DEFAULT_FEEDFORWARD"]
