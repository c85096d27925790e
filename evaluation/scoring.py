"""0-10 driveability scores (10 best) from limits kept in a data file with their sources.

The paper's spider plots (its Figs 8, 10, 15, 17) show "the normalized value of the driveability
metrics which mean that 10 is the best value and 0 is the worst one. The limits for
normalization are chosen from the literature" - without listing them. Ours are in
``evaluation/data/limits.yaml``, one entry per measure with a ``best`` value (scores 10), a
``worst`` value (scores 0), a ``source`` and optionally an ``interpolation`` between them:

``linear-clipped`` (the default)
    score = 10 * clip((worst - value) / (worst - best), 0, 1)
``log-clipped``
    score = 10 * clip((ln worst - ln value) / (ln worst - ln best), 0, 1), best and worst > 0;
    a value <= 0 counts as ln value = -inf. For a measure whose sensible range spans orders of
    magnitude (the VDV: from the perception threshold to extreme discomfort, x 190), equal
    ratios of the value get equal steps of the score.

Both serve lower-is-better measures (best < worst) and higher-is-better ones (best > worst)
alike. An infinite value (a vehicle that never responds) scores 0 or 10 by the same formula.

The file's top-level ``interpolation`` is the default of its entries; an entry's own
``interpolation`` overrides it. A user file has the same schema and is validated strictly: an
unknown key, a missing field, a non-numeric limit, best == worst, an unknown interpolation, a
log-clipped limit <= 0 or an empty source raise `LimitsError` naming the file and the key.
Measures it leaves out keep their default limits (and interpolation).

The overall driveability score of one vehicle is the mean of its scores on the paper's six
measures (`evaluation.driveability.PAPER_MEASURES`), i.e. of the spider plot's axes.
"""

from __future__ import annotations

import difflib
import math
import os
import stat
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import yaml

from .driveability import PAPER_MEASURES
from .errors import LimitsError

#: Measures that can be scored, with their units and a label for plots.
MEASURES: dict[str, tuple[str, str]] = {
    "response_time_s": ("s", "response time"),
    "initial_bump_mps3": ("m/s^3", "initial bump"),
    "kick_mps2": ("m/s^2", "kick"),
    "stumble_mps2": ("m/s^2", "stumble"),
    "peak_jerk_mps3": ("m/s^3", "peak jerk"),
    "vdv_mps175": ("m/s^1.75", "VDV"),
    "rms_weighted_accel_mps2": ("m/s^2", "weighted r.m.s. accel."),
    "peak_abs_accel_mps2": ("m/s^2", "peak |a|"),
    "time_outside_comfort_s": ("s", "time |a| > 2.5 m/s^2"),
}
_TOP_KEYS = ("description", "interpolation", "limits")
_LIMIT_KEYS = ("best", "worst", "source", "interpolation", "note")
#: Interpolations between `best` and `worst` (module notes); the first is the default.
INTERPOLATIONS = ("linear-clipped", "log-clipped")
DEFAULT_LIMITS_NAME = "evaluation/data/limits.yaml"


@dataclass(frozen=True)
class Limit:
    """Limits of one measure: `best` [unit] scores 10, `worst` [unit] scores 0; `source` says why;
    `interpolation` ("linear-clipped" or "log-clipped", module notes) says how values between score."""

    measure: str
    best: float
    worst: float
    source: str
    interpolation: str = INTERPOLATIONS[0]

    def __post_init__(self) -> None:
        if self.interpolation not in INTERPOLATIONS:
            raise LimitsError(f"{self.measure}: interpolation must be one of {', '.join(INTERPOLATIONS)}, "
                              f"got {self.interpolation!r}")
        if self.interpolation == "log-clipped" and not (self.best > 0 and self.worst > 0):
            raise LimitsError(f"{self.measure}: log-clipped needs best and worst > 0, got {self.best:g} and {self.worst:g}")

    def score(self, value: float) -> float:
        """Clipped score in [0, 10] of `value` [unit of the measure] (linear or logarithmic); NaN stays NaN."""
        value = float(value)
        if math.isnan(value):
            return math.nan
        if self.interpolation == "log-clipped":
            lv = math.log(value) if value > 0 else -math.inf
            num, den = math.log(self.worst) - lv, math.log(self.worst) - math.log(self.best)
        else:
            num, den = self.worst - value, self.worst - self.best
        frac = num / den
        return 10.0 * min(max(frac, 0.0), 1.0) + 0.0  # + 0.0: a score of -0.0 (value at `worst`) reads 0.0


