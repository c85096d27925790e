"""Drive cycles (US06, UDDS, HWFET, WLTC class 3b) and user speed traces as `VelocityProfile`.

The packaged traces are the EPA and UN-ECE schedules at 1 Hz (provenance and licence in
``profiles/data/cycles/README.md``). Any CSV with a time column and a speed column loads the
same way.

From 1 Hz to a 1 ms grid
------------------------
The convoy simulator feeds the lead's acceleration forward to the followers, and the comfort
measures differentiate acceleration once more, so the interpolant decides what the convoy
"feels". Three methods are offered; the default is ``"smoothed"``.

``"linear"``
    Linear interpolation of speed. Acceleration is a staircase that jumps every sample and jerk
    a train of one-sample impulses whose height grows as 1/dt (smoothness 1: jerk is reported
    as unbounded). The followers' jerk would measure the interpolation, not the cycle.
``"pchip"``
    Shape-preserving cubic Hermite interpolation (Fritsch & Carlson 1980). It passes through
    every sample and never undershoots zero, but a cubic that leaves a stop with zero slope must
    overshoot the secant to cover the same distance: US06's peak acceleration becomes
    4.83 m/s^2 where the schedule's steepest one-second change is 3.76 m/s^2 (+29 %).
``"smoothed"`` (default)
    The linear interpolant averaged over a centred window one source step wide (1 s for EPA
    traces), i.e. the quadratic B-spline of the samples. Averaging preserves the integral, so
    the cycle's distance is exact; acceleration is the centred one-step secant, continuous and
    never steeper than the schedule's own steepest step (US06: 3.755 m/s^2, its steepest one-second change);
    jerk is bounded by the change of secant per step (US06: 3.40 m/s^3) and does not depend on
    dt; speed stays >= 0 and the plateaus keep their value (US06 peak 80.3 mph). The price is
    that the trace no longer passes exactly through samples at corners (US06: by up to
    0.42 m/s, where the secant changes most).

For driveability the shape of acceleration matters more than hitting samples at corners, hence
the default. Position, speed, acceleration and jerk are, for every method, the exact
antiderivative and derivatives of one interpolant, so the four arrays are consistent.
"""

from __future__ import annotations

import csv
import math
import os
import re
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ProfileError
from .profile import VelocityProfile, grid_size

from .defaults import CYCLE_METHODS as METHODS, SPEED_UNITS  # one definition, numpy-free
_UNIT_ALIASES = {"m/s": "mps", "mps": "mps", "ms": "mps", "km/h": "kmh", "kmh": "kmh", "kph": "kmh",
                 "mph": "mph", "mi/h": "mph"}
#: Largest speed-trace CSV `read_csv` reads [bytes]: 64 MB is some 3 million rows, a month at 1 Hz.
MAX_TRACE_BYTES = 64 * 2**20


def names() -> list[str]:
    """Names of the packaged drive cycles."""
    folder = resources.files("profiles") / "data" / "cycles"
    return sorted(p.name[:-4] for p in folder.iterdir() if p.name.endswith(".csv"))


def _packaged(name: str) -> Path | None:
    path = resources.files("profiles") / "data" / "cycles" / f"{name.lower()}.csv"
    return Path(str(path)) if path.is_file() else None


def _unit_of(header: str) -> str | None:
    """Speed unit named in a column header such as 'speed_mps', 'speed [km/h]', 'v (mph)'."""
    h = header.strip().lower()
    m = re.search(r"[\[(]\s*([a-z/]+)\s*[\])]\s*$", h) or re.search(r"_([a-z]+)$", h)
    return _UNIT_ALIASES.get(m.group(1)) if m else None


