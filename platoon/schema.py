"""The scenario schema: every key of a scenario checked, and all problems reported at once.

`validate` takes the merged configuration of `platoon.composition` and builds the profile and
the platoon, collecting every problem as one line that names the file (or ``--set``) that set
the key, the key and the allowed range, e.g.
``scenarios/x.yaml: platoon.controler: unknown key (did you mean controller?)``. Keys by section
are listed in `platoon.scenario`.
"""

from __future__ import annotations

import difflib
import math
from pathlib import Path
from typing import Any

from profiles import VelocityProfile, cycles
from profiles.cycles import METHODS
from profiles.errors import ProfileError
from profiles.limits import OBJECTIVES

from .composition import display
from .model import (DEFAULT_FEEDFORWARD, FEEDFORWARDS, GAIN_SETS, LEADS, STANDSTILLS, Controller, Platoon,
                    PlatoonError, Vehicle)

KINDS = ("step", "ramp", "smooth", "cycle", "csv", "optimal")
#: The keys each profile kind takes besides ``kind`` (the sweep names its axes from these).
KIND_KEYS = {
    "step": ("distance", "vmax"),
    "ramp": ("distance", "vmax", "accel", "decel"),
    "smooth": ("distance", "vmax", "peak_accel", "peak_decel", "rise_time", "fall_time"),
    "cycle": ("name", "window", "method"),
    "csv": ("file", "window", "speed_unit", "method"),
    "optimal": ("distance", "limits", "objective", "travel_time"),
}
_UNITS = {"distance": "m", "vmax": "m/s", "accel": "m/s^2", "decel": "m/s^2", "peak_accel": "m/s^2",
          "peak_decel": "m/s^2", "rise_time": "s", "fall_time": "s", "travel_time": "s", "max_speed": "m/s",
          "max_accel": "m/s^2", "max_decel": "m/s^2", "max_jerk": "m/s^3", "length": "m", "standstill_gap": "m",
          "lag": "s", "delay": "s", "kp": "1/s^2", "kd": "1/s", "headway": "s", "dt": "s", "duration": "s"}
TOP_KEYS = ("description", "extends", "name", "profile", "platoon", "simulation")
PLATOON_KEYS = ("vehicles", "vehicle", "controller", "lead", "cruise", "per_vehicle")
VEHICLE_KEYS = ("length", "standstill_gap", "lag", "delay", "max_accel", "max_decel", "standstill")
#: Most vehicles a scenario may hold (a budget: the work grows as vehicles x samples).
MAX_VEHICLES = 10_000
CONTROLLER_KEYS = ("gains", "kp", "kd", "headway", "feedforward")
CRUISE_KEYS = ("kp", "kd")
SIMULATION_KEYS = ("dt", "duration")
LIMIT_KEYS = ("max_speed", "max_accel", "max_decel", "max_jerk")
SPEED_UNITS = tuple(cycles.SPEED_UNITS)
DEFAULT_HEADWAY = 0.6
DEFAULT_GAINS = "new"