@dataclass(frozen=True)
class Limits:
    """A complete set of limits (one `Limit` per scorable measure) and the file(s) it came from."""

    limits: tuple[Limit, ...]
    origin: str = DEFAULT_LIMITS_NAME

    def __getitem__(self, measure: str) -> Limit:
        for lim in self.limits:
            if lim.measure == measure:
                return lim
        raise KeyError(measure)

    def __contains__(self, measure: object) -> bool:
        return any(lim.measure == measure for lim in self.limits)

    def score(self, measures: Mapping[str, float | None]) -> dict[str, float | None]:
        """Scores [0-10] of every scorable measure present in `measures`, keyed by `score_key`;
        None for a measure that could not be taken (None: e.g. a VDV on a grid too coarse for
        its filter)."""
        return {score_key(lim.measure): None if measures[lim.measure] is None else lim.score(float(measures[lim.measure]))
                for lim in self.limits if lim.measure in measures}

    def overall(self, measures: Mapping[str, float | None]) -> float | None:
        """Mean score [0-10] of the paper's six measures (the spider plot's axes) that could be
        taken; None when none could."""
        scores = [self[m].score(float(measures[m])) for m in PAPER_MEASURES if measures[m] is not None]
        return float(sum(scores) / len(scores)) if scores else None


def score_key(measure: str) -> str:
    """Key of a measure's 0-10 score: ``score_`` and the measure's name without its unit suffix
    (``vdv_mps175`` -> ``score_vdv``): a score is dimensionless, so its key carries no unit."""
    unit = "_" + measure.rsplit("_", 1)[1] if measure in MEASURES and "_" in measure else ""
    return "score_" + (measure[: -len(unit)] if unit else measure)


def _suggest(key: str, allowed: tuple[str, ...] | list[str]) -> str:
    close = difflib.get_close_matches(key, allowed, n=1)
    hint = f"did you mean {close[0]}?" if close else f"allowed: {', '.join(allowed)}"
    return f"unknown key ({hint})"


def parse_limits(doc: Any, origin: str, base: Limits | None = None) -> Limits:
    """Validate a parsed limits document and merge it over `base` (default: none, all required).

    Raises `LimitsError` with ``"<origin>: <key path>: <problem>"`` for the first problem found.
    """
    def fail(key: str, msg: str) -> None:
        raise LimitsError(f"{origin}: {key}: {msg}")

    if not isinstance(doc, dict):
        raise LimitsError(f"{origin}: must be a mapping with a 'limits' key")
    for key in doc:
        if key not in _TOP_KEYS:
            fail(str(key), _suggest(str(key), _TOP_KEYS))
    if "description" in doc and not isinstance(doc["description"], str):
        fail("description", "must be a string")
    default_interp = doc.get("interpolation", INTERPOLATIONS[0])
    if default_interp not in INTERPOLATIONS:
        fail("interpolation", f"must be one of {', '.join(INTERPOLATIONS)}, got {default_interp!r}")
    entries = doc.get("limits")
    if not isinstance(entries, dict) or not entries:
        fail("limits", "must be a non-empty mapping of measure -> {best, worst, source}")
    found: dict[str, Limit] = {}
    for measure, entry in entries.items():
        path = f"limits.{measure}"
        if measure not in MEASURES:
            fail(path, _suggest(str(measure), list(MEASURES)))
        if not isinstance(entry, dict):
            fail(path, "must be a mapping with best, worst and source")
        for key in entry:
            if key not in _LIMIT_KEYS:
                fail(f"{path}.{key}", _suggest(str(key), _LIMIT_KEYS))
        values = {}
        for key in ("best", "worst"):
            if key not in entry:
                fail(f"{path}.{key}", f"missing (a number in {MEASURES[measure][0]})")
            val = entry[key]
            if isinstance(val, bool) or not isinstance(val, (int, float)) or not math.isfinite(val):
                fail(f"{path}.{key}", f"must be a finite number in {MEASURES[measure][0]}, got {val!r}")
            values[key] = float(val)
        if values["best"] == values["worst"]:
            fail(path, f"best and worst must differ, both are {values['best']:g}")
        interp = entry.get("interpolation", default_interp)
        if interp not in INTERPOLATIONS:
            fail(f"{path}.interpolation", f"must be one of {', '.join(INTERPOLATIONS)}, got {interp!r}")
        if interp == "log-clipped":
            for key in ("best", "worst"):
                if values[key] <= 0:
                    fail(f"{path}.{key}", f"must be > 0 for log-clipped interpolation, got {values[key]:g}")
        source = entry.get("source")
        if not isinstance(source, str) or not source.strip():
            fail(f"{path}.source", "missing or empty (say where the limit comes from)")
        found[measure] = Limit(measure, values["best"], values["worst"], " ".join(source.split()), interp)
    if base is None:
        missing = [m for m in MEASURES if m not in found]
        if missing:
            fail("limits", f"missing measures: {', '.join(missing)}")
        return Limits(tuple(found[m] for m in MEASURES), origin)
    merged = tuple(found.get(lim.measure, lim) for lim in base.limits)
    return Limits(merged, f"{origin} (over {base.origin})")


