"""The sweep specification: a base scenario, axes of scenario keys and a way to combine them.

A sweep file (YAML, read as strictly as a scenario: `platoon.composition`'s loader, one line per
problem with a suggestion)::

    description: "gains x headway behind the smooth lead of Fig. 16"
    base: fig16                      # a packaged scenario name, or a file relative to this one
    set:                             # optional overrides of the base, as `--set key=value`
      simulation.dt: 0.002
    axes:                            # scenario keys (anything --set takes) and their values
      platoon.controller.kp: {linspace: [0.05, 1.0, 12]}     # start, stop, count
      platoon.controller.kd: {range: [0.2, 2.0, 0.2]}        # start, stop (inclusive), step
      platoon.controller.headway: [0.3, 0.6, 0.9]            # a list
      platoon.vehicle.lag: {logspace: [0.1, 1.0, 5]}         # geometric: start, stop, count
      profile.kind: [step, ramp, smooth, optimal, convoy-optimal]
    mode: grid                       # grid | zip | random | latin  (random/latin: n and seed)
    n: 200
    seed: 1
    stability: full                  # full (exact) | fast (grid sup|Gamma|, no minimum headway) | none
    dspec: {sigma: 0.5, zeta: 0.866, omega_max: 20}   # D-region of the margin [1/s], [-], [rad/s]
    optimal: {max_accel: 2.5, max_decel: 2.5, max_jerk: 0.4}   # limits of optimised leads
    per_vehicle: false               # also one row per case and vehicle
    chunk_size: 10                   # cases per task (default: from the number of cases)

In ``random`` and ``latin`` mode an axis may also be continuous, ``{uniform: [lo, hi]}`` or
``{loguniform: [lo, hi]}``; a discrete axis (list, range, linspace, logspace) is then sampled by
index. ``profile.kind`` replaces the whole profile section by one of that kind over the base's
distance [m] and speed limit [m/s] (``optimal``: `profiles.optimal.solve_profile`, jerk^2
objective, at the smooth profile's travel time; ``convoy-optimal``:
`evaluation.convoy_optimal.convoy_optimal_profile` for each case's own convoy, within the smooth
profile's travel time).
"""

from __future__ import annotations

import difflib
import hashlib
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import EvaluationError

#: Combination modes.
MODES = ("grid", "zip", "random", "latin")
#: Values of the ``stability`` key: which design measures each case gets.
STABILITY = ("full", "fast", "none")
#: Lead kinds a ``profile.kind`` axis may name.
PROFILE_KINDS = ("step", "ramp", "smooth", "optimal", "convoy-optimal")
#: Keys of a sweep file.
SPEC_KEYS = ("description", "base", "set", "axes", "mode", "n", "seed", "stability", "dspec", "optimal",
             "per_vehicle", "chunk_size")
#: Value generators of an axis.
GENERATORS = ("range", "linspace", "logspace", "uniform", "loguniform")
#: Most values of one axis, and most random/latin samples (a budget; the case count itself is
#: bounded by ``--max-cases``).
MAX_AXIS_VALUES = 10**6
MAX_SAMPLES = 10**7
OPTIMAL_KEYS = ("max_accel", "max_decel", "max_jerk", "objective")
DSPEC_KEYS = ("sigma", "zeta", "omega_max")
#: Scenario keys an axis may name, by section (`platoon.schema`); per-vehicle keys are
#: ``platoon.per_vehicle.<i>.vehicle.<key>`` and ``platoon.per_vehicle.<i>.controller.<key>``.
_SCENARIO_KEYS = None


class SweepError(EvaluationError):
    """A sweep file or argument is invalid; ``problems`` holds one line per problem."""

    def __init__(self, problems: list[str] | str):
        self.problems = [problems] if isinstance(problems, str) else list(problems)
        super().__init__("\n".join(self.problems))


