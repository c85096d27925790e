"""Comfort measures of an acceleration trace: jerk and vibration dose value (VDV).

Used by the optimiser (`profiles.optimal`) to report its profiles and by `evaluation` to score each
convoy vehicle. All functions take an acceleration trace a [m/s^2] sampled uniformly at step
dt [s].

Jerk
----
Jerk is the forward difference of acceleration divided by dt [m/s^3]. The paper's jerk figures
(e.g. 4e-3 "m/s^3" for a ramp convoy, 1.685e-3 for the new gains) are of the size of per-sample
differences of acceleration at 1 ms, i.e. jerk times dt; `peak_jerk_per_sample` returns that
convention, in [m/s^2 per sample], and says so in its name.

Vibration dose value, eq. (4) of the paper
-------------------------------------------
VDV = (integral of a_w(t)^4 dt)^(1/4) [m/s^1.75], where a_w is the filtered acceleration. Three
filters are offered:

``"band"`` (default, the paper's)
    Band limiting to 1-32 Hz after Horste, realised as in ISO 2631-1 Annex A: a two-pole
    Butterworth high-pass at f1 = 1 Hz times a two-pole Butterworth low-pass at f2 = 32 Hz.
``"wd"``
    ISO 2631-1 frequency weighting Wd (horizontal, seated: x and y axes): band limiting
    0.4-100 Hz and the acceleration-velocity transition f3 = f4 = 2 Hz, Q4 = 0.63.
``"wk"``
    ISO 2631-1 weighting Wk (vertical): band limiting 0.4-100 Hz, transition f3 = f4 = 12.5 Hz,
    Q4 = 0.63, and upward step f5 = 2.37 Hz, Q5 = 0.91, f6 = 3.35 Hz, Q6 = 0.91.
``None``
    No filter (the raw trace).

The analog filters of ISO 2631-1 are discretised by the bilinear transform. Sample rate: the
bilinear map compresses frequency by tan(pi f / fs) / (pi f / fs), so the sampled filter follows
the analog one to within 1 % only well below Nyquist; `min_sample_rate` asks for fs >= 10 f2
(320 Hz for ``"band"``, 1 kHz for ``"wd"``/``"wk"``). Measured against the analog response at
the ISO one-third-octave frequencies: at fs = 10 f2 the gain error below f2 / 2 is 0.1 % for
``"band"`` and 0.9 % for ``"wd"``/``"wk"`` (1.4 % at 8 f2, 6 % at 4 f2); the toolkit's 1 ms grid
meets the requirement for all three. `vdv` refuses a
coarser trace rather than return a silently wrong number.

The fourth power of eq. (4) is formed as (a_w^2)^2, two IEEE products with the same bits on
every machine (NumPy's ``a_w**4`` calls a pow() whose last bit depends on the CPU's SIMD library,
and which is about 60 times slower for negative values). The discretised sections are designed
once per (weighting, sample rate) and applied by a compiled loop that is scipy's ``sosfilt``
operation for operation (`filter_trusted`, `filter_pair_trusted`: the band and Wd in one pass),
the same numbers bit for bit; without numba, scipy's own.

Sums in sample order
--------------------
The integral of eq. (4) and the mean square of the weighted r.m.s. are sums over the samples,
taken in sample order, one addition after another (`power_sums`): the order in which a loop that
filters and sums in one pass adds them (`trace_pass`, which never stores the filtered trace), so
that `vdv`, `dose`, `rms` and that pass give the same bits. Without numba the same sequential sums
come from ``np.cumsum`` (an accumulation, which cannot reorder). NumPy's ``np.sum`` adds
pairwise instead; the two differ in the last bits only (relative 1e-14 on a 100 000-sample trace,
with a bound of n eps for the sequential sum of n positive terms, 1e-11 at 10^5 samples).

References
----------
ISO 2631-1:1997, Mechanical vibration and shock - Evaluation of human exposure to whole-body
vibration, Annex A (frequency weightings). ISO 8041-1:2017, Annex B (tables of weighting factors).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, NamedTuple

import numpy as np

from ._comfort_steps import power_sums_steps, sos_pair_steps, sos_steps, trace_pass_steps  # noqa: F401
from .errors import ProfileError


@dataclass(frozen=True)
class Weighting:
    """Parameters of an ISO 2631-1 Annex A weighting [Hz]; ``None`` drops that stage."""

    name: str
    f1: float  # high-pass band limit [Hz]
    f2: float  # low-pass band limit [Hz]
    f3: float | None = None  # acceleration-velocity transition zero [Hz]
    f4: float | None = None  # acceleration-velocity transition pole pair [Hz]
    q4: float | None = None
    f5: float | None = None  # upward step zero pair [Hz]
    q5: float | None = None
    f6: float | None = None  # upward step pole pair [Hz]
    q6: float | None = None


WEIGHTINGS = {
    "band": Weighting("band", 1.0, 32.0),
    "wd": Weighting("wd", 0.4, 100.0, 2.0, 2.0, 0.63),
    "wk": Weighting("wk", 0.4, 100.0, 12.5, 12.5, 0.63, 2.37, 0.91, 3.35, 0.91),
}


def _weighting(name: str | None) -> Weighting | None:
    if name is None or name == "none":
        return None
    try:
        return WEIGHTINGS[name]
    except (KeyError, TypeError):
        raise ProfileError(f"weighting: must be one of {', '.join(WEIGHTINGS)} or none, got {name!r}") from None


def analog_weighting(name: str) -> tuple[np.ndarray, np.ndarray]:
    """Numerator and denominator of the analog weighting H(s) (descending powers of s [rad/s]).

    ISO 2631-1 Annex A: H = H_h H_l H_t H_s with
    H_h = s^2 / (s^2 + sqrt2 w1 s + w1^2),  H_l = w2^2 / (s^2 + sqrt2 w2 s + w2^2),
    H_t = (1 + s/w3) / (1 + s/(Q4 w4) + s^2/w4^2),
    H_s = (1 + s/(Q5 w5) + s^2/w5^2) / (1 + s/(Q6 w6) + s^2/w6^2) * (w5/w6)^2.
    """
    w = _weighting(name)
    if w is None:
        return np.array([1.0]), np.array([1.0])
    tau = 2 * math.pi
    w1, w2 = tau * w.f1, tau * w.f2
    num = np.polymul([1.0, 0.0, 0.0], [w2**2])
    den = np.polymul([1.0, math.sqrt(2) * w1, w1**2], [1.0, math.sqrt(2) * w2, w2**2])
    if w.f3 is not None:
        w3, w4 = tau * w.f3, tau * w.f4
        num = np.polymul(num, [1.0 / w3, 1.0])
        den = np.polymul(den, [1.0 / w4**2, 1.0 / (w.q4 * w4), 1.0])
    if w.f5 is not None:
        w5, w6 = tau * w.f5, tau * w.f6
        num = np.polymul(num, np.array([1.0 / w5**2, 1.0 / (w.q5 * w5), 1.0]) * (w5 / w6) ** 2)
        den = np.polymul(den, [1.0 / w6**2, 1.0 / (w.q6 * w6), 1.0])
    return num, den


def analog_gain(name: str, f: Any) -> np.ndarray:
    """|H(j 2 pi f)| of the analog weighting at frequencies f [Hz] (dimensionless)."""
    num, den = analog_weighting(name)
    from scipy import signal

    _, h = signal.freqs(num, den, worN=2 * np.pi * np.atleast_1d(np.asarray(f, dtype=float)))
    return np.abs(h)


def min_sample_rate(name: str | None) -> float:
    """Smallest sample rate [Hz] at which `vdv` applies the weighting (10 x its upper band limit f2)."""
    w = _weighting(name)
    return 0.0 if w is None else 10.0 * w.f2


def digital_weighting(name: str, fs: float) -> np.ndarray:
    """Second-order sections of the weighting discretised at sample rate fs [Hz] (bilinear).

    A fresh copy of `_sections` (the design is cached: a sweep filters thousands of traces at
    one rate, and the design costs more than filtering a trace).
    """
    if not (math.isfinite(fs) and fs > 0):
        raise ProfileError(f"sample rate: must be > 0 Hz, got {fs!r}")
    _weighting(name)  # a bad name fails here with its message, before the cache sees it
    return _sections(name, float(fs)).copy()


@lru_cache(maxsize=32)
def _sections(name: str | None, fs: float) -> np.ndarray:
    """`digital_weighting` of a validated name and rate, computed once per (name, fs), read-only."""
    if (name, fs) in _DESIGNED:
        sos = np.array(_DESIGNED[name, fs], dtype=np.float64)
    else:
        sos = design_sections(name, fs)
    sos.flags.writeable = False
    return sos


def design_sections(name: str | None, fs: float) -> np.ndarray:
    """The bilinear design of `digital_weighting` by scipy.signal (tf2zpk, bilinear_zpk, zpk2sos)."""
    from scipy import signal

    num, den = analog_weighting(name)
    z, p, k = signal.tf2zpk(num, den)
    zd, pd, kd = signal.bilinear_zpk(z, p, k, fs)
    return np.ascontiguousarray(signal.zpk2sos(zd, pd, kd), dtype=np.float64)


#: `design_sections` at the sample rates the toolkit's grids use (1 kHz is the default 1 ms grid),
#: written out: importing scipy.signal costs 0.3-2 s (it pulls in scipy.stats), more than most
#: commands' own work. They are also the same on every machine, where scipy's design is not to the
#: last bit (its roots come from LAPACK, whose last bits depend on the CPU):
#: tests/profiles/test_comfort.py checks every entry against `design_sections` to 1e-14
#: relative; other rates are designed when first asked for.
_DESIGNED: dict[tuple[str, float], tuple[tuple[float, ...], ...]] = {
    ('band', 500.0): (
        (0.030245452497719767, 0.060490904995439534, 0.030245452497719767, 1.0, -1.4486647570299502, 0.5707263592301185),
        (1.0, -2.0, 1.0, 1.0, -1.9822291636328333, 0.9823856803532847)),
    ('band', 1000.0): (
        (0.00873197822290725, 0.0174639564458145, 0.00873197822290725, 1.0, -1.718149437704884, 0.7532328759494475),
        (1.0, -2.0, 1.0, 1.0, -1.9911143214339062, 0.9911536248431552)),
    ('band', 2000.0): (
        (0.0023481578765146517, 0.004696315753029303, 0.0023481578765146517, 1.0, -1.858162331313216, 0.8675758511757953),
        (1.0, -2.0, 1.0, 1.0, -1.9955571279998905, 0.9955669757038953)),
    ('wd', 1000.0): (
        (0.0003997050466813477, 0.0007994100933626954, 0.0003997050466813477, 1.0, -1.1682606671932643, 0.4241182066156165),
        (1.0, 0.012487906781949332, -0.9875120932180507, 1.0, -1.9800947731320504, 0.9802511213211293),
        (1.0, -2.0, 1.0, 1.0, -1.9964456992522432, 0.9964520045835634)),
    ('wd', 2000.0): (
        (6.200094118245762e-05, 0.00012400188236491523, 6.200094118245762e-05, 1.0, -1.5645039861011991, 0.6436623167564759),
        (1.0, 0.006263507916722699, -0.9937364920832773, 1.0, -1.990036991985733, 0.9900762741291411),
        (1.0, -2.0, 1.0, 1.0, -1.9982228475257058, 0.9982244252598494)),
    ('wk', 1000.0): (
        (0.0024410984344848887, 0.004882196868969777, 0.0024410984344848887, 1.0, -1.1682606671932636, 0.42411820661561594),
        (1.0, 0.07557210665134284, -0.9244278933486572, 1.0, -1.8770204776231196, 0.8828186220802792),
        (1.0, -1.9835498596475398, 0.9837697942847312, 1.0, -1.9766986122056576, 0.9771365454537873),
        (1.0, -2.0, 1.0, 1.0, -1.9964456992522432, 0.9964520045835634)),
    ('wk', 2000.0): (
        (0.0003830867590397292, 0.0007661735180794584, 0.0003830867590397292, 1.0, -1.5645039861011985, 0.6436623167564753),
        (1.0, 0.03851369356508072, -0.9614863064349193, 1.0, -1.9380784434465244, 0.9395734000754586),
        (1.0, -1.9917962881979525, 0.991851498151209, 1.0, -1.9883914835134768, 0.9885016053090504),
        (1.0, -2.0, 1.0, 1.0, -1.9982228475257058, 0.9982244252598494)),
}


def digital_gain(name: str, f: Any, fs: float) -> np.ndarray:
    """|H(e^{j 2 pi f / fs})| of the discretised weighting at f [Hz] (dimensionless)."""
    from scipy import signal

    _, h = signal.sosfreqz(digital_weighting(name, fs), worN=np.atleast_1d(np.asarray(f, dtype=float)), fs=fs)
    return np.abs(h)


def _check_trace(a: Any, dt: float) -> np.ndarray:
    """The trace as a float array and dt in (0, 10] s, or ProfileError naming which is wrong."""
    from .ranges import DT

    if isinstance(a, (str, bytes, dict)) or a is None:
        raise ProfileError(f"acceleration trace: must be an array of numbers [m/s^2], got {type(a).__name__}")
    try:
        arr = np.asarray(a, dtype=float)
    except (TypeError, ValueError, OverflowError) as exc:
        raise ProfileError(f"acceleration trace: must be an array of numbers [m/s^2] ({exc})") from None
    if arr.ndim != 1 or arr.size < 2:
        raise ProfileError("acceleration trace: needs a 1-D array of at least 2 samples")
    if not np.all(np.isfinite(arr)):
        raise ProfileError("acceleration trace: contains NaN or infinite values")
    DT.check(dt, "dt")
    return arr


def weighted(a: Any, dt: float, weighting: str | None = "band") -> np.ndarray:
    """The trace filtered by `weighting`, starting from rest (zero initial state) [m/s^2]."""
    arr = _check_trace(a, dt)
    if _weighting(weighting) is None:
        return arr.copy()
    check_sample_rate(dt, weighting)
    return filter_trusted(arr, dt, weighting)


def check_sample_rate(dt: float, weighting: str) -> None:
    """`ProfileError` unless 1 / dt [Hz] reaches `min_sample_rate` of the weighting (module notes)."""
    fs = 1.0 / dt
    need = min_sample_rate(weighting)
    if fs < need * (1 - 1e-9):
        raise ProfileError(f"dt: {dt:g} s is too coarse for the {weighting!r} weighting; "
                           f"it needs a sample rate >= {need:g} Hz (dt <= {1 / need:g} s); resample first")


def filter_trusted(a: np.ndarray, dt: float, weighting: str, out: np.ndarray | None = None) -> np.ndarray:
    """`weighted` without the checks, for callers that validated the trace, dt and the rate.

    a : float64 array (n,) or (rows, n), filtered along its last axis, each row from rest; the
    result (`out` if given, same shape) is bit for bit `scipy.signal.sosfilt` of the cached
    sections (`_sections`): the same transposed direct form II, in the same order, compiled
    (`_sos_kernel`) so that a row costs one pass with no copies.
    """
    sos = _sections(weighting, 1.0 / dt)
    kernel = _sos_kernel() if sos.shape[0] <= MAX_SECTIONS else None
    if kernel is None:  # numba missing: scipy's own loop (the same arithmetic)
        from scipy import signal

        y = signal.sosfilt(sos.copy(), a, axis=-1)  # a writable copy: its Cython loop refuses read-only
        if out is None:
            return y
        out[...] = y
        return out
    x = np.ascontiguousarray(a, dtype=np.float64)
    y = np.empty_like(x) if out is None else out
    kernel(sos, x.reshape(-1, x.shape[-1]), y.reshape(-1, x.shape[-1]))
    return y


#: Sections `sos_steps` takes at most.
MAX_SECTIONS = 4


@lru_cache(maxsize=1)
def _pair_kernel():
    """`sos_pair_steps` compiled by numba, or None (see `_sos_kernel`)."""
    from ._jit import jit_kernel

    def signature(types):
        f8 = types.float64
        sec = types.Array(f8, 2, "C", readonly=True)
        return types.void(sec, sec, types.Array(f8, 1, "A", readonly=True), types.Array(f8, 1, "C"),
                          types.Array(f8, 1, "C"))

    return jit_kernel(sos_pair_steps, signature)[0]


def filter_pair_trusted(a: np.ndarray, dt: float, first: str = "band", second: str = "wd",
                        out: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(`filter_trusted` of a 1-D trace by `first`, and by `second`), in one pass when the two
    have 2 and 3 sections (band and Wd: `sos_pair_steps`); bit for bit the two separate calls."""
    sa, sb = _sections(first, 1.0 / dt), _sections(second, 1.0 / dt)
    kernel = _pair_kernel() if sa.shape[0] == 2 and sb.shape[0] == 3 and a.ndim == 1 else None
    if kernel is None:
        return (filter_trusted(a, dt, first, None if out is None else out[0]),
                filter_trusted(a, dt, second, None if out is None else out[1]))
    ya, yb = (np.empty(a.shape) for _ in range(2)) if out is None else out
    kernel(sa, sb, np.asarray(a, dtype=np.float64), ya, yb)
    return ya, yb


