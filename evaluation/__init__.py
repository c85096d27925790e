"""Driveability evaluation of CACC convoys (Tamilarasan & Guvenc, SAE 2017-01-0111), and the report.

Layers, after the package's design notes:

* pure functions of one acceleration trace: `evaluation.driveability` (response time, initial bump,
  kick, stumble, jerk in both conventions, VDV, ...), convoy measures (min gap, time gap, string
  amplification);
* scores: `evaluation.scoring` maps each measure onto 0-10 with limits from a data file;
* orchestration: `evaluation.compare` (tables per scenario and vehicle), `evaluation.pareto`
  (travel time against convoy driveability), `evaluation.claims` (the paper's claims checked),
  `evaluation.report` (the paper-reproduction report, the toolkit's main job);
* `evaluation.cli`: ``evaluation compare | pareto | report``.

It depends on `profiles` and `platoon`; neither depends on it.
"""

from profiles._lazy import lazy_names
from profiles._version import __version__

from .errors import EvaluationError, LimitsError

#: Submodules loaded on first use (the measures import scipy.signal through profiles.comfort;
#: a command's --help should not pay for it).
_LAZY_MODULES = ("driveability", "scoring", "compare", "pareto", "convoy_optimal", "claims", "figures", "report",
                 "document")


__getattr__, __dir__ = lazy_names(__name__, {}, _LAZY_MODULES)


__all__ = ["driveability", "scoring", "EvaluationError", "LimitsError", "__version__"]
