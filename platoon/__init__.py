"""CACC convoy simulation after Tamilarasan & Guvenc (SAE 2017-01-0111).

`Vehicle`, `Controller` and `Platoon` describe the convoy (paper eqs. 1-3, Table 1; see
`platoon.model`); `simulate` runs it against a desired lead profile with an exact ZOH
discretisation (`platoon.zoh`, `platoon.recursion`, `platoon.simulate`) and returns a
`ConvoyResponse` (`platoon.response`); `load_scenario` reads the YAML scenarios of ``scenarios/``,
one per paper figure (`platoon.scenario`). Depends on `profiles`, never on `evaluation`.
"""

import sys
import types
from importlib import import_module
from typing import Any

from profiles._lazy import lazy_names
from profiles._version import __version__

# Loaded on first use (numpy, numba and yaml are not needed by `platoon --help`).
_LAZY = {**{name: "model" for name in ("DEFAULT_FEEDFORWARD", "FEEDFORWARDS", "GAIN_SETS", "LEADS", "NEW_GAINS",
                                      "ORIGINAL_GAINS", "Controller", "Platoon", "PlatoonError", "Vehicle",
                                      "string_transfer")},
         "ConvoyResponse": "response", "VehicleTrace": "response", "ScenarioError": "composition",
         "Scenario": "scenario", "load_scenario": "scenario"}


__getattr__, __dir__ = lazy_names(__name__, _LAZY)


class _Package(types.ModuleType):
    """`platoon.simulate` is the function, as it was when this package imported it eagerly.

    Importing the submodule ``platoon.simulate`` makes the import system set the package's
    attribute ``simulate`` to the module; eagerly, ``from .simulate import simulate`` then put the
    function back. Lazily nothing would, so the attribute is a property whose setter keeps the
    function in place (the submodule stays reachable as ``sys.modules["platoon.simulate"]``).
    """

    @property
    def simulate(self) -> Any:
        return import_module(".simulate", __name__).simulate

    @simulate.setter
    def simulate(self, value: Any) -> None:
        pass


sys.modules[__name__].__class__ = _Package


__all__ = ["__version__", "Vehicle", "Controller", "Platoon", "PlatoonError", "simulate", "ConvoyResponse", "VehicleTrace",
           "Scenario", "ScenarioError", "load_scenario", "string_transfer", "FEEDFORWARDS", "LEADS",
           "ORIGINAL_GAINS", "NEW_GAINS", "GAIN_SETS", "DEFAULT_FEEDFORWARD"]