@lru_cache(maxsize=1)
def _pass_kernel():
    """`trace_pass_steps` compiled by numba, or None (see `_sos_kernel`)."""
    from ._jit import jit_kernel

    def signature(types):
        f8, i8 = types.float64, types.int64
        sec = types.Array(f8, 2, "C", readonly=True)
        return types.Tuple((f8, f8, f8, i8, i8))(sec, sec, types.Array(f8, 1, "A", readonly=True), f8, f8)

    return jit_kernel(trace_pass_steps, signature)[0]


@lru_cache(maxsize=32)
def _unit_numerators(first: str, second: str, fs: float) -> bool:
    """Whether the sections of `first` and `second` at fs [Hz] have the form `trace_pass_steps`
    takes: 2 and 3 sections, the second numerator of `first` and the third of `second` (1, -2, 1),
    the second of `second` starting with 1 (the bilinear band and Wd at every rate tried, 320 Hz
    to 2.5 kHz: the gain goes into the first section, the high-pass double zero at z = 1 into the
    last); checked once per rate."""
    sa, sb = _sections(first, fs), _sections(second, fs)
    return (sa.shape[0] == 2 and sb.shape[0] == 3 and tuple(sa[1, :3]) == (1.0, -2.0, 1.0)
            and sb[1, 0] == 1.0 and tuple(sb[2, :3]) == (1.0, -2.0, 1.0))


