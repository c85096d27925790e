"""The loops of `profiles.comfort`, compiled by numba there (`profiles._jit.jit_kernel`): the
second-order sections of the ISO 2631-1 weightings stepped as scipy's ``sosfilt`` steps them,
operation for operation, and the sums and counts of `comfort.trace_pass` taken in the same pass.

Plain Python, so that each runs as written where numba is missing or disabled
(NUMBA_DISABLE_JIT); the tests check the machine code against these sources bit for bit, and
the filters against ``scipy.signal.sosfilt``.
"""

from __future__ import annotations

import math


def sos_steps(sos, x, y):
    """y[r] = the cascade of second-order sections `sos` (1 to 4 of them) applied to x[r] from
    rest, every row r (numba kernel; x, y shaped (rows, samples)).

    The loop of scipy's ``_sosfilt`` (scipy/signal/_sosfilt.pyx), written out in the same order
    of operations so that each row is the same to the bit (tested): transposed direct form II,
    x_new = b0 x + z0, z0 = b1 x - a1 x_new + z1, z1 = b2 x - a2 x_new. The filter state lives in
    scalars, not an array, so that it stays in registers (an array of state costs a store and a
    load on the recursion's critical path: twice the time); hence the fixed number of sections,
    enough for every weighting here (band 2, Wd 3, Wk 4).
    """
    ns = sos.shape[0]
    b00, b01, b02, a01, a02 = sos[0, 0], sos[0, 1], sos[0, 2], sos[0, 4], sos[0, 5]
    b10 = b11 = b12 = a11 = a12 = b20 = b21 = b22 = a21 = a22 = b30 = b31 = b32 = a31 = a32 = 0.0
    if ns > 1:
        b10, b11, b12, a11, a12 = sos[1, 0], sos[1, 1], sos[1, 2], sos[1, 4], sos[1, 5]
    if ns > 2:
        b20, b21, b22, a21, a22 = sos[2, 0], sos[2, 1], sos[2, 2], sos[2, 4], sos[2, 5]
    if ns > 3:
        b30, b31, b32, a31, a32 = sos[3, 0], sos[3, 1], sos[3, 2], sos[3, 4], sos[3, 5]
    for r in range(x.shape[0]):
        z00 = z01 = z10 = z11 = z20 = z21 = z30 = z31 = 0.0
        for n in range(x.shape[1]):
            x_cur = x[r, n]
            x_new = b00 * x_cur + z00
            z00 = b01 * x_cur - a01 * x_new + z01
            z01 = b02 * x_cur - a02 * x_new
            x_cur = x_new
            if ns > 1:
                x_new = b10 * x_cur + z10
                z10 = b11 * x_cur - a11 * x_new + z11
                z11 = b12 * x_cur - a12 * x_new
                x_cur = x_new
            if ns > 2:
                x_new = b20 * x_cur + z20
                z20 = b21 * x_cur - a21 * x_new + z21
                z21 = b22 * x_cur - a22 * x_new
                x_cur = x_new
            if ns > 3:
                x_new = b30 * x_cur + z30
                z30 = b31 * x_cur - a31 * x_new + z31
                z31 = b32 * x_cur - a32 * x_new
                x_cur = x_new
            y[r, n] = x_cur


def sos_pair_steps(sa, sb, x, ya, yb):
    """ya, yb = x filtered by the sections sa (2 of them) and sb (3), from rest, in one pass (numba
    kernel): each output bit for bit `sos_steps`' (the same operations in the same order).

    Filtering is latency bound (each sample waits for the previous one's result), so two
    independent filters stepped side by side cost little more than one: the band limiting and
    Wd of `filter_pair_trusted`, the two weightings every driveability row needs.
    """
    p00, p01, p02, q01, q02 = sa[0, 0], sa[0, 1], sa[0, 2], sa[0, 4], sa[0, 5]
    p10, p11, p12, q11, q12 = sa[1, 0], sa[1, 1], sa[1, 2], sa[1, 4], sa[1, 5]
    b00, b01, b02, a01, a02 = sb[0, 0], sb[0, 1], sb[0, 2], sb[0, 4], sb[0, 5]
    b10, b11, b12, a11, a12 = sb[1, 0], sb[1, 1], sb[1, 2], sb[1, 4], sb[1, 5]
    b20, b21, b22, a21, a22 = sb[2, 0], sb[2, 1], sb[2, 2], sb[2, 4], sb[2, 5]
    u00 = u01 = u10 = u11 = 0.0
    z00 = z01 = z10 = z11 = z20 = z21 = 0.0
    for n in range(x.shape[0]):
        x0 = x[n]
        x_cur = x0
        x_new = p00 * x_cur + u00
        u00 = p01 * x_cur - q01 * x_new + u01
        u01 = p02 * x_cur - q02 * x_new
        x_cur = x_new
        x_new = p10 * x_cur + u10
        u10 = p11 * x_cur - q11 * x_new + u11
        u11 = p12 * x_cur - q12 * x_new
        ya[n] = x_new
        x_cur = x0
        x_new = b00 * x_cur + z00
        z00 = b01 * x_cur - a01 * x_new + z01
        z01 = b02 * x_cur - a02 * x_new
        x_cur = x_new
        x_new = b10 * x_cur + z10
        z10 = b11 * x_cur - a11 * x_new + z11
        z11 = b12 * x_cur - a12 * x_new
        x_cur = x_new
        x_new = b20 * x_cur + z20
        z20 = b21 * x_cur - a21 * x_new + z21
        z21 = b22 * x_cur - a22 * x_new
        yb[n] = x_new