def scenario_keys() -> tuple[str, ...]:
    """Every dotted scenario key an axis may name (per-vehicle keys with ``<i>`` for the index)."""
    global _SCENARIO_KEYS
    if _SCENARIO_KEYS is None:
        from platoon import schema as s

        keys = ["profile.kind"]
        for kind_keys in s.KIND_KEYS.values():
            keys += [f"profile.{k}" for k in kind_keys if k != "limits"]
        keys += [f"profile.limits.{k}" for k in s.LIMIT_KEYS]
        keys += [f"platoon.{k}" for k in ("vehicles", "lead")]
        keys += [f"platoon.vehicle.{k}" for k in s.VEHICLE_KEYS]
        keys += [f"platoon.controller.{k}" for k in s.CONTROLLER_KEYS]
        keys += [f"platoon.cruise.{k}" for k in s.CRUISE_KEYS]
        keys += [f"platoon.per_vehicle.<i>.vehicle.{k}" for k in s.VEHICLE_KEYS]
        keys += [f"platoon.per_vehicle.<i>.controller.{k}" for k in s.CONTROLLER_KEYS]
        keys += [f"simulation.{k}" for k in s.SIMULATION_KEYS]
        _SCENARIO_KEYS = tuple(dict.fromkeys(keys))
    return _SCENARIO_KEYS


def check_axis_key(key: Any, where: str) -> str | None:
    """None if `key` is a scenario key an axis may name, else the problem (with a suggestion)."""
    if not isinstance(key, str) or not key.strip():
        return f"{where}: axis keys must be dotted scenario keys, e.g. platoon.controller.headway, got {key!r}"
    parts = key.split(".")
    generic = key
    if len(parts) >= 3 and parts[:2] == ["platoon", "per_vehicle"]:
        if not parts[2].isdigit() or int(parts[2]) < 1:
            return f"{where}: {key}: the vehicle number must be an integer >= 1 (platoon.per_vehicle.<i>...)"
        generic = ".".join(["platoon", "per_vehicle", "<i>", *parts[3:]])
    keys = scenario_keys()
    if generic in keys:
        return None
    close = difflib.get_close_matches(generic, keys, n=1, cutoff=0.6)
    hint = f"did you mean {close[0].replace('<i>', parts[2]) if '<i>' in close[0] and len(parts) > 2 else close[0]}?" \
        if close else "an axis takes any key --set takes, e.g. platoon.controller.kp"
    return f"{where}: {key}: unknown scenario key ({hint})"