def _read_yaml(text: str, origin: str) -> Any:
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise LimitsError(f"{origin}: not valid YAML{where}") from None


@lru_cache(maxsize=1)
def default_limits() -> Limits:
    """The packaged limits (``evaluation/data/limits.yaml``), read and validated once per process
    (a `Limits` is immutable, so every caller may share it)."""
    text = resources.files("evaluation").joinpath("data/limits.yaml").read_text()
    return parse_limits(_read_yaml(text, DEFAULT_LIMITS_NAME), DEFAULT_LIMITS_NAME)


def load_limits(path: str | Path | None = None) -> Limits:
    """Limits from a user file merged over the defaults, or the defaults when `path` is None.

    A file is parsed once while it stays the same: the result is kept under its resolved path,
    size and modification time (`_FILE_CACHE`), so a sweep that passes the same file to every
    case reads it once, and an edited file is read again. Errors are not kept: a bad file fails
    each time with the same message.

    Raises `LimitsError` (a `ValueError`) naming the file and the key for any problem.
    """
    base = default_limits()
    if path is None:
        return base
    key = _file_key(path)
    hit = _FILE_CACHE.get(key) if key is not None else None
    if hit is not None:
        return hit
    from profiles.errors import ProfileError
    from profiles.fileio import read_text_file

    try:
        text = read_text_file(path, MAX_LIMITS_BYTES, "limits file")
    except ProfileError as exc:  # missing, a folder, over the budget, not UTF-8: the message names the file
        raise LimitsError(str(exc)) from None
    limits = parse_limits(_read_yaml(text, str(path)), str(path), base)
    if key is not None and key == _file_key(path):  # unchanged while it was read
        if len(_FILE_CACHE) >= _FILE_CACHE_SIZE:
            _FILE_CACHE.pop(next(iter(_FILE_CACHE)))
        _FILE_CACHE[key] = limits
    return limits


#: Limits parsed from files, by `_file_key`; a few files at most in one process.
_FILE_CACHE: dict[tuple, Limits] = {}
_FILE_CACHE_SIZE = 16


def _file_key(path: Any) -> tuple | None:
    """(the path as given, its resolved path, size [bytes], mtime [ns], ctime [ns]) of a regular
    file, or None (not a path, missing, not a regular file: left to the reader's errors). The path
    as given is part of the key because the result's ``origin`` names it."""
    try:
        given = os.fspath(path)
        st = os.stat(given)
        if not stat.S_ISREG(st.st_mode):
            return None
        return given, os.path.realpath(given), st.st_size, st.st_mtime_ns, st.st_ctime_ns
    except (OSError, TypeError, ValueError):
        return None


#: Largest limits file read [bytes] (the packaged one is 4 kB).
MAX_LIMITS_BYTES = 1_000_000


__all__ = ["MEASURES", "INTERPOLATIONS", "score_key", "Limit", "Limits", "parse_limits", "default_limits", "load_limits"]
