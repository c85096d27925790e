"""What a convoy simulation returns: trajectories, per-vehicle summaries and convoy measures.

`ConvoyResponse` holds the trajectories of every vehicle, shaped (vehicles, samples), and one
summary per vehicle (`vehicle_summary`). The summary is computed by the simulator as each
vehicle finishes, and it is the one definition of its quantities in the toolkit: the evaluation
rows (`evaluation.compare`), the command-line tables and the sweeps read these numbers, they do
not compute them again. Keys carry their units (docs/vocabulary.md).

Conventions
-----------
* jerk is the forward difference (a[k+1] - a[k]) / dt [m/s^3], the mean jerk over each step
  (exact for the ZOH motion); the last sample uses the acceleration one step past the horizon,
  which the simulator keeps (``a_next``), so ``j`` has as many samples as ``a``;
* the paper's jerk figures (4e-3 "m/s^3" for the ramp convoy, ...) are of the size of jerk times
  1 ms: ``peak_jerk_mps2_per_ms`` reports that convention, in m/s^2 per millisecond, whatever dt;
* "at rest" and "arrival" follow `profiles.rest` (|v| <= 1 cm/s, |a| <= 0.01 m/s^2 and
  |j| <= 0.01 m/s^3 to the end);
* the string amplification is the last vehicle's peak |a| over the first's (`string_amplification`).
"""

from __future__ import annotations

import math
import os
import zipfile
from dataclasses import dataclass, field
from functools import cached_property, lru_cache

import numpy as np

from profiles import VelocityProfile
from profiles.fileio import atomic_write, atomic_write_text
from profiles.rest import REST_SPEED, arrival_after, grid_step, last_moving

from .model import Platoon

_SIGNALS = (("x", "m"), ("v", "mps"), ("a", "mps2"), ("j", "mps3"), ("u", "mps2"), ("gap", "m"),
            ("spacing_error", "m"))


def string_amplification(first_peak_abs_accel: float, last_peak_abs_accel: float) -> float:
    """Peak |a| of the last vehicle over that of the first [-].

    > 1: disturbances grow along the string (string instability in the peak-acceleration sense),
    < 1: they are attenuated. ``inf`` when the first vehicle never accelerates but the last does,
    1 when neither does.
    """
    if first_peak_abs_accel == 0:
        return math.inf if last_peak_abs_accel > 0 else 1.0
    return float(last_peak_abs_accel / first_peak_abs_accel)


def finish_steps(xi, x0, px, length, v, a, x, gap):
    """One pass over a finished vehicle's samples for its position, its gap and the sums and
    extremes of its summary (numba kernel of `finish_pass`).

    xi [m] displacement from the start x0 [m] (empty: no position wanted) gives x = xi + x0 [m],
    written into x at every sample of xi. v [m/s], a [m/s^2]: the k >= 1 finite samples
    simulated. px [m], the predecessor's
    absolute position (empty: none, a cruise lead or a summary without position), gives the gap
    (px - x) - length [m] over those k samples (the order of `ConvoyResponse.gap`'s operations),
    written into gap when it is not empty.

    Returns (dmax, dmin, sj, amax, amin, vmax, vmin, low): the largest and smallest
    a[j+1] - a[j] (-inf, inf for one sample) and the sum of their squares in sample order
    [m^2/s^4]; max and min of a and of v; and min(px - x) over the k samples [m] (inf without
    px). The last moving sample is not taken here: `profiles.rest.last_moving` scans back from
    the end and stops at it, a few thousand samples where this pass would test every one.
    """
    n = xi.shape[0]
    k = a.shape[0]
    has_x = n > 0
    has_gap = px.shape[0] > 0
    write_gap = gap.shape[0] > 0
    dmax = -math.inf
    dmin = math.inf
    sj = 0.0
    amax = amin = a[0]
    vmax = vmin = v[0]
    low = math.inf
    # max and min, not branches, and the last sample after the loop, not a test in it: a quarter
    # faster (measured); the flags are the same every sample (predicted, measured free)
    for j in range(k - 1):
        ak = a[j]
        vk = v[j]
        d = a[j + 1] - ak
        dmax = max(dmax, d)
        dmin = min(dmin, d)
        sj += d * d
        amax = max(amax, ak)
        amin = min(amin, ak)
        vmax = max(vmax, vk)
        vmin = min(vmin, vk)
        if has_x:
            xj = xi[j] + x0
            x[j] = xj
            if has_gap:
                g = px[j] - xj
                low = min(low, g)
                if write_gap:
                    gap[j] = g - length
    j = k - 1
    amax = max(amax, a[j])
    amin = min(amin, a[j])
    vmax = max(vmax, v[j])
    vmin = min(vmin, v[j])
    if has_x:
        xj = xi[j] + x0
        x[j] = xj
        if has_gap:
            g = px[j] - xj
            low = min(low, g)
            if write_gap:
                gap[j] = g - length
        for j in range(k, n):
            x[j] = xi[j] + x0
    return dmax, dmin, sj, amax, amin, vmax, vmin, low