class TracePass(NamedTuple):
    """What `trace_pass` takes of a trace a [m/s^2] in one pass.

    dose_sum : sum of aw^4 [m^4/s^8] of the first weighting's output (`dose_of_sum`), None where not asked for;
    square_sum : sum of aw^2 [m^2/s^4] of the second's (`rms_of_sum`), None likewise;
    peak : max a [m/s^2]; outside : samples with |a| > limit; sign_changes : `sign_changes` of a.
    """

    dose_sum: float | None
    square_sum: float | None
    peak: float
    outside: int
    sign_changes: int


def trace_pass(a: np.ndarray, dt: float, first: str | None, second: str | None, limit: float,
               dead_band: float) -> TracePass:
    """The sums and counts of a validated 1-D trace a [m/s^2] (step dt [s]) behind its VDV (by
    `first`, eq. 4), weighted r.m.s. (by `second`), comfort-band time (|a| > limit [m/s^2]) and
    sign changes (beyond +-dead_band [m/s^2]); a weighting None is skipped (a grid too coarse).

    With the band and Wd (2 and 3 sections) and numba: one compiled pass that filters without
    storing (`trace_pass_steps`). Otherwise the filters (`filter_trusted`), `power_sums` and NumPy
    counts: the same numbers bit for bit either way (the same operations, in the same order).
    """
    sa = None if first is None else _sections(first, 1.0 / dt)
    sb = None if second is None else _sections(second, 1.0 / dt)
    kernel = None
    if sa is not None and sb is not None and a.ndim == 1 and _unit_numerators(first, second, 1.0 / dt):
        kernel = _pass_kernel()
    if kernel is not None:
        s4, s2, peak, outside, changes = kernel(sa, sb, np.asarray(a, dtype=np.float64), float(limit),
                                                float(dead_band))
        return TracePass(float(s4), float(s2), float(peak), int(outside), int(changes))
    ya = yb = None
    if sa is not None and sb is not None:
        ya, yb = filter_pair_trusted(a, dt, first, second)
    elif sa is not None:
        ya = filter_trusted(a, dt, first)
    elif sb is not None:
        yb = filter_trusted(a, dt, second)
    return TracePass(None if ya is None else power_sums(ya)[0], None if yb is None else power_sums(yb)[1],
                     float(np.max(a)), int(np.count_nonzero(np.abs(a) > limit)), sign_changes(a, dead_band))


