"""YAML scenarios: a desired profile, a platoon and a simulation grid, under a strict schema.

A scenario file (``scenarios/fig14.yaml`` holds one per paper figure)::

    description: "Fig. 14: ramp profile, h = 0.6 s, new (D-stability) gains"
    extends: base.yaml            # optional: keys here override the base file's
    profile:
      kind: ramp                  # step | ramp | smooth | cycle | csv | optimal
      distance: 720               # [m]
      vmax: 15.4                  # [m/s]
      accel: 3.0                  # [m/s^2]
    platoon:
      vehicles: 5                 # followers of the lead, >= 1
      vehicle: {length: 10, standstill_gap: 10, lag: 0.5, delay: 0.1}   # [m], [m], [s], [s]
      controller: {gains: new, headway: 0.6, feedforward: filtered}      # or kp [1/s^2], kd [1/s]
      lead: virtual               # virtual | cruise
    simulation: {dt: 0.001, duration: 90}   # [s]; duration optional

Keys by section (units as in `platoon.model`):

* ``profile``: ``kind`` and, by kind, ``step``: distance, vmax; ``ramp``: distance, vmax, accel,
  decel; ``smooth``: distance, vmax, peak_accel, peak_decel, rise_time, fall_time (the paper's
  cubic, `profiles.cubic`); ``cycle``: name (``profiles.cycles.names()``), window [t0, t1] [s],
  method; ``csv``: file (relative to the YAML file), window, speed_unit, method; ``optimal``:
  distance, limits {max_speed, max_accel, max_decel, max_jerk}, objective, travel_time
  (`profiles.optimal.solve_profile`).
* ``platoon``: vehicles (1..10 000), vehicle {length, standstill_gap, lag, delay, max_accel, max_decel,
  standstill (``linear`` | ``hold``: a brake hold at rest, `platoon.model`)},
  controller {gains (``original`` | ``new``), kp, kd, headway, feedforward}, lead, cruise {kp, kd}
  (``lead: cruise`` only), per_vehicle {index: {vehicle: {...}, controller: {...}}} for a
  heterogeneous convoy (index 1..N; keys override the common ones for that vehicle).
  Explicit kp / kd override the gain set named by ``gains``.
* ``simulation``: dt [s] (default 1 ms), duration [s] (default: `platoon.simulate.default_duration`).
* ``description``: free text (the paper's figure caption); ``name``: label (default: file stem).

Composition: ``extends`` names a base file (relative to the extending file; where there is no such
file, a packaged scenario of that name: ``extends: base.yaml`` or ``extends: fig16`` works from
anywhere, a local file of the same name winning); mappings merge key
by key, the extending file winning; a key set to ``null`` is removed (back to the default).
``--set key=value`` overrides (`load_scenario`'s ``overrides``) apply last, values parsed as YAML.

Errors: every problem is collected and reported at once as `ScenarioError` (a ValueError), one
line each, naming the file that set the key::

    scenarios/x.yaml: platoon.controler: unknown key (did you mean controller?)
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from profiles import VelocityProfile

from .composition import ScenarioError, apply_overrides, display, read, resolve
from .model import MAX_DELAY, Platoon
from .response import ConvoyResponse
from .schema import SIMULATION_KEYS, TOP_KEYS, Checker, show, validate_platoon, validate_profile
from .simulate import default_duration, simulate


@dataclass(frozen=True, eq=False)
class Scenario:
    """A loaded scenario: the desired profile, the platoon and the grid.

    Attributes
    ----------
    name : str
        Label (``name:`` key or the file stem).
    source : str
        The file it was read from.
    description : str
        Free text, e.g. the paper's figure caption.
    profile : VelocityProfile
        Desired lead motion on the grid dt.
    platoon : Platoon
    dt : float [s]
    duration : float [s]
        Simulated horizon (the default tail applied when the file gives none).
    config : dict
        The merged configuration after ``extends`` and overrides.
    """

    name: str
    source: str
    description: str
    profile: VelocityProfile
    platoon: Platoon
    dt: float
    duration: float
    config: dict = field(default_factory=dict, repr=False)

    def simulate(self, store: bool = True) -> ConvoyResponse:
        """Run `platoon.simulate` on this scenario."""
        return simulate(self.profile, self.platoon, dt=self.dt, duration=self.duration, store=store)


#: Builds a scenario's profile: (checker, top-level mapping, dt [s], platoon or None) -> profile or
#: None, the problems added to the checker. `validate_profile` by default; a sweep passes one that
#: caches profiles across cases and solves convoy-aware leads for each case's convoy.
ProfileBuilder = Callable[[Checker, dict, "float | None", "Platoon | None"], "VelocityProfile | None"]


def load_scenario(path_or_name: str | os.PathLike, overrides: list[str] | tuple[str, ...] = ()) -> Scenario:
    """Load, compose and validate a scenario (module notes).

    Parameters
    ----------
    path_or_name : path or str
        A YAML file, or the name of a packaged scenario (``"fig14"``; see `platoon.composition.packaged_names`).
    overrides : list of str
        ``key=value`` items (the CLI's ``--set``), dotted keys, values parsed as YAML, applied last.

    Raises
    ------
    ScenarioError
        Listing every problem, one line each, naming the file (or ``--set``) and the key.
    """
    path = resolve(path_or_name)
    problems: list[str] = []
    cfg, prov = read(path, (), problems)
    if problems:  # unreadable files: checking the keys would only add noise
        raise ScenarioError(problems)
    apply_overrides(cfg, prov, list(overrides), problems)
    return scenario_from_config(cfg, source=display(path), name=path.stem, base_dir=path.parent, prov=prov,
                                problems=problems)


def scenario_from_config(cfg: dict, *, source: str = "scenario", name: str = "scenario",
                         base_dir: str | os.PathLike = ".", prov: dict | None = None,
                         problems: list[str] | None = None, profile: ProfileBuilder | None = None) -> Scenario:
    """Validate a composed configuration (``extends`` merged, overrides applied) into a `Scenario`.

    The one place where a scenario's keys are checked: `load_scenario` reads a file and calls it;
    `evaluation.sweep` calls it for every case of a sweep without writing files.

    Parameters
    ----------
    cfg : dict
        The configuration (the keys of the module notes).
    source : str
        Named in every problem (a file, or "sweep case ...").
    name : str
        The scenario's name where `cfg` gives none.
    base_dir : path
        Folder against which a ``csv`` profile's file is resolved.
    prov : dict, optional
        Which file set each key (`platoon.composition.read`), so that problems name it.
    problems : list of str, optional
        Problems found before (composition, overrides), reported with the rest.
    profile : callable, optional
        Builds the profile (`ProfileBuilder`); default `platoon.schema.validate_profile`.

    Raises
    ------
    ScenarioError
        Listing every problem, one line each.
    """
    ck = Checker(prov or {}, source)
    ck.problems = problems if problems is not None else []
    top = ck.keys(cfg, (), TOP_KEYS)
    description = top.get("description", "")
    if not isinstance(description, str):
        ck.add(("description",), f"must be a string, got {show(description)}")
    name = top.get("name", name)
    if not isinstance(name, str) or not name:
        ck.add(("name",), f"must be a non-empty string, got {show(name)}")
    sim = ck.keys(top.get("simulation"), ("simulation",), SIMULATION_KEYS)
    dt = ck.number(sim, ("simulation",), "dt") if "dt" in sim else 1e-3
    duration = ck.number(sim, ("simulation",), "duration") if "duration" in sim else None
    plat = validate_platoon(ck, top)
    if profile is None:
        prof = validate_profile(ck, top, dt, Path(base_dir))
    else:
        prof = profile(ck, top, dt, plat)
    if dt is not None:
        for key, delay in ck.delays:
            if (isinstance(delay, bool) or not isinstance(delay, (int, float)) or not 0 <= delay <= MAX_DELAY
                    or not math.isfinite(delay)):
                continue  # out of range: the vehicle's own check names it
            steps = delay / dt
            if abs(steps - round(steps)) > 1e-6 * max(1.0, steps):
                ck.add(("simulation", "dt"), f"{dt:g} s does not divide the delay {delay:g} s "
                                             f"({'.'.join(map(str, key))}.delay: {steps:.4g} steps); "
                                             f"choose dt = delay / k for a whole k")
                break
    if prof is not None and duration is not None and duration < prof.duration - 1e-9:
        ck.add(("simulation", "duration"), f"must be >= the profile's duration {prof.duration:g} s, "
                                           f"got {duration:g} s")
    if prof is not None and plat is not None and duration is None:
        duration = default_duration(prof, plat)
    if ck.problems:
        raise ScenarioError(ck.problems)
    return Scenario(name=name, source=source, description=description, profile=prof, platoon=plat, dt=dt,
                    duration=float(duration), config=cfg)


__all__ = ["Scenario", "load_scenario", "scenario_from_config", "ProfileBuilder"]
