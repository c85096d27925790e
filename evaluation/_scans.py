"""The compiled index scans of `evaluation.driveability`: where a trace crosses a level, peaks,
bottoms out, and the smallest time gap.

Each kernel is plain Python, compiled by numba where it can be (machine code cached on disk) and
tested equal, bit for bit, to the NumPy code of the measure it serves (`trace_scan` against
`driveability._peak_index`, `_trough_index`, ...; `time_gap_scan` against the masked quotient of
`min_time_gap`). The scans stop where their definitions stop, a few thousand samples into a
100 000-sample trace; the passes over every sample (filters, comfort band, sign reversals) are
one compiled loop of `profiles.comfort.trace_pass`.

`_scan_kernel` compiles the callees with it (`profiles._jit.jit_kernel`'s ``callees``): numba
resolves a callee by the global name it finds when it compiles the caller.
"""

from __future__ import annotations

import math
from functools import lru_cache


def trace_scan(t, a, k0, amax, threshold, floor, dead_band, rest_band, max_rest, tol, fraction):
    """The sample indices behind the measures of one trace, in a few loops that stop where the
    definitions stop (numba kernel of `driveability.measures_trusted`; tested equal to the NumPy
    functions of `evaluation.driveability` on every packaged trace and on random ones).

    amax is the trace's maximum [m/s^2] (`profiles.comfort.trace_pass` takes it in its pass).
    Returns (kr, kp, kb, km, kt_max, kt_peak): kr the first sample at or after k0 with
    a >= threshold (-1: none; `_crossing_time`), kp the first peak (`_peak_index`: of the rise
    from kr, or where there is none from the first sample reaching floor), kb the first
    sample at or after k0 reaching fraction * a[kp] (the bump's level), km the global maximum's
    plateau start (`kick`), kt_max and kt_peak the first troughs after km and kp
    (`_trough_index`, whose event ends at rest in the band rest_band [m/s^2] for as long as the
    rise, at most max_rest [s]; -1 where kp is -1).
    The full passes (comfort-band count, sign reversals, filters) are `trace_pass`'s.
    """
    n = a.shape[0]
    kr = -1
    for k in range(k0, n):
        if a[k] >= threshold:
            kr = k
            break
    ks = kr
    if ks < 0 and floor < threshold:  # a rise below the threshold
        for k in range(k0, n):
            if a[k] >= floor:
                ks = k
                break
    kp = -1
    kb = -1
    if ks >= 0:
        kp = _rise_peak(a, ks, dead_band, tol)
        level = fraction * a[kp]
        for k in range(k0, n):
            if a[k] >= level:
                kb = k
                break
    km = _first_near(a, 0, n, amax, tol)  # amax = a.max(), NumPy's (vectorised) pass
    kt_max = _trough(t, a, km, dead_band, rest_band, max_rest, tol)
    if kp == km:  # a single-peaked rise: one trough serves both
        kt_peak = kt_max
    else:
        kt_peak = _trough(t, a, kp, dead_band, rest_band, max_rest, tol) if kp >= 0 else -1
    return kr, kp, kb, km, kt_max, kt_peak


def _first_near(a, lo, hi, value, tol):
    """First index in [lo, hi) with |a - value| <= tol (`_plateau_start`); hi - 1 if none (cannot
    happen: value is a sample of the range)."""
    for k in range(lo, hi):
        if abs(a[k] - value) <= tol:
            return k
    return hi - 1


def _rise_peak(a, kr, dead_band, tol):
    """`_peak_index` from the crossing at kr: the rise ends before a first falls more than
    dead_band below its running maximum; the peak is the plateau start of the rise's maximum."""
    n = a.shape[0]
    top = a[kr]
    end = n
    for k in range(kr, n):
        if a[k] > top:
            top = a[k]
        if top - a[k] > dead_band:
            end = k
            break
    top = a[kr]
    for k in range(kr, end):
        if a[k] > top:
            top = a[k]
    return _first_near(a, kr, end, top, tol)