@lru_cache(maxsize=1)
def _finish_kernel():
    """`finish_steps` compiled by numba (`profiles._jit.jit_kernel`), or None: `finish_pass`
    then takes the same numbers from NumPy."""
    from profiles._jit import jit_kernel

    def signature(types):
        f8 = types.float64
        read = types.Array(f8, 1, "A", readonly=True)
        write = types.Array(f8, 1, "C")
        return types.UniTuple(f8, 8)(read, f8, read, f8, read, read, write, write)

    return jit_kernel(finish_steps, signature)[0]


_EMPTY = np.empty(0)
_EMPTY.flags.writeable = False
_NONE = np.empty(0)  # an empty output: nothing to write


def finish_pass(t: np.ndarray, v: np.ndarray, a: np.ndarray, a_next: float, position: tuple | None = None,
                scratch: np.ndarray | None = None) -> tuple[tuple, float]:
    """((dmax, dmin, sj, amax, amin, vmax, vmin, last), min(px - x) [m] or inf) of a vehicle's
    k >= 1 finite samples t [s], v [m/s], a [m/s^2]: `finish_steps`' numbers, compiled or, where
    numba is missing, from NumPy, the same bit for bit (the squares summed in sample order by
    ``np.cumsum``), and the last moving sample by `profiles.rest.last_moving` with a_next [m/s^2],
    the acceleration one step past the last sample.

    position, optional: (xi, x0, px, length, x, gap) as `finish_steps` takes them (px and gap
    None: none), x written over all of xi. scratch: at least k - 1 floats, used without numba.
    """
    kernel = _finish_kernel()
    v, a = np.asarray(v, dtype=np.float64), np.asarray(a, dtype=np.float64)  # the simulator's: no copy
    if position is None:
        xi, x0, px, length, x, gap = _EMPTY, 0.0, _EMPTY, 0.0, _NONE, None
    else:
        xi, x0, px, length, x, gap = position
    if kernel is not None:
        *stats, low = kernel(xi, float(x0), _EMPTY if px is None else px, float(length), v, a, x,
                             _NONE if gap is None else gap)
        return (*stats, last_moving(v, a, grid_step(t), a_next)), float(low)
    low = math.inf
    k = a.size
    if position is not None:
        np.add(xi, x0, out=x)
        if px is not None:
            diff = np.subtract(px[:k], x[:k], out=gap)  # gap - length, for now
            low = float(diff.min())
            if gap is not None:
                np.subtract(diff, length, out=gap)  # (px - x) - length, as ConvoyResponse.gap computes it
    da = np.subtract(a[1:], a[:-1], out=None if scratch is None else scratch[:k - 1])
    if da.size:
        dmax, dmin = float(da.max()), float(da.min())
        sj = float(np.cumsum(np.square(da))[-1])  # an accumulation: the kernel's order
    else:
        dmax, dmin, sj = -math.inf, math.inf, 0.0
    return (dmax, dmin, sj, float(a.max()), float(a.min()), float(v.max()), float(v.min()),
            last_moving(v, a, grid_step(t), a_next)), low