def sign_changes(a: np.ndarray, dead_band: float) -> int:
    """Changes of sign of a trace a [m/s^2] between a > dead_band and a < -dead_band [m/s^2],
    excursions inside the dead band ignored (the shuffle count of `evaluation.driveability`)."""
    arr = np.asarray(a, dtype=float)
    sign = np.sign(arr) * (np.abs(arr) > dead_band)
    sign = sign[sign != 0]
    return int(np.count_nonzero(np.diff(sign))) if sign.size > 1 else 0


@lru_cache(maxsize=1)
def _sos_kernel():
    """`sos_steps` compiled by numba (cached on disk beside this file, like `platoon.recursion`),
    or None when numba is missing, disabled or fails: `filter_trusted` then calls scipy."""
    from ._jit import jit_kernel

    def signature(types):
        f8 = types.float64
        return types.void(types.Array(f8, 2, "C", readonly=True), types.Array(f8, 2, "C", readonly=True),
                          types.Array(f8, 2, "C"))

    return jit_kernel(sos_steps, signature)[0]


@lru_cache(maxsize=1)
def _sums_kernel():
    """`power_sums_steps` compiled by numba, or None (see `_sos_kernel`)."""
    from ._jit import jit_kernel

    def signature(types):
        f8 = types.float64
        return types.UniTuple(f8, 2)(types.Array(f8, 1, "A", readonly=True))

    return jit_kernel(power_sums_steps, signature)[0]