@dataclass(frozen=True)
class Axis:
    """One axis: its scenario key and either finite ``values`` or a continuous ``interval``.

    Attributes
    ----------
    key : str
        Dotted scenario key (``platoon.controller.kp``), as ``--set`` takes it.
    values : tuple
        The values in order (Python floats, ints, strings or bools); empty for a continuous axis.
    interval : tuple of float, optional
        (lo, hi) of a continuous axis (random and latin modes only).
    log : bool
        A continuous axis sampled uniformly in log(value).
    """

    key: str
    values: tuple = ()
    interval: tuple[float, float] | None = None
    log: bool = False

    @property
    def continuous(self) -> bool:
        return self.interval is not None

    @property
    def size(self) -> int:
        return len(self.values)

    def dtype(self) -> str:
        """The column type of the axis: ``float64``, ``int64``, ``bool`` or ``string``."""
        if self.continuous:
            return "float64"
        kinds = {type(v) for v in self.values}
        if kinds == {bool}:
            return "bool"
        if kinds <= {int}:
            return "int64"
        if kinds <= {int, float}:
            return "float64"
        return "string"


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep specification (module notes).

    Attributes
    ----------
    base : str
        The base scenario as given (packaged name or path).
    base_path : str
        The base scenario's file.
    overrides : tuple of str
        ``key=value`` overrides of the base (the spec's ``set`` and then the command's ``--set``).
    axes : tuple of Axis
    mode : str
        grid | zip | random | latin.
    n : int or None
        Samples of random / latin mode.
    seed : int
    stability : str
        full | fast | none.
    dspec : dict
        sigma [1/s], zeta [-], omega_max [rad/s] of the D-stability margin.
    optimal : dict
        Limits of optimised leads: max_accel, max_decel [m/s^2], max_jerk [m/s^3] (None: the
        defaults of `evaluation.pareto`), objective.
    per_vehicle : bool
    chunk_size : int or None
    description : str
    source : str
        The file the spec was read from ('' for a spec given as a mapping).
    """

    base: str
    base_path: str
    overrides: tuple[str, ...]
    axes: tuple[Axis, ...]
    mode: str = "grid"
    n: int | None = None
    seed: int = 0
    stability: str = "full"
    dspec: dict = field(default_factory=dict)
    optimal: dict = field(default_factory=dict)
    per_vehicle: bool = False
    chunk_size: int | None = None
    description: str = ""
    source: str = ""

    @property
    def keys(self) -> tuple[str, ...]:
        return tuple(a.key for a in self.axes)

    def n_cases(self) -> int:
        """Number of cases the combination mode yields."""
        if self.mode == "grid":
            return math.prod(a.size for a in self.axes)
        if self.mode == "zip":
            return self.axes[0].size
        return int(self.n)

    def digest(self) -> str:
        """A hash of everything that decides the cases and their rows (hex, 16 characters)."""
        doc = {"base": self.base_path_key(), "overrides": list(self.overrides),
               "axes": [[a.key, list(a.values), list(a.interval) if a.interval else None, a.log] for a in self.axes],
               "mode": self.mode, "n": self.n, "seed": self.seed, "stability": self.stability, "dspec": self.dspec,
               "optimal": self.optimal, "per_vehicle": self.per_vehicle}
        return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()[:16]

    def base_path_key(self) -> str:
        from platoon.composition import scenario_folder

        p = Path(self.base_path).resolve()
        try:
            return "packaged:" + str(p.relative_to(Path(scenario_folder()).resolve()))
        except ValueError:
            return str(p)


# ---------------------------------------------------------------------------------------- reading
def sweep_folder() -> Path:
    """Folder of the packaged sweep specs (``scenarios/sweeps``, shipped as platoon.paper_scenarios)."""
    from platoon.composition import scenario_folder

    return Path(scenario_folder()) / "sweeps"


def packaged_sweeps() -> list[str]:
    """Names of the packaged sweep specs."""
    folder = sweep_folder()
    return sorted(p.name[:-5] for p in folder.glob("*.yaml")) if folder.is_dir() else []


def resolve_spec(path_or_name: str | os.PathLike) -> Path:
    """The file of a sweep spec given by path or by packaged name."""
    p = Path(path_or_name)
    if p.is_file():
        return p
    text = str(path_or_name)
    stem = text[:-5] if text.endswith(".yaml") else text
    if "/" not in text and os.sep not in text and (sweep_folder() / f"{stem}.yaml").is_file():
        return sweep_folder() / f"{stem}.yaml"
    names = packaged_sweeps()
    close = difflib.get_close_matches(stem, names, n=1, cutoff=0.6)
    hint = f"; did you mean {close[0]}?" if close else ""
    raise SweepError(f"{text}: no such sweep file, and no packaged sweep of that name (packaged: "
                     f"{', '.join(names) or 'none'}){hint}")


def load_spec(source: Any, overrides: list[str] | tuple[str, ...] = ()) -> SweepSpec:
    """Read and validate a sweep spec: a file, a packaged sweep name, or a mapping.

    Parameters
    ----------
    source : path, str or dict
        A YAML file, a packaged sweep's name (``scenarios/sweeps``), or the spec as a mapping
        (a ``base`` file then relative to the working folder).
    overrides : list of str
        ``key=value`` overrides of the base scenario, applied after the spec's ``set``.

    Raises
    ------
    SweepError
        Every problem, one line each, naming the file and the key.
    """
    from platoon.composition import ScenarioError, display, load_yaml

    if isinstance(source, dict):
        doc, src, folder = source, "sweep", Path(".")
    else:
        path = resolve_spec(source)
        src, folder = display(path), path.parent
        try:
            doc = load_yaml(path, src)  # the scenarios' reader: the same checks, the same messages
        except ScenarioError as exc:
            raise SweepError(exc.problems) from None
    if not isinstance(doc, dict):
        raise SweepError(f"{src}: must be a mapping with keys base, axes, mode ..., got {type(doc).__name__}")
    return _validate(doc, src, folder, list(overrides))


def _validate(doc: dict, src: str, folder: Path, extra: list[str]) -> SweepSpec:
    from platoon.composition import ScenarioError, resolve

    problems: list[str] = []
    add = problems.append
    for key in doc:
        if key not in SPEC_KEYS:
            close = difflib.get_close_matches(str(key), SPEC_KEYS, n=1, cutoff=0.6)
            add(f"{src}: {key}: unknown key ({'did you mean ' + close[0] + '?' if close else 'allowed: ' + ', '.join(SPEC_KEYS)})")
    description = doc.get("description", "")
    if not isinstance(description, str):
        add(f"{src}: description: must be a string, got {description!r}")
    base = doc.get("base")
    base_path = ""
    if base is None:
        add(f"{src}: base: missing: a packaged scenario name (fig16 ...) or a scenario file")
    elif not isinstance(base, str) or not base.strip():
        add(f"{src}: base: must be a scenario name or file, got {base!r}")
    else:
        local = folder / base
        try:
            base_path = str(resolve(local if local.is_file() else base))
        except ScenarioError as exc:
            add(f"{src}: base: {exc.problems[0]}")
    overrides = _overrides(doc.get("set"), src, problems) + [str(x) for x in extra]
    axes = _axes(doc.get("axes"), src, problems)
    mode = doc.get("mode", "grid")
    if mode not in MODES:
        close = difflib.get_close_matches(str(mode), MODES, n=1, cutoff=0.5)
        add(f"{src}: mode: must be one of {', '.join(MODES)}, got {mode!r}"
            + (f" (did you mean {close[0]}?)" if close else ""))
        mode = None
    n = doc.get("n")
    seed = doc.get("seed", 0)
    if mode in ("random", "latin"):
        if n is None:
            add(f"{src}: n: missing: the number of samples of {mode} mode")
        elif isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_SAMPLES:
            add(f"{src}: n: must be an integer in 1..{MAX_SAMPLES:,}, got {n!r}")
            n = None
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            add(f"{src}: seed: must be an integer >= 0, got {seed!r}")
    elif mode is not None:
        for key in ("n", "seed"):
            if key in doc:
                add(f"{src}: {key}: only used by random and latin mode (mode is {mode})")
        for a in axes:
            if a.continuous:
                add(f"{src}: axes: {a.key}: uniform and loguniform axes need mode random or latin (mode is {mode})")
        if mode == "zip" and axes and len({a.size for a in axes}) > 1:
            add(f"{src}: axes: zip mode needs axes of one length, got "
                + ", ".join(f"{a.key} {a.size}" for a in axes))
    stability = doc.get("stability", "full")
    if stability not in STABILITY:
        add(f"{src}: stability: must be one of {', '.join(STABILITY)}, got {stability!r}")
    dspec = _numbers(doc.get("dspec"), "dspec", DSPEC_KEYS, src, problems)
    if dspec:
        try:
            from platoon.design import DSpec

            DSpec(**dspec)
        except ValueError as exc:
            add(f"{src}: dspec: {exc}")
    optimal = _optimal(doc.get("optimal"), src, problems)
    per_vehicle = doc.get("per_vehicle", False)
    if not isinstance(per_vehicle, bool):
        add(f"{src}: per_vehicle: must be true or false, got {per_vehicle!r}")
    chunk = doc.get("chunk_size")
    if chunk is not None and (isinstance(chunk, bool) or not isinstance(chunk, int) or not 1 <= chunk <= 10_000):
        add(f"{src}: chunk_size: must be an integer in 1..10,000 (cases per task), got {chunk!r}")
    if problems:
        raise SweepError(problems)
    return SweepSpec(base=base, base_path=base_path, overrides=tuple(overrides), axes=tuple(axes), mode=mode,
                     n=n if mode in ("random", "latin") else None, seed=seed if mode in ("random", "latin") else 0,
                     stability=stability, dspec=dspec, optimal=optimal, per_vehicle=per_vehicle, chunk_size=chunk,
                     description=description, source=src)


def _overrides(node: Any, src: str, problems: list[str]) -> list[str]:
    """The spec's ``set`` as ``key=value`` items (a mapping of values, or a list of items)."""
    if node is None:
        return []
    if isinstance(node, list) and all(isinstance(x, str) and "=" in x for x in node):
        return list(node)
    if isinstance(node, dict):
        return [f"{k}={value_text(v)}" for k, v in node.items()]
    problems.append(f"{src}: set: must be a mapping of scenario keys to values, or a list of key=value, got {node!r}")
    return []