def read_csv(path: str | os.PathLike, speed_unit: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Read a time/speed trace from CSV.

    Parameters
    ----------
    path : path
        CSV with a header row. The first column is time [s] (header ``time``, ``time_s``,
        ``t`` or ``time [s]``); the second is speed, its unit given by the header
        (``speed_mps``, ``speed_kmh``, ``speed_mph``, ``speed [m/s]``, ``speed [km/h]``,
        ``speed [mph]``) or by `speed_unit`. Further columns are ignored; lines starting with
        ``#`` are comments.
    speed_unit : {"mps", "kmh", "mph"}, optional
        Unit of the speed column; overrides the header.

    Returns
    -------
    t [s], v [m/s] : arrays

    Raises
    ------
    ProfileError
        Naming the file and line: missing file or column, a folder, a file over
        `MAX_TRACE_BYTES`, not UTF-8 text, empty, non-numeric value, time not strictly
        increasing, negative speed, unknown unit.
    """
    from .fileio import read_text_file

    if speed_unit is not None and speed_unit not in SPEED_UNITS:
        raise ProfileError(f"--speed-unit: must be one of {', '.join(SPEED_UNITS)}, got {speed_unit!r}")
    text = read_text_file(path, MAX_TRACE_BYTES, "speed-trace CSV")
    path = Path(path)
    rows = [(n, r) for n, r in enumerate(csv.reader(text.splitlines()), start=1)
            if r and not r[0].lstrip().startswith("#")]
    if not rows:
        raise ProfileError(f"{path}: empty file; expected a header 'time_s,speed_mps' and data rows")
    (hline, header), data = rows[0], rows[1:]
    if len(header) < 2:
        raise ProfileError(f"{path}:{hline}: header needs a time column and a speed column, got {','.join(header)!r}")
    unit = speed_unit or _unit_of(header[1])
    if unit is None:
        raise ProfileError(f"{path}:{hline}: speed unit unknown in header {header[1].strip()!r}; name it "
                           "(speed_mps, speed_kmh, speed_mph) or pass --speed-unit mps|kmh|mph")
    if len(data) < 2:
        raise ProfileError(f"{path}: needs at least 2 data rows, has {len(data)}")
    t = np.empty(len(data))
    v = np.empty(len(data))
    for i, (n, row) in enumerate(data):
        if len(row) < 2:
            raise ProfileError(f"{path}:{n}: missing column: expected time and speed, got {','.join(row)!r}")
        try:
            t[i], v[i] = float(row[0]), float(row[1])
        except ValueError:
            raise ProfileError(f"{path}:{n}: not a number: {','.join(row[:2])!r}") from None
        if not (math.isfinite(t[i]) and math.isfinite(v[i])):
            raise ProfileError(f"{path}:{n}: time and speed must be finite, got {','.join(row[:2])!r}")
        if v[i] < 0 or v[i] * SPEED_UNITS[unit] > 1000:
            if v[i] >= 0:
                raise ProfileError(f"{path}:{n}: speed must be <= 1000 m/s, got {row[1].strip()}")
            raise ProfileError(f"{path}:{n}: speed must be >= 0, got {row[1].strip()}")
        if i and t[i] <= t[i - 1]:
            raise ProfileError(f"{path}:{n}: time must be strictly increasing ({t[i]:g} s after {t[i - 1]:g} s)")
    return t, v * SPEED_UNITS[unit]


def to_grid(t: Any, v: Any, dt: float = 1e-3, method: str = "smoothed", name: str = "") -> VelocityProfile:
    """Bring a sampled speed trace onto a uniform grid of step dt [s] (module notes).

    Parameters
    ----------
    t : array [s]
        Strictly increasing sample times (shifted to start at 0).
    v : array [m/s]
        Speed at each time, >= 0.
    dt : float [s]
        Grid step, in (0, 10] and no longer than the trace's median sample step (a coarser grid
        would skip samples of the trace); the grid's size is checked against
        `profiles.profile.MAX_SAMPLES` before it is allocated.
    method : {"smoothed", "pchip", "linear"}
        Interpolant of speed (module notes).
    name : str
        Label of the profile.

    Raises
    ------
    ProfileError
        For arrays that are not 1-D of equal length >= 2, not finite, times not strictly
        increasing, negative speeds, a dt out of range, an unknown method.
    """
    from scipy.interpolate import PchipInterpolator, make_interp_spline  # here: `import profiles` stays light

    from .profile import _readonly
    from .ranges import DT

    if not isinstance(method, str) or method not in METHODS:
        raise ProfileError(f"method: must be one of {', '.join(METHODS)}, got {method!r}")
    if not isinstance(name, str):
        raise ProfileError(f"name: must be a string, got {type(name).__name__}")
    dt = DT.check(dt, "dt")
    t = _readonly(t, "t")
    v = _readonly(v, "v")
    if t.ndim != 1 or v.shape != t.shape:
        raise ProfileError(f"to_grid: t and v must be 1-D arrays of equal length, got shapes {t.shape} and {v.shape}")
    if t.size < 2:
        raise ProfileError(f"to_grid: needs at least 2 samples, got {t.size}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
        raise ProfileError("to_grid: t and v must be finite (no NaN or inf)")
    if np.any(np.diff(t) <= 0):
        raise ProfileError("to_grid: t must be strictly increasing")
    if np.any(v < 0) or np.any(v > 1000):
        raise ProfileError(f"to_grid: speed must be in [0, 1000] m/s, got [{v.min():g}, {v.max():g}]")
    t = t - t[0]
    step = float(np.median(np.diff(t)))
    if dt > step * (1 + 1e-9):
        raise ProfileError(f"dt: {dt:g} s is coarser than the trace's sample step {step:g} s; "
                           f"use dt <= {step:g} s")
    n = grid_size(t[-1], dt)
    n = min(n, int(math.floor(t[-1] / dt + 1e-9)) + 1)
    grid = np.arange(n) * dt
    if method == "smoothed":
        # Centred moving average of width w of the linear interpolant, evaluated exactly through
        # its antiderivatives; the trace is held at its end values outside the samples.
        w = float(np.median(np.diff(t)))
        te = np.concatenate(([t[0] - w], t, [t[-1] + w]))
        ve = np.concatenate(([v[0]], v, [v[-1]]))
        lin = make_interp_spline(te, ve, k=1)
        lin_x, lin_xx = lin.antiderivative(), lin.antiderivative(2)
        lo, hi = grid - w / 2, grid + w / 2
        x = (lin_xx(hi) - lin_xx(lo)) / w
        vg = (lin_x(hi) - lin_x(lo)) / w
        a = (lin(hi) - lin(lo)) / w
        j = (lin.derivative()(hi) - lin.derivative()(lo)) / w
        smooth = 2
    else:
        interp = PchipInterpolator(t, v) if method == "pchip" else make_interp_spline(t, v, k=1)
        x = interp.antiderivative()(grid)
        vg = interp(grid)
        a = interp.derivative()(grid)
        if method == "pchip":
            j, smooth = interp.derivative(2)(grid), 2
        else:
            j, smooth = np.append(np.diff(a) / dt, 0.0), 1
    vg = np.clip(vg, 0.0, None)  # no method undershoots 0 m/s; this removes rounding only
    return VelocityProfile(t=grid, x=x - x[0], v=vg, a=a, j=j, name=name, smoothness=smooth,
                           meta={"kind": "cycle", "interpolation": method, "source_samples": int(t.size)})


def load(name: str | os.PathLike, dt: float = 1e-3, *, speed_unit: str | None = None,
         method: str = "smoothed") -> VelocityProfile:
    """A packaged drive cycle by name (see `names`), or a user's CSV by path, on a dt grid.

    Parameters
    ----------
    name : str or path
        ``"us06"``, ``"udds"``, ``"hwfet"``, ``"wltc_3b"`` (case-insensitive), or a CSV path
        (format in `read_csv`).
    dt : float [s]
        Grid step, default 1 ms.
    speed_unit : {"mps", "kmh", "mph"}, optional
        Unit of a user CSV's speed column when its header does not say.
    method : {"smoothed", "pchip", "linear"}
        How samples are brought onto the grid (module notes).
    """
    if not isinstance(name, (str, os.PathLike)):
        raise ProfileError(f"cycle: expected a cycle name ({', '.join(names())}) or a CSV path, "
                           f"got {type(name).__name__}")
    if "\0" in str(name) or not str(name).strip():
        raise ProfileError(f"cycle: not a cycle name or a file path: {str(name)!r}")
    packaged = _packaged(str(name)) if isinstance(name, str) and "/" not in name and not name.endswith(".csv") \
        else None
    if packaged is not None:
        t, v = read_csv(packaged)
        label = str(name).lower()
    else:
        path = Path(name)
        if not path.exists() and isinstance(name, str) and not name.endswith(".csv"):
            raise ProfileError(f"cycle: unknown name {name!r}; packaged cycles are {', '.join(names())}, "
                               "or give a CSV file")
        t, v = read_csv(path, speed_unit)
        label = path.stem
    profile = to_grid(t, v, dt, method, name=label)
    return profile


__all__ = ["names", "load", "read_csv", "to_grid", "SPEED_UNITS", "METHODS"]
