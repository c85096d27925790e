"""The paper's analytic lead profiles between two stop signs: step, ramp and cubic ("smooth").

All three are rest-to-rest motions over a distance D [m] under a speed limit vmax [m/s]
(Tamilarasan & Guvenc 2017, section "Desired velocity profile", Fig. 3 and Table 2).

Defaults, and why (Table 2 of the paper)
----------------------------------------
The paper gives travel times over D = 720 m at vmax = 15.4 m/s of 46.1582 s (step), 55.7001 s (ramp)
and 60.2573 s (smooth), and says the ramp accelerates at 3 m/s^2. These do not agree with each
other:

* every profile under 15.4 m/s needs at least D / vmax = 46.753 s, so the step's 46.1582 s cannot
  be reached; our step takes exactly D / vmax = 46.753 s (1.29 % above the table);
* a symmetric ramp at a [m/s^2] takes T = D/vmax + vmax/a (it loses vmax/(2a) accelerating and
  the same braking). At 3 m/s^2 that is 51.886 s, not 55.7001 s. Solving the formula for the
  table's time gives a = vmax / (55.7001 - 46.753) = 1.721 m/s^2;
* a cubic rise v(t) = vmax (3 s^2 - 2 s^3), s = t / T_r, covers vmax T_r / 2 like a ramp of the
  same duration and peaks at 1.5 vmax / T_r, so T = D/vmax + 1.5 vmax / a_peak. With the same
  peak acceleration as the ramp this predicts 60.17 s: within 0.14 % of the table's smooth time.

So one number, a peak acceleration and deceleration of ``PAPER_PEAK_ACCEL`` = 1.72 m/s^2, shared
by ramp and cubic, reproduces both of the table's realisable times (the motions end at 55.706 s
and 60.183 s); the second agreement is a check, not a fit. The text's 3 m/s^2 ramp stays one
keyword away: ``ramp(accel=3.0)``. `table2` sets the table beside our travel times, which use
the toolkit's one at-rest definition (`profiles.rest`): each profile arrives at the first grid
sample at or after the exact end of its motion.

Short distances
---------------
When D is too short to reach vmax, each profile keeps its acceleration shape and peaks below
vmax (ramp: a triangle; cubic: rise straight into fall); the peak reached is the profile's
`peak_speed` and is recorded in ``meta["peak_speed_reached_mps"]`` with ``meta["reaches_vmax"]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import polynomial as P

from .errors import InfeasibleProfileError, ProfileError
from .profile import VelocityProfile, check_motion_samples, grid_size
from .ranges import check as _check

# The paper's numbers live in `profiles.defaults` (read by the command lines without numpy).
from .defaults import (DEFAULT_DT, PAPER_DISTANCE, PAPER_PEAK_ACCEL, PAPER_TEXT_RAMP_ACCEL,
                       PAPER_VMAX, TABLE2_TIMES)


@dataclass(frozen=True)
class _Segment:
    """One phase of a motion: duration [s] and acceleration polynomial in local time (ascending)."""

    duration: float
    accel: tuple[float, ...]
    start_speed: float | None = None  # set to force a speed jump at the segment start


def _piecewise(coeffs: np.ndarray, breaks: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, ...]:
    """x, v, a, j at times t of the piecewise polynomial x(t) = sum_k coeffs[i, k] (t - breaks[i])^k
    on [breaks[i], breaks[i+1]) (a time on a break belongs to the later piece).

    Horner's scheme on each sample's own piece, for x and its first three derivatives; plain
    NumPy (scipy.interpolate's PPoly did this before, and importing it cost a second of every
    command's start-up).
    """
    piece = np.clip(np.searchsorted(breaks, t, side="right") - 1, 0, coeffs.shape[0] - 1)
    tau = t - breaks[piece]
    c = coeffs[piece]  # (samples, powers), ascending
    out = []
    for _ in range(4):
        val = np.zeros_like(t)
        for k in range(c.shape[1] - 1, -1, -1):
            val = val * tau + c[:, k]
        out.append(val)
        c = c[:, 1:] * np.arange(1, c.shape[1])  # the derivative's coefficients
    return tuple(out)


def _build(segments: list[_Segment], name: str, smoothness: int, dt: float, meta: dict,
           min_samples: bool = True) -> VelocityProfile:
    """Sample a piecewise-polynomial motion exactly on a uniform grid of step dt [s].

    The grid is checked before it is allocated: at most `profiles.profile.MAX_SAMPLES` samples,
    and at least `MIN_MOTION_SAMPLES` (100) over the motion (a dt larger than the motion would
    report a travel time of 0).

    Quantities whose analytic value is unbounded (speed jumps for smoothness 0, acceleration
    jumps for smoothness <= 1) are replaced on the grid by the forward difference of the quantity
    above them, i.e. by one-sample impulses (see `profiles.profile`).
    """
    dt = _check("dt", dt)
    travel = sum(s.duration for s in segments)
    if min_samples:
        check_motion_samples(travel, dt, f"{name} profile")
    t = np.arange(grid_size(travel, dt)) * dt
    # Hold at rest after the stop: a final segment long enough to cover the grid.
    segments = [*segments, _Segment(duration=max(t[-1] - travel, 0.0) + dt, accel=(0.0,), start_speed=0.0)]
    breaks = np.concatenate(([0.0], np.cumsum([s.duration for s in segments])))
    coeffs = []
    x0 = v0 = 0.0
    for seg in segments:
        if seg.start_speed is not None:
            v0 = seg.start_speed
        xpoly = P.polyadd([x0, v0], P.polyint(P.polyint(seg.accel)))  # x(tau), ascending powers
        coeffs.append(np.pad(xpoly, (0, 6 - len(xpoly))))
        x0 = float(P.polyval(seg.duration, xpoly))
        v0 = float(P.polyval(seg.duration, P.polyder(xpoly)))
    x, v, a, j = _piecewise(np.array(coeffs), breaks, t)
    v[0] = 0.0  # at rest at the start stop, before any jump at t = 0+
    v[np.abs(v) < 1e-12] = 0.0
    if smoothness < 1:
        a = np.append(np.diff(v) / dt, 0.0)
    if smoothness < 2:
        j = np.append(np.diff(a) / dt, 0.0)
    meta = {"peak_speed_reached_mps": float(v.max()), **meta, "travel_time_exact_s": travel}
    return VelocityProfile(t=t, x=x, v=v, a=a, j=j, name=name, smoothness=smoothness, meta=meta)


def step(distance: float = PAPER_DISTANCE, vmax: float = PAPER_VMAX, *, dt: float = DEFAULT_DT) -> VelocityProfile:
    """The step profile: speed limit reached instantly, held, dropped instantly at the stop.

    The theoretical fastest motion under a speed limit and no other limit (the paper's
    reference, "not a practical scenario"). Travel time D / vmax exactly.

    Parameters
    ----------
    distance : float [m]
        Distance between the stop signs, > 0.
    vmax : float [m/s]
        Speed limit, > 0.
    dt : float [s]
        Grid step.

    Returns
    -------
    VelocityProfile
        With smoothness 0: peak acceleration and jerk are reported as ``inf``; the arrays hold
        one-sample impulses of height vmax/dt.
    """
    distance = _check("distance", distance)
    vmax = _check("vmax", vmax)
    return _build([_Segment(distance / vmax, (0.0,), start_speed=vmax)], "step", 0, dt,
                  {"kind": "step", "distance_m": distance, "vmax_mps": vmax, "reaches_vmax": True})


def ramp(distance: float = PAPER_DISTANCE, vmax: float = PAPER_VMAX, *, accel: float = PAPER_PEAK_ACCEL,
         decel: float | None = None, dt: float = DEFAULT_DT) -> VelocityProfile:
    """The ramp profile: constant acceleration, cruise at vmax, constant deceleration.

    Travel time T = D/vmax + vmax/(2 accel) + vmax/(2 decel) when vmax is reached, i.e. when
    D >= vmax^2/(2 accel) + vmax^2/(2 decel). Otherwise a triangle whose peak speed
    v_p = sqrt(2 D accel decel / (accel + decel)) stays below vmax.

    Parameters
    ----------
    distance : float [m]
        Distance between the stop signs, > 0.
    vmax : float [m/s]
        Speed limit, > 0.
    accel : float [m/s^2]
        Acceleration of the rise, > 0. Default 1.72 reproduces Table 2's 55.70 s (module notes);
        the paper's text names 3.0 (51.89 s).
    decel : float [m/s^2], optional
        Deceleration of the fall (positive number), default equal to `accel`.
    dt : float [s]
        Grid step.
    """
    distance = _check("distance", distance)
    vmax = _check("vmax", vmax)
    accel = _check("accel", accel)
    decel = accel if decel is None else _check("decel", decel)
    reach = vmax**2 / (2 * accel) + vmax**2 / (2 * decel)
    vp = vmax if distance >= reach else math.sqrt(2 * distance * accel * decel / (accel + decel))
    cruise = (distance - vp**2 / (2 * accel) - vp**2 / (2 * decel)) / vp
    segs = [_Segment(vp / accel, (accel,)), _Segment(max(cruise, 0.0), (0.0,)), _Segment(vp / decel, (-decel,))]
    segs = [s for s in segs if s.duration > 0]
    return _build(segs, "ramp", 1, dt, {"kind": "ramp", "distance_m": distance, "vmax_mps": vmax,
                                        "accel_mps2": accel, "decel_mps2": decel, "reaches_vmax": distance >= reach,
                                        "peak_speed_reached_mps": vp})


def cubic(distance: float = PAPER_DISTANCE, vmax: float = PAPER_VMAX, *, peak_accel: float | None = None,
          peak_decel: float | None = None, rise_time: float | None = None, fall_time: float | None = None,
          dt: float = DEFAULT_DT) -> VelocityProfile:
    """The paper's "smooth" profile: cubic-polynomial rise to vmax, cruise, cubic fall to rest.

    The rise is v(t) = v_p (3 s^2 - 2 s^3), s = t / T_r, which starts and ends with zero
    acceleration and peaks at 1.5 v_p / T_r mid-rise; the fall mirrors it over T_f. Each phase
    covers v_p T / 2, so T = D/v_p + (T_r + T_f)/2. Jerk is bounded (6 v_p / T_r^2 at the phase
    ends, where it jumps): smoothness 2.

    Give each phase either its duration or its peak acceleration; if neither phase is given,
    both use ``PAPER_PEAK_ACCEL`` (reproduces Table 2's 60.26 s to 0.12 %), and an unspecified
    fall mirrors the rise.

    Parameters
    ----------
    distance : float [m]
        Distance between the stop signs, > 0.
    vmax : float [m/s]
        Speed limit, > 0.
    peak_accel, peak_decel : float [m/s^2], optional
        Peak acceleration of the rise / deceleration of the fall (positive numbers).
    rise_time, fall_time : float [s], optional
        Durations of the rise / fall.
    dt : float [s]
        Grid step.

    Notes
    -----
    If D is too short to reach vmax, a phase given by its peak acceleration keeps that peak and a
    phase given by its duration keeps that duration, and the peak speed v_p < vmax is the one
    that makes the distance come out right.
    """
    distance = _check("distance", distance)
    vmax = _check("vmax", vmax)
    if peak_accel is not None and rise_time is not None:
        raise ProfileError("cubic: give either peak_accel or rise_time for the rise, not both")
    if peak_decel is not None and fall_time is not None:
        raise ProfileError("cubic: give either peak_decel or fall_time for the fall, not both")
    if peak_accel is None and rise_time is None:
        peak_accel = PAPER_PEAK_ACCEL
    if peak_decel is None and fall_time is None:
        peak_decel, fall_time = peak_accel, rise_time
    # Each phase: time = k_v * v_p + k_0 (k_v = 1.5/a_peak for a peak-specified phase, else 0).
    phases = []
    for label, peak, dur in (("peak_accel", peak_accel, rise_time), ("peak_decel", peak_decel, fall_time)):
        if peak is not None:
            phases.append((1.5 / _check(label, peak), 0.0))
        else:
            phases.append((0.0, _check(label.replace("peak_accel", "rise_time").replace("peak_decel", "fall_time"), dur)))
    kv = sum(p[0] for p in phases)
    k0 = sum(p[1] for p in phases)
    # Distance of rise + fall = v_p (T_r + T_f) / 2 = (kv v_p^2 + k0 v_p) / 2.
    reach = 0.5 * (kv * vmax**2 + k0 * vmax)
    if distance >= reach:
        vp = vmax
    elif kv == 0:
        vp = 2 * distance / k0
    else:
        vp = (-k0 + math.sqrt(k0**2 + 8 * kv * distance)) / (2 * kv)
    t_rise, t_fall = (p[0] * vp + p[1] for p in phases)
    cruise = (distance - 0.5 * vp * (t_rise + t_fall)) / vp

    def rise(T: float, sign: float) -> _Segment:
        # a(tau) = sign * 6 v_p / T^2 * tau * (1 - tau / T)
        return _Segment(T, (0.0, sign * 6 * vp / T**2, -sign * 6 * vp / T**3))

    segs = [rise(t_rise, 1.0), _Segment(max(cruise, 0.0), (0.0,)), rise(t_fall, -1.0)]
    segs = [s for s in segs if s.duration > 1e-12]
    return _build(segs, "smooth", 2, dt, {
        "kind": "smooth", "distance_m": distance, "vmax_mps": vmax, "rise_time_s": t_rise, "fall_time_s": t_fall,
        "peak_accel_mps2": 1.5 * vp / t_rise, "peak_decel_mps2": 1.5 * vp / t_fall, "reaches_vmax": distance >= reach,
        "peak_speed_reached_mps": vp})


#: Analytic profiles by name, as the command line and scenario files spell them.
ANALYTIC = {"step": step, "ramp": ramp, "smooth": cubic, "cubic": cubic}


def table2(distance: float = PAPER_DISTANCE, vmax: float = PAPER_VMAX, *, dt: float = DEFAULT_DT) -> list[dict]:
    """Table 2 of the paper beside this toolkit's step, ramp and smooth profiles at their defaults.

    Parameters
    ----------
    distance : float [m]
        Distance between the stop signs (the paper's 720 m by default).
    vmax : float [m/s]
        Speed limit (the paper's 15.4 m/s by default).
    dt : float [s]
        Grid step of the profiles.

    Returns
    -------
    list of dict, one per profile (step, ramp, smooth), keyed with units:
        ``profile``; ``paper_time_s`` [s], Table 2's travel time (None unless `distance` and
        `vmax` are the paper's); ``travel_time_s`` [s], `VelocityProfile.travel_time` (at rest by
        `profiles.rest`, on the grid); ``difference_pct`` [%], 100 (ours / paper - 1) (None without
        a paper time); ``peak_speed_mps`` [m/s]; ``peak_accel_mps2``, ``peak_decel_mps2``
        [m/s^2]; ``peak_jerk_mps3`` [m/s^3] (``inf`` where unbounded).
    """
    distance = _check("distance", distance)
    vmax = _check("vmax", vmax)
    paper = distance == PAPER_DISTANCE and vmax == PAPER_VMAX
    rows = []
    for key, make in (("step", step), ("ramp", ramp), ("smooth", cubic)):
        prof = make(distance, vmax, dt=dt)
        ours = prof.travel_time
        ref = TABLE2_TIMES[key] if paper else None
        rows.append({"profile": key, "paper_time_s": ref, "travel_time_s": ours,
                     "difference_pct": None if ref is None else 100 * (ours / ref - 1),
                     "peak_speed_mps": prof.peak_speed, "peak_accel_mps2": prof.peak_accel,
                     "peak_decel_mps2": prof.peak_decel, "peak_jerk_mps3": prof.peak_jerk})
    return rows


def minimum_time_bound(distance: float, vmax: float) -> float:
    """D / vmax [s]: no motion under the speed limit covers the distance faster."""
    return _check("distance", distance) / _check("vmax", vmax)


__all__ = ["step", "ramp", "cubic", "table2", "ANALYTIC", "TABLE2_TIMES", "PAPER_DISTANCE", "PAPER_VMAX",
           "PAPER_PEAK_ACCEL", "PAPER_TEXT_RAMP_ACCEL", "InfeasibleProfileError", "minimum_time_bound"]