def power_sums(aw: np.ndarray) -> tuple[float, float]:
    """(sum of aw^4 [m^4/s^8], sum of aw^2 [m^2/s^4]) of a trace aw [m/s^2], in sample order
    (module notes, "Sums in sample order"); aw^4 formed as (aw^2)^2."""
    x = np.asarray(aw, dtype=np.float64)
    if x.ndim != 1:
        x = x.ravel()
    if x.size == 0:
        return 0.0, 0.0
    kernel = _sums_kernel()
    if kernel is not None:
        s4, s2 = kernel(x)
        return float(s4), float(s2)
    sq = np.square(x)
    s2 = float(np.cumsum(sq)[-1])  # an accumulation adds in order: the kernel's bits
    np.square(sq, out=sq)
    return float(np.cumsum(sq)[-1]), s2


def dose(aw: np.ndarray, dt: float) -> float:
    """(integral of aw^4 dt)^(1/4) [m/s^1.75] of an already weighted trace aw [m/s^2] (eq. 4).

    aw^4 is formed as (aw^2)^2, two IEEE products: the same bits on every machine, where NumPy's
    ``aw**4`` calls a pow() whose last bit depends on the CPU's SIMD library and which runs about
    60 times slower on negative values (SVML's slow path). The integral is the rectangle rule,
    summed in sample order (`power_sums`).
    """
    return dose_of_sum(power_sums(aw)[0], dt)