def value_text(v: Any) -> str:
    """A value as the YAML text ``--set`` parses back to the same value (floats round-trip)."""
    if isinstance(v, float) and not math.isfinite(v):
        return ".nan" if math.isnan(v) else (".inf" if v > 0 else "-.inf")
    return json.dumps(v)


def _numbers(node: Any, name: str, keys: tuple, src: str, problems: list[str]) -> dict:
    if node is None:
        return {}
    if not isinstance(node, dict):
        problems.append(f"{src}: {name}: must be a mapping with keys {', '.join(keys)}, got {node!r}")
        return {}
    out = {}
    for k, v in node.items():
        if k not in keys:
            close = difflib.get_close_matches(str(k), keys, n=1, cutoff=0.6)
            problems.append(f"{src}: {name}.{k}: unknown key ({'did you mean ' + close[0] + '?' if close else 'allowed: ' + ', '.join(keys)})")
        elif isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
            problems.append(f"{src}: {name}.{k}: must be a finite number >= 0, got {v!r}")
        else:
            out[k] = float(v)
    return out


def _optimal(node: Any, src: str, problems: list[str]) -> dict:
    from profiles.limits import OBJECTIVES

    if node is None:
        return {}
    objective = node.get("objective") if isinstance(node, dict) else None
    nums = _numbers({k: v for k, v in node.items() if k != "objective"} if isinstance(node, dict) else node,
                    "optimal", OPTIMAL_KEYS, src, problems)
    if objective is not None:
        if objective not in OBJECTIVES or objective == "time":
            problems.append(f"{src}: optimal.objective: must be one of "
                            f"{', '.join(o for o in OBJECTIVES if o != 'time')}, got {objective!r}")
        else:
            nums["objective"] = objective
    return nums