class Checker:
    def __init__(self, prov: dict, default_src: str):
        self.prov = prov
        self.default_src = default_src
        self.problems: list[str] = []
        self.delays: list[tuple[tuple, float]] = []

    def src(self, path: tuple) -> str:
        for k in range(len(path), 0, -1):
            if path[:k] in self.prov:
                return self.prov[path[:k]]
        return self.default_src

    def add(self, path: tuple, msg: str, src: str | None = None) -> None:
        key = ".".join(str(p) for p in path)
        self.problems.append(f"{src or self.src(path)}: {key + ': ' if key else ''}{msg}")

    def keys(self, node: Any, path: tuple, allowed: tuple, other: dict | None = None) -> dict:
        """The mapping at path (or {}), reporting unknown keys with a suggestion."""
        if node is None:
            return {}
        if not isinstance(node, dict):
            self.add(path, f"must be a mapping with keys {', '.join(allowed)}, got {show(node)}")
            return {}
        for key in node:
            if key in allowed:
                continue
            if not isinstance(key, str):
                self.add((*path, key), "unknown key")
                continue
            users = [k for k, ks in (other or {}).items() if key in ks]
            if users:
                self.add((*path, key), f"not used by this kind (used by kind {', '.join(users)})")
                continue
            close = difflib.get_close_matches(key, allowed, n=1, cutoff=0.6)
            hint = f"did you mean {close[0]}?" if close else f"allowed: {', '.join(allowed)}"
            self.add((*path, key), f"unknown key ({hint})")
        return {k: v for k, v in node.items() if k in allowed}

    def number(self, node: dict, path: tuple, key: str, *, low: float | None = 0.0, strict: bool = True,
               required: bool = False) -> float | None:
        if key not in node:
            if required:
                self.add((*path, key), "missing")
            return None
        val = node[key]
        unit = _UNITS.get(key, "")
        if low is None:
            limit = ""
        else:
            limit = f" {'>' if strict else '>='} {low:g}{' ' + unit if unit else ''}"
        if isinstance(val, bool) or not isinstance(val, (int, float)):
            self.add((*path, key), f"must be a number{limit}, got {show(val)}")
            return None
        if not math.isfinite(val) or (low is not None and (val <= low if strict else val < low)):
            self.add((*path, key), f"must be{limit or ' finite'}, got {val:g}")
            return None
        return float(val)

    def choice(self, node: dict, path: tuple, key: str, choices: tuple, default: str | None = None) -> str | None:
        if key not in node:
            return default
        val = node[key]
        if val not in choices:
            close = difflib.get_close_matches(str(val), choices, n=1, cutoff=0.6)
            hint = f" (did you mean {close[0]}?)" if close else ""
            self.add((*path, key), f"must be one of {', '.join(choices)}, got {show(val)}{hint}")
            return None
        return val

    def string(self, node: dict, path: tuple, key: str) -> str | None:
        if key not in node:
            return None
        val = node[key]
        if not isinstance(val, str) or not val.strip():
            self.add((*path, key), f"must be a non-empty string, got {show(val)}")
            return None
        return val


def show(val: Any) -> str:
    if isinstance(val, str):
        return repr(val)
    if isinstance(val, (dict, list)):
        return f"a {'mapping' if isinstance(val, dict) else 'list'}"
    return repr(val)


def _vehicle(ck: Checker, node: Any, path: tuple, base: dict) -> dict | None:
    node = ck.keys(node, path, VEHICLE_KEYS)
    out = dict(base)
    ok = True
    if "standstill" in node:
        mode = ck.choice(node, path, "standstill", STANDSTILLS)
        ok &= mode is not None
        out["standstill"] = mode
    for key in VEHICLE_KEYS[:-1]:
        if key in node:
            strict = key not in ("length", "delay")
            val = ck.number(node, path, key, strict=strict)
            ok &= val is not None
            out[key] = val
    return out if ok else None


def _controller(ck: Checker, node: Any, path: tuple, base: dict) -> dict | None:
    node = ck.keys(node, path, CONTROLLER_KEYS)
    out = dict(base)
    ok = True
    if "gains" in node:
        g = ck.choice(node, path, "gains", tuple(GAIN_SETS))
        if g is None:
            ok = False
        else:
            out.update(GAIN_SETS[g])
    for key, strict in (("kp", True), ("kd", False), ("headway", False)):
        if key in node:
            val = ck.number(node, path, key, strict=strict)
            ok &= val is not None
            out[key] = val
    if "feedforward" in node:
        ff = ck.choice(node, path, "feedforward", FEEDFORWARDS)
        ok &= ff is not None
        out["feedforward"] = ff
    return out if ok else None