def trace_pass_steps(sa, sb, x, limit, dead_band):
    """One pass over a trace x [m/s^2] for every sum and count its comfort measures need (numba
    kernel of `trace_pass`): x filtered by the sections sa (2 of them, the band) and sb (3, Wd) as
    `sos_pair_steps` does, operation for operation, but summed instead of stored.

    The sections whose numerator is 1 - 2 z^-1 + z^-2 (the band's second, Wd's third: the
    high-pass double zero at z = 1) or starts with 1 (Wd's second) are stepped without those
    multiplications by 1 and -2, which are exact: the same bits in fewer operations (the loop is
    bound by its floating-point operations, not by the filters' latency). `trace_pass` checks
    that the sections have that form (`_unit_numerators`) before it calls this kernel.

    Returns (s4, s2, peak, outside, changes): the sum of (yb^2)^2 of the first filter's output
    and the sum of yw^2 of the second's, in sample order (`power_sums_steps`' order); max x; the
    samples with |x| > limit; the changes of sign between x > dead_band and x < -dead_band
    (`sign_changes`).
    """
    p00, p01, p02, q01, q02 = sa[0, 0], sa[0, 1], sa[0, 2], sa[0, 4], sa[0, 5]
    q11, q12 = sa[1, 4], sa[1, 5]  # numerator (1, -2, 1)
    b00, b01, b02, a01, a02 = sb[0, 0], sb[0, 1], sb[0, 2], sb[0, 4], sb[0, 5]
    b11, b12, a11, a12 = sb[1, 1], sb[1, 2], sb[1, 4], sb[1, 5]  # numerator (1, b11, b12)
    a21, a22 = sb[2, 4], sb[2, 5]  # numerator (1, -2, 1)
    u00 = u01 = u10 = u11 = 0.0
    z00 = z01 = z10 = z11 = z20 = z21 = 0.0
    s4 = 0.0
    s2 = 0.0
    peak = -math.inf
    outside = 0
    changes = 0
    side = 0
    for n in range(x.shape[0]):
        x0 = x[n]
        x_cur = x0
        x_new = p00 * x_cur + u00
        u00 = p01 * x_cur - q01 * x_new + u01
        u01 = p02 * x_cur - q02 * x_new
        x_cur = x_new
        x_new = x_cur + u10
        u10 = -2.0 * x_cur - q11 * x_new + u11
        u11 = x_cur - q12 * x_new
        sq = x_new * x_new
        s4 += sq * sq
        x_cur = x0
        x_new = b00 * x_cur + z00
        z00 = b01 * x_cur - a01 * x_new + z01
        z01 = b02 * x_cur - a02 * x_new
        x_cur = x_new
        x_new = x_cur + z10
        z10 = b11 * x_cur - a11 * x_new + z11
        z11 = b12 * x_cur - a12 * x_new
        x_cur = x_new
        x_new = x_cur + z20
        z20 = -2.0 * x_cur - a21 * x_new + z21
        z21 = x_cur - a22 * x_new
        s2 += x_new * x_new
        if x0 > peak:
            peak = x0
        outside += abs(x0) > limit
        # branches, not selects: a vehicle's trace stays on one side for long
        if x0 > dead_band:
            changes += side < 0
            side = 1
        elif x0 < -dead_band:
            changes += side > 0
            side = -1
    return s4, s2, peak, outside, changes


def power_sums_steps(x):
    """(sum of (x^2)^2, sum of x^2) over x, added in sample order (numba kernel of `power_sums`)."""
    s4 = 0.0
    s2 = 0.0
    for k in range(x.shape[0]):
        sq = x[k] * x[k]
        s2 += sq
        s4 += sq * sq
    return s4, s2


__all__ = ["sos_steps", "sos_pair_steps", "trace_pass_steps", "power_sums_steps"]