def vehicle_summary(index: int, t: np.ndarray, v: np.ndarray, a: np.ndarray, a_next: float,
                    min_gap: float | None, dt: float, scratch: np.ndarray | None = None,
                    diverged_at: float | None = None) -> dict:
    """Summary measures of one vehicle (keys carry units; module notes for the conventions).

    ``peak_accel_mps2`` / ``peak_decel_mps2``: largest acceleration / deceleration (positive
    numbers, 0 if there is none); ``peak_abs_accel_mps2`` = max |a|; ``peak_jerk_mps3`` = max |j|
    and ``peak_jerk_mps2_per_ms`` the same times 1 ms (the paper's convention); ``rms_jerk_mps3``
    (the squares summed in sample order); ``peak_speed_mps`` and ``min_speed_mps``; ``reversed``,
    the vehicle drove backwards (its speed fell below -1 cm/s, `profiles.rest.REST_SPEED`);
    ``min_gap_m`` the smallest bumper-to-bumper gap (None without a predecessor: a cruise lead);
    ``collided`` gap <= 0 at some sample; ``arrival_time_s`` (`profiles.rest.arrival_time`; None
    if still moving at the end); ``diverged`` and ``diverged_at_s``: the vehicle left the
    physical bound (`platoon.simulate`) at that time, and the measures describe the samples
    before it.

    t [s], v [m/s], a [m/s^2] the samples simulated (finite); a_next [m/s^2] the acceleration one
    step after the last; ``scratch``, optional, a float array of at least ``a.size - 1`` elements
    (used only without numba). One pass over the samples (`finish_pass`).
    """
    stats = finish_pass(t, v, a, a_next, scratch=scratch)[0] if a.size else None
    return summary_of_stats(index, t, stats, a_next, a[-1] if a.size else 0.0, min_gap, dt, diverged_at)


def summary_of_stats(index: int, t: np.ndarray, stats: tuple | None, a_next: float, a_last: float,
                     min_gap: float | None, dt: float, diverged_at: float | None = None) -> dict:
    """`vehicle_summary` from `finish_pass`'s numbers of the samples (None: no sample), the acceleration of
    the last sample a_last and one step after it a_next [m/s^2]: the dict both the function and
    the simulator's finish (which takes the stats in its own pass) return."""
    out = {"vehicle": int(index)}
    if stats is None:  # diverged at the first sample: nothing to measure
        out.update({key: None for key in _MEASURES})
    else:
        dmax, dmin, sj, amax, amin, vmax, vmin, _ = stats
        n = t.size
        last = float(a_next - a_last)
        pj = max(float(dmax), -float(dmin), abs(last)) / dt
        amax, amin = float(amax), float(amin)
        out.update({  # +0.0 whatever the sign of a zero extreme (max and min may keep either zero)
            "peak_accel_mps2": amax if amax > 0.0 else 0.0,
            "peak_decel_mps2": -amin if amin < 0.0 else 0.0,
            "peak_abs_accel_mps2": max(abs(amax), abs(amin)),
            "peak_jerk_mps3": pj,
            "peak_jerk_mps2_per_ms": pj * 1e-3,
            "rms_jerk_mps3": math.sqrt((float(sj) + last * last) / n) / dt,
            "peak_speed_mps": float(vmax),
            "min_speed_mps": float(vmin),
        })
    out.update({
        "reversed": bool(stats is not None and out["min_speed_mps"] < -REST_SPEED),
        "min_gap_m": min_gap,
        "collided": bool(min_gap is not None and min_gap <= 0.0),
        "arrival_time_s": arrival_after(t, int(stats[7])) if diverged_at is None and stats is not None else None,
        "diverged": diverged_at is not None,
        "diverged_at_s": diverged_at,
    })
    return out