def _trough(t, a, kp, dead_band, rest_band, max_rest, tol):
    """`_trough_index`: the first trough after sample kp, within the event (`_event_end`)."""
    n = a.shape[0]
    last_rest = 0
    for k in range(kp, -1, -1):
        if abs(a[k]) <= rest_band:
            last_rest = k
            break
    need = min(t[kp] - t[last_rest], max_rest)
    eps = 1e-9 * max(need, 1.0)
    end = n
    k = kp
    while k < n:  # stretches at rest [start, stop) from kp on: the first one as long as `need`
        if abs(a[k]) <= rest_band:
            start = k
            while k < n and abs(a[k]) <= rest_band:
                k += 1
            if t[k - 1] - t[start] >= need - eps:
                target = t[start] + need - eps
                lo, hi = 0, n  # np.searchsorted(t, target) (side "left") over the whole grid
                while lo < hi:
                    mid = (lo + hi) // 2
                    if t[mid] < target:
                        lo = mid + 1
                    else:
                        hi = mid
                end = lo + 1
                break
        else:
            k += 1
    low = a[kp]
    stop = end
    for k in range(kp, end):
        if a[k] < low:
            low = a[k]
        if a[k] - low > dead_band:
            stop = k
            break
    low = a[kp]
    for k in range(kp, stop):
        if a[k] < low:
            low = a[k]
    return _first_near(a, kp, stop, low, tol)


def time_gap_scan(g, s, moving_speed):
    """min of g / s over the samples with s > moving_speed, inf if none (numba kernel of
    `_min_time_gap`: the same quotients, so the same minimum).

    A division costs several times the rest of a sample's work, and once the minimum has
    settled almost no sample can lower it: the quotient is formed only where g <= low s, widened
    by 1e-15 relative and 1e-300 absolute (a rounded g / s < low implies g < low s (1 + 2.3e-16)
    for s > 0, and the widening covers that and the rounding of low s, or its underflow). Every
    sample that could set the minimum is divided as before, so the result is the same number.
    """
    low = math.inf
    for k in range(g.shape[0]):
        sk = s[k]
        if sk > moving_speed:
            gk = g[k]
            bound = low * sk
            if gk <= bound + abs(bound) * 1e-15 + 1e-300:
                q = gk / sk
                if q < low:
                    low = q
    return low


@lru_cache(maxsize=1)
def _gap_kernel():
    """`time_gap_scan` compiled by numba, or None (see `_scan_kernel`)."""
    from profiles._jit import jit_kernel

    def signature(types):
        arr = types.Array(types.float64, 1, "A", readonly=True)
        return types.float64(arr, arr, types.float64)

    return jit_kernel(time_gap_scan, signature)[0]


@lru_cache(maxsize=1)
def _scan_kernel():
    """`trace_scan` compiled by numba with its callees (`profiles._jit.jit_kernel`: machine code
    cached on disk), or None when numba is missing, disabled or fails:
    `driveability.measures_trusted` then runs the NumPy functions."""
    from profiles._jit import jit_kernel

    def arr(types):
        return types.Array(types.float64, 1, "A", readonly=True)

    def first_near(types):
        f8, i8 = types.float64, types.int64
        return types.intp(arr(types), i8, i8, f8, f8)

    def rise_peak(types):
        f8, i8 = types.float64, types.int64
        return types.intp(arr(types), i8, f8, f8)

    def trough(types):
        f8, i8 = types.float64, types.int64
        return types.intp(arr(types), arr(types), i8, f8, f8, f8, f8)

    def signature(types):
        f8, i8 = types.float64, types.int64
        return types.UniTuple(types.intp, 6)(arr(types), arr(types), i8, f8, f8, f8, f8, f8, f8, f8, f8)

    return jit_kernel(trace_scan, signature,
                      callees=((_first_near, first_near), (_rise_peak, rise_peak), (_trough, trough)))[0]


__all__ = ["trace_scan", "time_gap_scan"]