def _axes(node: Any, src: str, problems: list[str]) -> list[Axis]:
    add = problems.append
    if node is None:
        add(f"{src}: axes: missing: a mapping of scenario keys to values, e.g. platoon.controller.headway: [0.3, 0.6]")
        return []
    if not isinstance(node, dict) or not node:
        add(f"{src}: axes: must be a non-empty mapping of scenario keys to values, got {node!r}")
        return []
    out = []
    for key, spec in node.items():
        where = f"{src}: axes: {key}"
        bad = check_axis_key(key, f"{src}: axes")
        if bad:
            add(bad)
            continue
        axis = _axis(key, spec, where, problems)
        if axis is not None:
            if key == "profile.kind":
                for v in axis.values:
                    if v not in PROFILE_KINDS:
                        close = difflib.get_close_matches(str(v), PROFILE_KINDS, n=1, cutoff=0.5)
                        add(f"{where}: {v!r}: must be one of {', '.join(PROFILE_KINDS)}"
                            + (f" (did you mean {close[0]}?)" if close else ""))
            out.append(axis)
    return out


def _native(v: Any) -> Any:
    if isinstance(v, (np.floating,)):
        return float(v)
    if isinstance(v, (np.integer,)):
        return int(v)
    return v


def _axis(key: str, spec: Any, where: str, problems: list[str]) -> Axis | None:
    add = problems.append
    if isinstance(spec, list):
        if not spec:
            add(f"{where}: empty: give at least one value")
            return None
        for v in spec:
            if not isinstance(v, (str, int, float, bool)) or (isinstance(v, float) and not math.isfinite(v)):
                add(f"{where}: values must be finite numbers, strings or booleans, got {v!r}")
                return None
        if len(spec) > MAX_AXIS_VALUES:
            add(f"{where}: {len(spec):,} values, over the budget of {MAX_AXIS_VALUES:,}")
            return None
        return Axis(key, tuple(spec))
    if not isinstance(spec, dict) or len(spec) != 1:
        add(f"{where}: must be a list of values or one of {{range: [start, stop, step]}}, {{linspace: [start, stop, "
            f"n]}}, {{logspace: [start, stop, n]}}, {{uniform: [lo, hi]}}, {{loguniform: [lo, hi]}}; got {spec!r}")
        return None
    (gen, args), = spec.items()
    if gen not in GENERATORS:
        close = difflib.get_close_matches(str(gen), GENERATORS, n=1, cutoff=0.5)
        add(f"{where}: {gen}: unknown generator ({'did you mean ' + close[0] + '?' if close else 'one of ' + ', '.join(GENERATORS)})")
        return None
    want = 2 if gen in ("uniform", "loguniform") else 3
    if (not isinstance(args, list) or len(args) != want
            or not all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in args)):
        form = {"range": "[start, stop, step]", "linspace": "[start, stop, n]", "logspace": "[start, stop, n]",
                "uniform": "[lo, hi]", "loguniform": "[lo, hi]"}[gen]
        add(f"{where}: {gen}: must be {form} of finite numbers, got {args!r}")
        return None
    if gen in ("uniform", "loguniform"):
        lo, hi = float(args[0]), float(args[1])
        if not lo < hi or (gen == "loguniform" and lo <= 0):
            add(f"{where}: {gen}: needs {'0 < ' if gen == 'loguniform' else ''}lo < hi, got {args!r}")
            return None
        return Axis(key, (), (lo, hi), gen == "loguniform")
    a, b, c = args
    if gen == "range":
        if c == 0 or (b - a) * c < 0:
            add(f"{where}: range: the step must be non-zero and point from start to stop, got {args!r}")
            return None
        count = int(math.floor((b - a) / c + 1e-9)) + 1
        if count > MAX_AXIS_VALUES:
            add(f"{where}: range: {count:,} values, over the budget of {MAX_AXIS_VALUES:,}")
            return None
        if all(isinstance(x, int) for x in args):
            vals = tuple(int(a + k * c) for k in range(count))
        else:  # start + k step, rounded to 12 significant digits so 0.1 + 2 x 0.1 reads 0.3
            vals = tuple(float(f"{a + k * c:.12g}") for k in range(count))
        return Axis(key, vals)
    if isinstance(c, bool) or not isinstance(c, int) or not 1 <= c <= MAX_AXIS_VALUES:
        add(f"{where}: {gen}: the count must be an integer in 1..{MAX_AXIS_VALUES:,}, got {c!r}")
        return None
    if gen == "logspace" and (a <= 0 or b <= 0):
        add(f"{where}: logspace: start and stop are the values themselves and must be > 0, got {args!r}")
        return None
    vals = np.linspace(a, b, c) if gen == "linspace" else np.geomspace(a, b, c)
    return Axis(key, tuple(float(f"{_native(v):.12g}") for v in vals))


__all__ = ["SweepError", "SweepSpec", "Axis", "load_spec", "resolve_spec", "packaged_sweeps", "sweep_folder",
           "scenario_keys", "check_axis_key", "value_text", "MODES", "STABILITY", "PROFILE_KINDS"]