_MEASURES = ("peak_accel_mps2", "peak_decel_mps2", "peak_abs_accel_mps2", "peak_jerk_mps3", "peak_jerk_mps2_per_ms",
             "rms_jerk_mps3", "peak_speed_mps", "min_speed_mps")


@dataclass(frozen=True)
class VehicleTrace:
    """One vehicle's trajectories: t [s], x [m], v [m/s], a [m/s^2], j [m/s^3], u [m/s^2], gap [m],
    spacing_error [m] (gap and spacing error NaN for a cruise lead, which has no predecessor)."""

    index: int
    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    a: np.ndarray
    j: np.ndarray
    u: np.ndarray
    gap: np.ndarray
    spacing_error: np.ndarray


@dataclass(frozen=True, eq=False)
class ConvoyResponse:
    """Trajectories and per-vehicle summaries of a simulated convoy.

    Arrays are shaped (vehicles, samples), row i-1 holding vehicle i. ``x`` is the front-bumper
    position [m], ``v`` speed [m/s], ``a`` acceleration [m/s^2], ``u`` desired acceleration
    (controller output, after any clipping) [m/s^2], ``j`` jerk [m/s^3] (module notes), ``gap``
    the bumper-to-bumper gap x_{i-1} - x_i - L_{i-1} [m], ``spacing_error`` gap - r - h v [m].
    With ``store=False`` the trajectory arrays are ``None`` and only ``min_gap``, ``collided``
    and `summary` are kept. ``lead`` is the desired profile on the simulation grid.
    ``vehicle_results``: what `platoon.simulate`'s ``on_vehicle`` returned for each vehicle (None
    without one).
    """

    t: np.ndarray
    lead: VelocityProfile
    platoon: Platoon
    dt: float
    min_gap: np.ndarray
    collided: np.ndarray
    summaries: tuple[dict, ...]
    x: np.ndarray | None = None
    v: np.ndarray | None = None
    a: np.ndarray | None = None
    u: np.ndarray | None = None
    a_next: np.ndarray | None = field(default=None, repr=False)  # a one step past the horizon
    vehicle_results: tuple | None = field(default=None, repr=False)  # of simulate's on_vehicle, per vehicle

    @property
    def n_vehicles(self) -> int:
        """Number of vehicles N (lead not counted)."""
        return self.platoon.n

    @property
    def stored(self) -> bool:
        """True when trajectories are kept."""
        return self.x is not None

    def _need(self) -> None:
        if not self.stored:
            raise ValueError("trajectories were not stored (simulate(..., store=False)); only summary() is available")

    @cached_property
    def j(self) -> np.ndarray:
        """Jerk (a[k+1] - a[k]) / dt [m/s^3], shape (vehicles, samples)."""
        self._need()
        return np.diff(np.concatenate((self.a, self.a_next[:, None]), axis=1), axis=1) / self.dt

    @cached_property
    def gap(self) -> np.ndarray:
        """Bumper-to-bumper gap to the predecessor [m]; NaN for a cruise lead (no predecessor)."""
        self._need()
        lengths = np.array([veh.length for veh in self.platoon.vehicles])
        prev = np.vstack((self.lead.x[None, :], self.x[:-1]))
        prev_len = np.concatenate(([lengths[0]], lengths[:-1]))[:, None]
        gap = prev - self.x - prev_len
        if self.platoon.lead == "cruise":
            gap[0] = np.nan
        return gap

    @cached_property
    def spacing_error(self) -> np.ndarray:
        """Spacing error e_i = gap - r - h v of eq. (3) [m]."""
        self._need()
        r = np.array([veh.standstill_gap for veh in self.platoon.vehicles])[:, None]
        h = np.array([c.headway for c in self.platoon.controllers])[:, None]
        return self.gap - r - h * self.v

    def vehicle(self, i: int) -> VehicleTrace:
        """Trajectories of vehicle i, 1 <= i <= N (paper numbering; the lead is ``lead``)."""
        self._need()
        if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not 1 <= i <= self.n_vehicles:
            raise IndexError(f"vehicle: index must be an integer in 1..{self.n_vehicles}, got {i!r}")
        k = int(i) - 1
        return VehicleTrace(index=int(i), t=self.t, x=self.x[k], v=self.v[k], a=self.a[k], j=self.j[k],
                            u=self.u[k], gap=self.gap[k], spacing_error=self.spacing_error[k])

    def summary(self) -> list[dict]:
        """Per-vehicle measures (JSON-ready, units in the keys): see `vehicle_summary`."""
        return [dict(s) for s in self.summaries]

    @property
    def string_amplification(self) -> float | None:
        """Peak |a| of the last vehicle over that of vehicle 1 [-] (`string_amplification`); None
        when a vehicle diverged (the peaks then measure the divergence, not the convoy)."""
        if self.diverged.any():
            return None
        return string_amplification(self.summaries[0]["peak_abs_accel_mps2"],
                                    self.summaries[-1]["peak_abs_accel_mps2"])

    @property
    def diverged(self) -> np.ndarray:
        """Per vehicle: it left the physical bound of `platoon.simulate` (bool array)."""
        return np.array([s["diverged"] for s in self.summaries], dtype=bool)

    @property
    def reversed(self) -> np.ndarray:
        """Per vehicle: it drove backwards at some time (bool array; see `vehicle_summary`)."""
        return np.array([s["reversed"] for s in self.summaries], dtype=bool)

    # ------------------------------------------------------------------ files
    def columns(self, every: int = 1) -> dict[str, np.ndarray]:
        """Flat named columns with units: time_s, lead_*, then x1_m, v1_mps, ... per vehicle.

        every : int
            Keep every `every`-th sample (1: all).
        """
        self._need()
        if isinstance(every, bool) or not isinstance(every, (int, np.integer)) or every < 1:
            raise ValueError(f"every: must be an integer >= 1, got {every!r}")
        k = slice(None, None, int(every))
        cols = {"time_s": self.t[k], "lead_x_m": self.lead.x[k], "lead_v_mps": self.lead.v[k],
                "lead_a_mps2": self.lead.a[k]}
        for i in range(self.n_vehicles):
            for name, unit in _SIGNALS:
                cols[f"{name}{i + 1}_{unit}"] = getattr(self, name)[i][k]
        return cols

    def to_csv(self, path: str | os.PathLike, every: int = 1) -> None:
        """Write the trajectories as one CSV (columns from `columns`), atomically, 10 significant digits."""
        cols = self.columns(every)
        data = np.column_stack(list(cols.values()))
        lines = [",".join(cols)]
        lines += [",".join(f"{v:.10g}" for v in row) for row in data]
        atomic_write_text(path, "\n".join(lines) + "\n")

    def to_npz(self, path: str | os.PathLike, every: int = 1) -> None:
        """Write the trajectories as an uncompressed NPZ (same names as `columns`), atomically and
        reproducibly (fixed zip timestamps), full precision."""
        cols = self.columns(every)

        def write(out) -> None:
            with zipfile.ZipFile(out, "w", compression=zipfile.ZIP_STORED) as zf:
                for name, arr in cols.items():
                    info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
                    with zf.open(info, "w", force_zip64=True) as fh:
                        np.lib.format.write_array(fh, np.ascontiguousarray(arr, dtype=float), allow_pickle=False)

        atomic_write(path, write)


__all__ = ["ConvoyResponse", "VehicleTrace", "vehicle_summary", "finish_pass", "summary_of_stats", "string_amplification"]
