"""`VelocityProfile`: one longitudinal motion sampled on one time grid.

A profile holds position x [m], speed v [m/s], acceleration a [m/s^2] and jerk j [m/s^3] on the
same strictly increasing time grid t [s] starting at 0. The four arrays are kept consistent: a
profile is either built from exact formulas (the analytic profiles, the optimiser) or from sampled
speed, in which case x is the trapezoidal integral of v and a, j are its numerical derivatives.

Impulses
--------
The paper's step profile jumps in speed and its ramp profile jumps in acceleration. On a grid a
jump of size Δ in a quantity is represented, in its derivative, by a one-sample impulse of height
Δ/dt at the sample whose interval [t_k, t_k + dt) contains the jump, so that forward differences
stay consistent. Such peaks grow without bound as dt -> 0, so the profile carries `smoothness`
(x is C^smoothness): measures derived from a quantity that is not bounded are reported as
``inf`` rather than as a grid-dependent number (see `peak_accel`, `peak_jerk`).
"""

from __future__ import annotations

import csv
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ProfileError
from .fileio import atomic_write_text
from .rest import arrival_time

#: Most samples a generated grid may have (5 arrays of float64: 0.8 GB), so that a mistyped
#: parameter (a rise time of 1e9 s) is an error rather than an exhausted machine.
MAX_SAMPLES = 20_000_000


#: Fewest grid samples one motion may span: a travel time is reported on the grid (the first
#: sample at or after the end of the motion), so its error is up to one step; 100 samples keep it
#: within 1 % of the motion, and the derivatives (a, j) are resolved at all.
MIN_MOTION_SAMPLES = 100
#: Largest file `from_csv` / `from_json` read [bytes] (a profile of MAX_SAMPLES at ~100 bytes a row
#: is 2 GB; 256 MB is 2.5 million samples, 40 minutes at 1 ms).
MAX_FILE_BYTES = 256 * 2**20


def grid_size(duration: float, dt: float) -> int:
    """Samples of a uniform grid of step dt [s] covering duration [s]; ProfileError past MAX_SAMPLES.

    Checked before anything is allocated; the message gives the estimate, the budget and the way
    out (a larger dt or a shorter motion).
    """
    try:
        duration, dt = float(duration), float(dt)
    except (TypeError, ValueError):
        raise ProfileError(f"grid: duration and dt must be numbers, got {duration!r} and {dt!r}") from None
    if not (math.isfinite(duration) and duration >= 0):
        raise ProfileError(f"grid: duration must be a finite number >= 0 s, got {duration:g}")
    if not (math.isfinite(dt) and dt > 0):
        raise ProfileError(f"dt: must be a finite number > 0 s, got {dt:g}")
    est = duration / dt
    if not math.isfinite(est) or est + 1 > MAX_SAMPLES:
        raise ProfileError(f"grid: {duration:.6g} s at dt = {dt:g} s needs {est + 1:.3g} samples, more than the "
                           f"budget of {MAX_SAMPLES:,} (profiles.profile.MAX_SAMPLES); use a dt of at least "
                           f"{duration / (MAX_SAMPLES - 1):.3g} s or check the profile's parameters")
    return int(math.ceil(est - 1e-9) + 1)


def check_motion_samples(duration: float, dt: float, what: str = "motion") -> None:
    """ProfileError unless a motion of `duration` [s] spans >= MIN_MOTION_SAMPLES steps of dt [s]."""
    if duration / dt < MIN_MOTION_SAMPLES * (1 - 1e-9):
        raise ProfileError(f"dt: {dt:g} s is too coarse for a {what} of {duration:.6g} s; it needs at least "
                           f"{MIN_MOTION_SAMPLES} samples (dt <= {duration / MIN_MOTION_SAMPLES:.3g} s) so that "
                           "its travel time is within 1 % and its acceleration resolved")


_COLUMNS = ("time_s", "position_m", "speed_mps", "accel_mps2", "jerk_mps3")