def dose_of_sum(s4: float, dt: float) -> float:
    """eq. (4) from the sum s4 of aw^4 over the samples [m^4/s^8] and the step dt [s]: (s4 dt)^(1/4)
    [m/s^1.75]; the one formula behind `dose` and `trace_pass`'s callers."""
    return float((s4 * dt) ** 0.25)


def rms(aw: np.ndarray) -> float:
    """Root mean square of a trace aw [m/s^2] (ISO 2631-1 eq. 1 for a weighted one), the squares
    summed in sample order (`power_sums`)."""
    size = int(np.size(aw))
    return rms_of_sum(power_sums(aw)[1], size)


def rms_of_sum(s2: float, n: int) -> float:
    """sqrt(s2 / n) [m/s^2] from the sum s2 of n squares [m^2/s^4]: `rms`'s formula, shared."""
    return math.sqrt(s2 / n)


def vdv(a: Any, dt: float, weighting: str | None = "band") -> float:
    """Vibration dose value, eq. (4) of the paper [m/s^1.75].

    Parameters
    ----------
    a : array [m/s^2]
        Acceleration, uniformly sampled.
    dt : float [s]
        Sample step.
    weighting : {"band", "wd", "wk", None}
        Filter applied first (module notes). Default: the paper's 1-32 Hz band limiting.
    """
    return dose(weighted(a, dt, weighting), dt)