def validate_platoon(ck: Checker, cfg: dict) -> Platoon | None:
    path = ("platoon",)
    node = ck.keys(cfg.get("platoon"), path, PLATOON_KEYS)
    n = node.get("vehicles", 5)
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_VEHICLES:
        ck.add((*path, "vehicles"), f"must be an integer in 1..{MAX_VEHICLES:,} (the budget: the work grows as "
                                    f"vehicles x samples), got {show(n)}")
        n = None
    lead = ck.choice(node, path, "lead", LEADS, default="virtual")
    veh = _vehicle(ck, node.get("vehicle"), (*path, "vehicle"), {})
    ctl = _controller(ck, node.get("controller"), (*path, "controller"),
                      {**GAIN_SETS[DEFAULT_GAINS], "headway": DEFAULT_HEADWAY, "feedforward": DEFAULT_FEEDFORWARD})
    cruise = ck.keys(node.get("cruise"), (*path, "cruise"), CRUISE_KEYS)
    ckw = {}
    if "kp" in cruise:
        ckw["cruise_kp"] = ck.number(cruise, (*path, "cruise"), "kp")
    if "kd" in cruise:
        ckw["cruise_kd"] = ck.number(cruise, (*path, "cruise"), "kd", strict=False)
    if cruise and lead != "cruise" and lead is not None:
        ck.add((*path, "cruise"), "only used with platoon.lead: cruise")
    per = node.get("per_vehicle") or {}
    specs: dict[int, tuple[dict | None, dict | None]] = {}
    if not isinstance(per, dict):
        ck.add((*path, "per_vehicle"), f"must be a mapping from vehicle number to settings, got {show(per)}")
        per = {}
    for idx, sub in per.items():
        ppath = (*path, "per_vehicle", idx)
        if isinstance(idx, str) and idx.strip().isdigit():  # from --set, keys are text
            idx = int(idx)
        if isinstance(idx, bool) or not isinstance(idx, int) or (n is not None and not 1 <= idx <= n):
            ck.add(ppath, f"vehicle number must be an integer in 1..{n if n is not None else 'N'}")
            continue
        sub = ck.keys(sub, ppath, ("vehicle", "controller"))
        specs[idx] = (_vehicle(ck, sub.get("vehicle"), (*ppath, "vehicle"), veh or {}) if "vehicle" in sub else veh,
                      _controller(ck, sub.get("controller"), (*ppath, "controller"), ctl or {})
                      if "controller" in sub else ctl)
    raw_vehicle = node.get("vehicle") if isinstance(node.get("vehicle"), dict) else {}
    ck.delays = [((*path, "vehicle"), raw_vehicle.get("delay", Vehicle().delay))]
    for i, sub in (per.items() if isinstance(per, dict) else ()):
        i = int(i) if isinstance(i, str) and i.strip().isdigit() else i
        if isinstance(sub, dict) and isinstance(sub.get("vehicle"), dict) and "delay" in sub["vehicle"]:
            ck.delays.append(((*path, "per_vehicle", i, "vehicle"), sub["vehicle"]["delay"]))
    if n is None or veh is None or ctl is None or lead is None or None in ckw.values():
        return None
    vehicles, controllers = [], []
    ok = True
    for i in range(1, n + 1):
        vspec, cspec = specs.get(i, (veh, ctl))
        if vspec is None or cspec is None:
            ok = False
            continue
        for cls, spec, common, key, out in ((Vehicle, vspec, veh, "vehicle", vehicles),
                                            (Controller, cspec, ctl, "controller", controllers)):
            own = i in specs and spec is not common
            where = (*path, "per_vehicle", i, key) if own else (*path, key)
            try:
                out.append(cls(**spec))
            except PlatoonError as exc:
                ok = False
                if i == 1 or own:  # a problem of the common settings is named once, at vehicle 1
                    for f, msg in exc.problems:
                        ck.add((*where, f), msg)
    if not ok:
        return None
    try:
        return Platoon(vehicles=tuple(vehicles), controllers=tuple(controllers), lead=lead, **ckw)
    except PlatoonError as exc:
        for f, msg in exc.problems:
            ck.add((*path, f), msg)
        return None


def _window(ck: Checker, node: dict, path: tuple) -> tuple[float, float] | None:
    if "window" not in node:
        return None
    w = node["window"]
    if (not isinstance(w, list) or len(w) != 2
            or not all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in w)
            or not 0 <= w[0] < w[1]):
        ck.add((*path, "window"), f"must be [t_start, t_end] in seconds with 0 <= t_start < t_end, got {show(w)}")
        return None
    return float(w[0]), float(w[1])