def _readonly(a: Any, key: str = "array") -> np.ndarray:
    if isinstance(a, (str, bytes, dict)) or a is None:
        raise ProfileError(f"profile {key}: must be an array of numbers, got {type(a).__name__}")
    try:
        arr = np.array(a, dtype=float, copy=True)
    except (TypeError, ValueError, OverflowError) as exc:
        raise ProfileError(f"profile {key}: must be an array of numbers ({exc})") from None
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class VelocityProfile:
    """A longitudinal motion on one time grid.

    Parameters
    ----------
    t : array [s]
        Strictly increasing sample times starting at 0.
    x, v, a, j : array
        Position [m], speed [m/s], acceleration [m/s^2] and jerk [m/s^3] at each sample.
    name : str
        Label used in tables and plots.
    smoothness : int or None
        Largest k such that x(t) is k times continuously differentiable: 0 for a speed jump
        (step profile), 1 for an acceleration jump (ramp), 2 for a jerk jump (cubic), 3 or more
        for smoother motion. ``None`` for sampled data, whose measures are taken from the
        samples as they are.
    """

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    a: np.ndarray
    j: np.ndarray
    name: str = ""
    smoothness: int | None = None
    meta: dict = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        arrays = {k: _readonly(getattr(self, k), k) for k in ("t", "x", "v", "a", "j")}
        n = arrays["t"].shape
        for key, arr in arrays.items():
            if arr.ndim != 1 or arr.shape != n:
                raise ProfileError(f"profile {key}: expected a 1-D array of {n[0]} samples, got shape {arr.shape}")
            if not np.all(np.isfinite(arr)):
                raise ProfileError(f"profile {key}: contains NaN or infinite values")
            object.__setattr__(self, key, arr)
        t = arrays["t"]
        if t.size < 2:
            raise ProfileError("profile t: needs at least 2 samples")
        if t[0] != 0.0:
            raise ProfileError(f"profile t: must start at 0 s, starts at {t[0]:g} s")
        if np.any(np.diff(t) <= 0):
            raise ProfileError("profile t: times must be strictly increasing")
        if not isinstance(self.name, str):
            raise ProfileError(f"profile name: must be a string, got {type(self.name).__name__}")
        if self.smoothness is not None and (isinstance(self.smoothness, bool) or not isinstance(self.smoothness, int)
                                            or not 0 <= self.smoothness <= 10):
            raise ProfileError(f"profile smoothness: must be None or an integer in [0, 10], got {self.smoothness!r}")
        if not isinstance(self.meta, dict):
            raise ProfileError(f"profile meta: must be a dict, got {type(self.meta).__name__}")
        object.__setattr__(self, "meta", dict(self.meta))

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_samples(cls, t: Any, v: Any, name: str = "", x0: float = 0.0) -> "VelocityProfile":
        """Build a profile from sampled speed.

        Parameters
        ----------
        t : array [s]
            Strictly increasing times; shifted so that the first is 0.
        v : array [m/s]
            Speed at each time, >= 0.
        name : str
            Label.
        x0 : float [m]
            Position at the first sample.

        Notes
        -----
        x is the cumulative trapezoidal integral of v; a and j are second-order accurate
        numerical derivatives (`numpy.gradient`). Smooth the data first if it is coarse: see
        `profiles.cycles` for how 1 Hz drive cycles are brought onto a fine grid.
        """
        t = _readonly(t, "t")
        v = _readonly(v, "v")
        if not isinstance(x0, (int, float)) or isinstance(x0, bool) or not math.isfinite(x0):
            raise ProfileError(f"from_samples: x0 must be a finite number [m], got {x0!r}")
        if t.ndim != 1 or v.shape != t.shape:
            raise ProfileError(f"from_samples: t and v must be 1-D arrays of equal length, got {t.shape} and {v.shape}")
        if t.size < 3:
            raise ProfileError("from_samples: needs at least 3 samples")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
            raise ProfileError("from_samples: t and v must be finite (no NaN)")
        if np.any(np.diff(t) <= 0):
            raise ProfileError("from_samples: t must be strictly increasing")
        if np.any(v < 0):
            raise ProfileError(f"from_samples: speed must be >= 0 m/s, minimum is {v.min():g} m/s")
        t = t - t[0]
        x = x0 + np.concatenate(([0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))))
        a = np.gradient(v, t, edge_order=2)
        j = np.gradient(a, t, edge_order=2)
        return cls(t=t, x=x, v=v, a=a, j=j, name=name, smoothness=None)

    # ------------------------------------------------------------------ grid
    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self.t.size)

    @property
    def duration(self) -> float:
        """Time of the last sample [s]."""
        return float(self.t[-1])

    @property
    def is_uniform(self) -> bool:
        """True when the grid has one step size (to 1e-9 relative)."""
        steps = np.diff(self.t)
        return bool(np.all(np.abs(steps - steps[0]) <= 1e-9 * max(steps[0], 1e-300) + 1e-12))

    @property
    def dt(self) -> float:
        """Step of a uniform grid [s]; `ProfileError` if the grid is not uniform."""
        if not self.is_uniform:
            raise ProfileError(f"profile {self.name!r}: grid is not uniform; call resample(dt) first")
        return float(self.duration / (self.n_samples - 1))

    # ------------------------------------------------------------------ summary
    @property
    def distance(self) -> float:
        """Distance covered from the first to the last sample [m]."""
        return float(self.x[-1] - self.x[0])

    @property
    def travel_time(self) -> float | None:
        """Time at which the vehicle comes to rest at the end stop [s] (`profiles.rest.arrival_time`).

        The first sample after which speed, acceleration and jerk stay negligible to the end (the
        thresholds of `profiles.rest`), so the value is on the grid: for an analytic or optimal
        profile, the first sample at or after the exact end of its motion
        (``meta["travel_time_exact_s"]``). ``None`` when the profile does not end at rest (a
        drive-cycle window).
        """
        return arrival_time(self.t, self.v, self.a)

    @property
    def peak_speed(self) -> float:
        """Largest speed [m/s]."""
        return float(self.v.max())

    @property
    def peak_accel(self) -> float:
        """Largest acceleration [m/s^2]; ``inf`` when the speed jumps (smoothness 0)."""
        if self.smoothness is not None and self.smoothness < 1:
            return math.inf
        return float(max(self.a.max(), 0.0))

    @property
    def peak_decel(self) -> float:
        """Largest deceleration, as a positive number [m/s^2]; ``inf`` when the speed jumps."""
        if self.smoothness is not None and self.smoothness < 1:
            return math.inf
        return float(max(-self.a.min(), 0.0))

    @property
    def peak_jerk(self) -> float:
        """Largest |jerk| [m/s^3]; ``inf`` when the acceleration jumps (smoothness <= 1)."""
        if self.smoothness is not None and self.smoothness < 2:
            return math.inf
        return float(np.abs(self.j).max())

    @property
    def jerk_sq_integral(self) -> float:
        """Integral of squared jerk over the profile [m^2/s^5]; ``inf`` when jerk is unbounded."""
        if self.smoothness is not None and self.smoothness < 2:
            return math.inf
        return float(np.trapezoid(self.j**2, self.t))

    # ------------------------------------------------------------------ queries
    def at_time(self, t: Any) -> dict[str, np.ndarray | float]:
        """State at time(s) t [s], linearly interpolated between samples.

        Returns a dict with keys ``x`` [m], ``v`` [m/s], ``a`` [m/s^2], ``j`` [m/s^3]; scalars for
        a scalar t. Outside the grid the motion holds its last state (at rest after the stop).
        """
        if isinstance(t, (str, bytes)) or t is None:
            raise ProfileError(f"at_time: t must be a number or an array of numbers [s], got {t!r}")
        try:
            tq = np.asarray(t, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ProfileError(f"at_time: t must be a number or an array of numbers [s] ({exc})") from None
        if not np.all(np.isfinite(tq)):
            raise ProfileError("at_time: t must be finite")
        out = {}
        for key in ("x", "v", "a", "j"):
            val = np.interp(tq, self.t, getattr(self, key))
            out[key] = float(val) if tq.ndim == 0 else val
        return out

    def resample(self, dt: float) -> "VelocityProfile":
        """The same motion on a uniform grid of step dt [s].

        Each array is linearly interpolated; the last sample is at the first grid time at or
        after `duration`. A finer grid cannot restore detail the samples do not hold: to bring
        1 Hz data onto 1 ms use `profiles.cycles`, which interpolates speed smoothly.
        """
        from .ranges import DT

        dt = DT.check(dt, "resample: dt")
        if dt > self.duration:
            raise ProfileError(f"resample: dt = {dt:g} s is longer than the profile ({self.duration:g} s)")
        tn = np.arange(grid_size(self.duration, dt)) * dt
        s = self.at_time(tn)
        return VelocityProfile(t=tn, x=s["x"], v=s["v"], a=s["a"], j=s["j"], name=self.name,
                               smoothness=self.smoothness, meta=self.meta)

    def window(self, t_start: float, t_end: float) -> "VelocityProfile":
        """The samples with t_start <= t <= t_end [s], with time shifted to start at 0."""
        for label, val in (("t_start", t_start), ("t_end", t_end)):
            if isinstance(val, bool) or not isinstance(val, (int, float, np.floating, np.integer)) or not math.isfinite(val):
                raise ProfileError(f"window: {label} must be a finite number [s], got {val!r}")
        keep = (self.t >= t_start - 1e-12) & (self.t <= t_end + 1e-12)
        if keep.sum() < 2:
            raise ProfileError(f"window: [{t_start:g}, {t_end:g}] s holds fewer than 2 samples of {self.name or 'the profile'}")
        t = self.t[keep]
        return VelocityProfile(t=t - t[0], x=self.x[keep], v=self.v[keep], a=self.a[keep],
                               j=self.j[keep], name=self.name, smoothness=self.smoothness,
                               meta={**self.meta, "window_s": [float(t_start), float(t_end)]})

    def summary(self) -> dict[str, Any]:
        """The profile's headline numbers, keyed with their units (JSON-ready).

        Unbounded measures are ``inf`` (see `peak_jerk`); ``vdv_mps175`` is ``None`` when the grid
        is not uniform or too coarse for the band-limiting filter (`profiles.comfort.min_sample_rate`).
        Keys: ``name``; ``travel_time_s``, ``duration_s`` [s]; ``distance_m`` [m];
        ``peak_speed_mps`` [m/s]; ``peak_accel_mps2``, ``peak_decel_mps2`` [m/s^2];
        ``peak_jerk_mps3``, ``rms_jerk_mps3`` [m/s^3]; ``jerk_sq_integral_m2ps5`` [m^2/s^5];
        ``vdv_mps175`` [m/s^1.75].
        """
        from . import comfort  # local: comfort depends on nothing here, avoid import cycles

        fs = 1.0 / self.dt if self.is_uniform else None
        vdv = comfort.vdv(self.a, 1.0 / fs) if fs is not None and fs >= comfort.min_sample_rate("band") else None
        return {
            "name": self.name,
            "travel_time_s": self.travel_time,
            "duration_s": self.duration,
            "distance_m": self.distance,
            "peak_speed_mps": self.peak_speed,
            "peak_accel_mps2": self.peak_accel,
            "peak_decel_mps2": self.peak_decel,
            "peak_jerk_mps3": self.peak_jerk,
            "rms_jerk_mps3": math.sqrt(self.jerk_sq_integral / self.duration),
            "jerk_sq_integral_m2ps5": self.jerk_sq_integral,
            "vdv_mps175": vdv,
        }

    # ------------------------------------------------------------------ files
    def to_csv(self, path: str | os.PathLike) -> None:
        """Write time, position, speed, acceleration and jerk as CSV, atomically.

        The header names each column with its unit; floats are written with `repr` precision so
        that `from_csv` restores the arrays bit for bit.
        """
        rows = np.column_stack([self.t, self.x, self.v, self.a, self.j])
        lines = [",".join(_COLUMNS)]
        lines += [",".join(repr(float(v)) for v in row) for row in rows]
        header = f"# name={self.name};smoothness={'' if self.smoothness is None else self.smoothness}\n"
        atomic_write_text(path, header + "\n".join(lines) + "\n")

    @classmethod
    def from_csv(cls, path: str | os.PathLike) -> "VelocityProfile":
        """Read a file written by `to_csv`.

        Raises `ProfileError` naming the file (and line): missing, a folder, over
        `MAX_FILE_BYTES`, not UTF-8, empty, a wrong header, a row of the wrong width or with a
        non-number, or arrays that do not make a profile.
        """
        from .fileio import read_text_file

        text = read_text_file(path, MAX_FILE_BYTES, "profile CSV")
        path = Path(path)
        name, smooth = "", None
        lines = text.splitlines()
        start = 0
        if lines and lines[0].startswith("#"):
            meta = dict(p.split("=", 1) for p in lines[0][1:].strip().split(";") if "=" in p)
            name = meta.get("name", "")
            sm = meta.get("smoothness", "").strip()
            if sm:
                try:
                    smooth = int(sm)
                except ValueError:
                    raise ProfileError(f"{path}:1: smoothness must be an integer, got {sm!r}") from None
            start = 1
        rows = [(n, r) for n, r in enumerate(csv.reader(lines[start:]), start=start + 1) if r]
        if not rows:
            raise ProfileError(f"{path}: no header; expected {','.join(_COLUMNS)}")
        (hline, header), body = rows[0], rows[1:]
        if tuple(h.strip() for h in header) != _COLUMNS:
            raise ProfileError(f"{path}:{hline}: header must be {','.join(_COLUMNS)}")
        data = np.empty((len(body), len(_COLUMNS)))
        for i, (n, row) in enumerate(body):
            if len(row) != len(_COLUMNS):
                raise ProfileError(f"{path}:{n}: expected {len(_COLUMNS)} columns, got {len(row)} (truncated file?)")
            try:
                data[i] = [float(c) for c in row]
            except ValueError:
                raise ProfileError(f"{path}:{n}: not a number in {','.join(row)[:80]!r}") from None
        if len(body) < 2:
            raise ProfileError(f"{path}: needs at least 2 data rows, has {len(body)}")
        try:
            return cls(t=data[:, 0], x=data[:, 1], v=data[:, 2], a=data[:, 3], j=data[:, 4],
                       name=name, smoothness=smooth)
        except ProfileError as exc:
            raise ProfileError(f"{path}: {exc}") from None

    def to_json(self, path: str | os.PathLike | None = None) -> str:
        """JSON text of the profile (arrays as lists, full precision); written atomically if path."""
        doc = {"name": self.name, "smoothness": self.smoothness,
               "units": dict(zip(("t", "x", "v", "a", "j"), ("s", "m", "m/s", "m/s^2", "m/s^3"))),
               **{k: getattr(self, k).tolist() for k in ("t", "x", "v", "a", "j")}}
        text = json.dumps(doc)
        if path is not None:
            atomic_write_text(path, text + "\n")
        return text

    @classmethod
    def from_json(cls, source: str | os.PathLike) -> "VelocityProfile":
        """Read JSON text, or a file, written by `to_json`.

        Raises `ProfileError` naming the file: missing, a folder, over `MAX_FILE_BYTES`, not
        UTF-8, empty, not JSON (with its line), or not a profile (the missing or bad key named).
        """
        from .fileio import read_text_file

        if not isinstance(source, (str, os.PathLike)):
            raise ProfileError(f"from_json: expected JSON text or a file path, got {type(source).__name__}")
        if isinstance(source, str) and source.lstrip().startswith("{"):
            text, where = source, "JSON text"
        else:
            text, where = read_text_file(source, MAX_FILE_BYTES, "profile JSON"), str(source)
        try:
            doc = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ProfileError(f"{where}:{exc.lineno}: not valid JSON ({exc.msg})") from None
        except RecursionError:
            raise ProfileError(f"{where}: not a profile JSON (nested too deeply)") from None
        if not isinstance(doc, dict):
            raise ProfileError(f"{where}: not a profile JSON (expected an object, got {type(doc).__name__})")
        missing = [k for k in ("t", "x", "v", "a", "j") if k not in doc]
        if missing:
            raise ProfileError(f"{where}: not a profile JSON (missing key {', '.join(missing)})")
        try:
            return cls(**{k: doc[k] for k in ("t", "x", "v", "a", "j")},
                       name=doc.get("name", ""), smoothness=doc.get("smoothness"))
        except ProfileError as exc:
            raise ProfileError(f"{where}: {exc}") from None