def jerk(a: Any, dt: float) -> np.ndarray:
    """Forward-difference jerk (a[k+1] - a[k]) / dt [m/s^3], one sample shorter than a."""
    arr = _check_trace(a, dt)
    return np.diff(arr) / dt


def peak_jerk(a: Any, dt: float) -> float:
    """Largest |jerk| [m/s^3]."""
    return float(np.abs(jerk(a, dt)).max())


def peak_jerk_per_sample(a: Any) -> float:
    """Largest |a[k+1] - a[k]| [m/s^2 per sample]: the paper's jerk convention (at its 1 ms step)."""
    arr = _check_trace(a, 1.0)
    return float(np.abs(np.diff(arr)).max())


def rms_jerk(a: Any, dt: float) -> float:
    """Root-mean-square jerk over the trace [m/s^3]."""
    return float(np.sqrt(np.mean(jerk(a, dt) ** 2)))


def jerk_sq_integral(a: Any, dt: float) -> float:
    """Integral of squared jerk over the trace [m^2/s^5] (rectangle rule on forward differences)."""
    return float(np.sum(jerk(a, dt) ** 2) * dt)


__all__ = ["WEIGHTINGS", "analog_weighting", "analog_gain", "digital_weighting", "digital_gain",
           "min_sample_rate", "weighted", "check_sample_rate", "filter_trusted", "filter_pair_trusted", "dose", "dose_of_sum",
           "rms", "rms_of_sum", "power_sums", "trace_pass", "TracePass", "sign_changes", "vdv", "jerk", "peak_jerk", "peak_jerk_per_sample",
           "rms_jerk", "jerk_sq_integral"]
