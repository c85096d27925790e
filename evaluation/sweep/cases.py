"""The cases of a sweep, generated lazily: case i's parameters, its resolved scenario and its id.

Nothing here holds the whole case set: case i is decoded from its index (grid: mixed radix, the
last axis fastest; zip: the i-th value of every axis; random: uniforms from a stream seeded by
(seed, i // BLOCK); latin: one stratum permutation per axis, which is O(n) int64 per axis, and
the same uniform stream inside the strata), so the driver's memory is O(chunks in flight)
whatever the number of cases, and the cases do not depend on the chunk size or the workers.

A case's scenario is the base scenario (its file with ``extends`` merged and the spec's ``set``
and ``--set`` applied, exactly as `platoon.load_scenario` composes it) with every axis key set to
the case's value; its id is a hash of that resolved configuration and of what else decides the
row (scoring limits, stability options), so it is stable across runs, machines and chunkings.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
from dataclasses import dataclass
from typing import Any, Iterator

import numpy as np
from platoon.composition import copy_config

from .spec import SweepError, SweepSpec

#: Cases per block of the random stream: case i draws from the generator seeded (seed, i // BLOCK).
BLOCK = 4096
#: Keys of the configuration that label a scenario without changing its simulation: not hashed.
_LABELS = ("description", "name")


@dataclass(frozen=True)
class Case:
    """One case: its index in the generation order, its id and its axis values (axis order)."""

    index: int
    case_id: str
    params: tuple


class CaseSet:
    """The cases of a spec, decoded by index (module notes).

    Parameters
    ----------
    spec : SweepSpec
    base_cfg : dict
        The base scenario's composed configuration (`base_config`).
    salt : str
        Hashed into every case id with the configuration (limits, stability options).
    """

    def __init__(self, spec: SweepSpec, base_cfg: dict, salt: str = ""):
        self.spec = spec
        self.base_cfg = base_cfg
        self.salt = salt
        self.n = spec.n_cases()
        self._radix = [a.size for a in spec.axes]
        self._block: tuple[int, np.ndarray] | None = None
        self._perms: list[np.ndarray] | None = None
        self._canon: dict | None = None

    def __len__(self) -> int:
        return self.n

    # ------------------------------------------------------------------ parameters
    def _uniforms(self, i: int) -> np.ndarray:
        b = i // BLOCK
        if self._block is None or self._block[0] != b:
            rng = np.random.default_rng([self.spec.seed, b])
            self._block = (b, rng.random((BLOCK, len(self.spec.axes))))
        return self._block[1][i % BLOCK]

    def _strata(self) -> list[np.ndarray]:
        if self._perms is None:
            self._perms = [np.random.default_rng([self.spec.seed, 2**32 + k]).permutation(self.n)
                           for k in range(len(self.spec.axes))]
        return self._perms

    def params(self, i: int) -> tuple:
        """The axis values of case i (Python numbers and strings, axis order)."""
        axes = self.spec.axes
        if self.spec.mode == "grid":
            idx = []
            for size in reversed(self._radix):
                i, r = divmod(i, size)
                idx.append(r)
            return tuple(a.values[k] for a, k in zip(axes, reversed(idx)))
        if self.spec.mode == "zip":
            return tuple(a.values[i] for a in axes)
        u = self._uniforms(i)
        if self.spec.mode == "latin":
            u = np.array([(p[i] + uk) / self.n for p, uk in zip(self._strata(), u)])
        out = []
        for a, x in zip(axes, u):
            x = float(x)
            if a.continuous:
                lo, hi = a.interval
                out.append(math.exp(math.log(lo) + x * (math.log(hi) - math.log(lo))) if a.log else lo + x * (hi - lo))
            else:
                out.append(a.values[min(int(x * a.size), a.size - 1)])
        return tuple(out)

    # ------------------------------------------------------------------ scenarios and ids
    def config(self, params: tuple) -> dict:
        """The resolved scenario configuration of a case (`resolve_config`)."""
        return resolve_config(self.base_cfg, self.spec, params)

    def case(self, i: int) -> Case:
        """Case i with its id: `case_id` of its resolved configuration, computed from the
        canonical base by copying only the paths the axes change (the driver's share of the work
        per case, so a 10^6-case sweep's ids take seconds, not minutes)."""
        params = self.params(i)
        if self._canon is None:
            self._canon = _canonical({k: v for k, v in self.base_cfg.items() if k not in _LABELS})
        doc = dict(self._canon)
        kind = None
        for key, value in zip(self.spec.keys, params):
            if key == "profile.kind":
                kind = value
            else:
                _set_shared(doc, key, _canonical(value))
        if kind is not None:
            doc["profile"] = _canonical(profile_section(doc.get("profile") or {}, kind, self.spec.optimal))
        return Case(i, _digest_doc(doc, self.salt), params)

    def chunks(self, size: int, start: int = 0) -> Iterator[tuple[int, range]]:
        """(chunk number, range of case indices) of every chunk from chunk `start` on."""
        for k in range(start, n_chunks(self.n, size)):
            yield k, range(k * size, min((k + 1) * size, self.n))


def n_chunks(n: int, size: int) -> int:
    return -(-n // size)


def default_chunk_size(n: int) -> int:
    """Cases per task from the number of cases alone (so a rerun chunks the same way): about 100
    tasks, 1..250 cases each. A task costs the engine ~10 ms here (Dask's ~3 ms, the plan's
    pickling, the round trip), so ten cheap 5 ms cases a task keep that near 10 % and larger
    sweeps far below; a cluster of many workers wants a smaller ``chunk_size`` in the spec."""
    return max(1, min(250, -(-n // 100)))


# ---------------------------------------------------------------------------------------- configs
def base_config(spec: SweepSpec) -> tuple[dict, dict]:
    """(configuration, provenance) of the base scenario with the spec's overrides applied."""
    from pathlib import Path

    from platoon.composition import apply_overrides, read

    problems: list[str] = []
    cfg, prov = read(Path(spec.base_path), (), problems)
    if not problems:
        apply_overrides(cfg, prov, list(spec.overrides), problems)
    if problems:
        raise SweepError(problems)
    return cfg, prov


def set_key(cfg: dict, key: str, value: Any) -> None:
    """Set dotted `key` in `cfg` in place, as ``--set key=value`` would (None removes the key);
    per-vehicle indices are integers, as a YAML file writes them."""
    parts: list[Any] = key.split(".")
    if len(parts) > 2 and parts[:2] == ["platoon", "per_vehicle"]:
        parts[2] = int(parts[2])
    node = cfg
    for p in parts[:-1]:
        nxt = node.get(p)
        if not isinstance(nxt, dict):
            nxt = {}
            node[p] = nxt
        node = nxt
    if value is None:
        node.pop(parts[-1], None)
    else:
        node[parts[-1]] = copy_config(value)


def _set_shared(doc: dict, key: str, value: Any) -> None:
    """`set_key` on a canonical document (string keys) that shares its untouched parts with the
    base: the dicts along the path are copied, nothing else."""
    parts = key.split(".")
    node = doc
    for p in parts[:-1]:
        nxt = node.get(p)
        nxt = dict(nxt) if isinstance(nxt, dict) else {}
        node[p] = nxt
        node = nxt
    if value is None:
        node.pop(parts[-1], None)
    else:
        node[parts[-1]] = value


def resolve_config(base_cfg: dict, spec: SweepSpec, params: tuple) -> dict:
    """The base configuration with every axis key set to the case's value.

    ``profile.kind`` is applied last: it replaces the profile section by one of that kind over
    the (possibly swept) distance and speed limit (`profile_section`).
    """
    cfg = copy_config(base_cfg)
    kind = None
    for key, value in zip(spec.keys, params):
        if key == "profile.kind":
            kind = value
        else:
            set_key(cfg, key, value)
    if kind is not None:
        cfg["profile"] = profile_section(cfg.get("profile") or {}, kind, spec.optimal)
    return cfg


def _distance_vmax(section: dict) -> tuple[float, float]:
    import profiles

    kind = section.get("kind")
    if kind == "optimal" or kind == "convoy-optimal":
        lim = section.get("limits") or {}
        return section.get("distance", profiles.PAPER_DISTANCE), lim.get("max_speed", profiles.PAPER_VMAX)
    if kind not in ("step", "ramp", "smooth"):
        raise SweepError(f"axes: profile.kind: needs a stop-to-stop base profile (step, ramp, smooth or optimal), "
                         f"the base's profile is kind {kind!r}")
    return section.get("distance", profiles.PAPER_DISTANCE), section.get("vmax", profiles.PAPER_VMAX)


@functools.lru_cache(maxsize=256)
def smooth_travel_time(distance: float, vmax: float) -> float:
    """Travel time [s] of the paper's smooth (cubic) profile over distance [m] under vmax [m/s]."""
    import profiles

    return float(profiles.cubic(distance, vmax).travel_time)


def profile_section(section: dict, kind: str, optimal: dict) -> dict:
    """A profile section of `kind` over the distance [m] and speed limit [m/s] of `section`.

    step / ramp / smooth keep the keys of `section` that the kind takes; ``optimal`` and
    ``convoy-optimal`` are at the smooth profile's travel time with the limits of the spec's
    ``optimal`` mapping (defaults of `evaluation.pareto`: 2.5 m/s^2, |j| <= 0.4 m/s^3 for
    optimal and 0.5 m/s^3 for convoy-optimal).
    """
    from platoon.schema import KIND_KEYS

    from ..pareto import CONVOY_JMAX, DEFAULT_AMAX, DEFAULT_DMAX, DEFAULT_JMAX

    distance, vmax = _distance_vmax(section)
    if kind in ("step", "ramp", "smooth"):
        keep = {k: v for k, v in section.items() if k in KIND_KEYS[kind]} if section.get("kind") == kind else {}
        return {"kind": kind, **keep, "distance": distance, "vmax": vmax}
    jmax = optimal.get("max_jerk", DEFAULT_JMAX if kind == "optimal" else CONVOY_JMAX)
    out = {"kind": kind, "distance": distance,
           "limits": {"max_speed": vmax, "max_accel": optimal.get("max_accel", DEFAULT_AMAX),
                      "max_decel": optimal.get("max_decel", DEFAULT_DMAX), "max_jerk": jmax},
           "travel_time": smooth_travel_time(float(distance), float(vmax))}
    if kind == "optimal":
        out["objective"] = optimal.get("objective", "jerk")
    return out


def _canonical(v: Any) -> Any:
    if isinstance(v, dict):
        return {str(k): _canonical(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_canonical(x) for x in v]
    if isinstance(v, float) and not math.isfinite(v):
        return repr(v)
    return v


def case_id(cfg: dict, salt: str = "") -> str:
    """A stable id of a resolved scenario configuration: 16 hex digits of its SHA-256.

    The configuration's labels (description, name) are left out; integers and floats that are
    equal hash alike only when written alike (0.6 and 0.6000000000000001 are different cases)."""
    return _digest_doc(_canonical({k: v for k, v in cfg.items() if k not in _LABELS}), salt)


def _digest_doc(doc: dict, salt: str) -> str:
    text = json.dumps(doc, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(f"{text}|{salt}".encode()).hexdigest()[:16]


__all__ = ["Case", "CaseSet", "BLOCK", "base_config", "resolve_config", "set_key", "profile_section", "case_id",
           "default_chunk_size", "n_chunks", "smooth_travel_time"]