def validate_profile(ck: Checker, cfg: dict, dt: float | None, base_dir: Path) -> VelocityProfile | None:
    path = ("profile",)
    raw = cfg.get("profile")
    if raw is None:
        ck.add(path, f"missing: give a profile with kind one of {', '.join(KINDS)}")
        return None
    if not isinstance(raw, dict):
        ck.add(path, f"must be a mapping with a kind ({', '.join(KINDS)}), got {show(raw)}")
        return None
    kind = raw.get("kind")
    if kind not in KINDS:
        close = difflib.get_close_matches(str(kind), KINDS, n=1, cutoff=0.6)
        hint = f" (did you mean {close[0]}?)" if close else ""
        ck.add((*path, "kind"), f"{'missing' if kind is None else 'unknown kind ' + show(kind)}: must be one of "
                                f"{', '.join(KINDS)}{hint}")
        return None
    allowed = ("kind", *KIND_KEYS[kind])
    other = {k: v for k, v in KIND_KEYS.items() if k != kind}
    node = ck.keys(raw, path, allowed, other)
    n0 = len(ck.problems)
    kw: dict[str, Any] = {}
    for key in KIND_KEYS[kind]:
        if key in ("name", "window", "method", "file", "speed_unit", "limits", "objective"):
            continue
        val = ck.number(node, path, key)
        if val is not None:
            kw[key] = val
    window = _window(ck, node, path)
    method = ck.choice(node, path, "method", METHODS, default="smoothed")
    if dt is None or len(ck.problems) > n0:
        return None
    import profiles  # the analytic profiles; cycles and the optimiser are imported when used

    def fail(key: str, exc: Exception) -> None:
        msg = str(exc)
        ck.add((*path, key) if key else path, msg)

    try:
        if kind in ("step", "ramp", "smooth"):
            fn = {"step": profiles.step, "ramp": profiles.ramp, "smooth": profiles.cubic}[kind]
            return fn(dt=dt, **kw)
        if kind in ("cycle", "csv"):
            if kind == "cycle":
                name = ck.string(node, path, "name")
                if name is None:
                    if "name" not in node:
                        ck.add((*path, "name"), f"missing: one of {', '.join(cycles.names())}")
                    return None
                if name.lower() not in cycles.names():
                    close = difflib.get_close_matches(name.lower(), cycles.names(), n=1, cutoff=0.6)
                    hint = f" (did you mean {close[0]}?)" if close else ""
                    ck.add((*path, "name"), f"unknown cycle {name!r}: must be one of {', '.join(cycles.names())}{hint}")
                    return None
                prof = cycles.load(name, dt, method=method)
            else:
                file = ck.string(node, path, "file")
                unit = ck.choice(node, path, "speed_unit", SPEED_UNITS)
                if file is None:
                    if "file" not in node:
                        ck.add((*path, "file"), "missing: a CSV file with time and speed columns")
                    return None
                target = base_dir / file
                if not target.is_file():
                    ck.add((*path, "file"), f"no such file {display(target)} (paths are relative to the scenario file)")
                    return None
                try:
                    prof = cycles.load(str(target), dt, speed_unit=unit, method=method)
                except ProfileError as exc:
                    fail("file", exc)
                    return None
            if window is not None:
                if window[1] > prof.duration + 1e-9:
                    ck.add((*path, "window"), f"end {window[1]:g} s is past the trace's end {prof.duration:g} s")
                    return None
                prof = prof.window(*window)
            return prof
        # optimal
        return _optimal(ck, node, path, kw, dt)
    except ProfileError as exc:
        fail("", exc)
        return None


def _optimal(ck: Checker, node: dict, path: tuple, kw: dict, dt: float) -> VelocityProfile | None:
    lpath = (*path, "limits")
    lim = ck.keys(node.get("limits"), lpath, LIMIT_KEYS)
    if "limits" not in node:
        ck.add(lpath, f"missing: a mapping with {', '.join(LIMIT_KEYS)}")
    vals = {k: ck.number(lim, lpath, k, required=k != "max_jerk") for k in LIMIT_KEYS}
    objective = ck.choice(node, path, "objective", OBJECTIVES, default="jerk")
    if "distance" not in kw:
        ck.add((*path, "distance"), "missing: distance between the stops [m]")
    if objective is None or any(vals[k] is None for k in LIMIT_KEYS[:3]) or "distance" not in kw:
        return None
    try:
        from profiles.limits import ProfileLimits
        from profiles.optimal import solve_profile
    except ImportError as exc:
        if exc.name not in ("casadi", "profiles.optimal", "profiles.limits"):
            raise  # a broken module, not a missing one: say so with its own traceback
        ck.add((*path, "kind"), f"optimal needs {exc.name}, which is not installed")
        return None
    limits = ProfileLimits(**vals)
    try:
        return solve_profile(kw["distance"], limits, objective, kw.get("travel_time"), dt=dt)
    except ProfileError as exc:
        ck.add(path, str(exc))
    except RuntimeError as exc:  # profiles.ocp.OptimisationError: the solver failed
        ck.add(path, f"optimisation failed ({exc})")
    return None




__all__ = ["Checker", "validate_platoon", "validate_profile", "show", "KINDS", "KIND_KEYS", "TOP_KEYS", "SIMULATION_KEYS"]
