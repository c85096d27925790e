"""Closed-loop characteristic polynomials, exact quasi-polynomial roots and string stability.

The model is the paper's (Tamilarasan & Guvenc 2017 [1]) with the CACC structure of Naus et al. [2]
(`platoon.model`, whose `Vehicle` and `Controller` the functions here take):

* vehicle, eq. (1) of [1]:     G(s) = exp(-phi s) / (s^2 (tau s + 1)),  Table 1: tau = 0.5 s, phi = 0.1 s
* PD controller, eq. (2):      K(s) = kP + kD s
* spacing policy, eq. (3):     H(s) = 1 + h s   (constant time headway h)
* feedforward of the predecessor's acceleration:
  ``'none'`` F = 0 (plain ACC), ``'filtered'`` F = 1/(h s + 1) (Ploeg et al. 2011),
  ``'ideal'`` F = (tau s + 1)/(h s + 1) (Naus et al. 2010 [2]).

Vehicle i follows vehicle i - 1 through X_i = Gamma(s) X_{i-1} with

    Gamma(s) = G (K + s^2 F) / (1 + H K G)      (`platoon.model.string_transfer`, the one formula).

Two closed loops are offered for the D-stability design (``loop``):

``'kg'``   1 + K G = 0: the PD loop around the vehicle alone (constant spacing, h = 0).
``'hkg'``  1 + H K G = 0: the follower's actual loop with the headway in the spacing error.

Which loop the paper designed on
--------------------------------
Fig. 13 of [1] says the chosen gains kP = 0.1609, kD = 0.6575 give a complex pair "very close to
the damping ratio constraint boundary", one real pole close to the settling-time boundary
(Re s = -0.5) and one close to the bandwidth boundary (|s| = 20). With the first-order Pade
approximant of the delay, ``loop='kg'`` gives the poles -0.5974 +/- 0.3541j (damping 0.8604,
against the boundary 0.866), -0.6625 and -20.143: exactly that picture, and the far pole is the
Pade pole near -2/phi = -20, which is why the bandwidth bound 20 = 2/phi is active. With
``loop='hkg'`` and the paper's h = 0.6 s the pair is at -0.327 +/- 0.227j (damping 0.82,
Re s > -0.5: outside the settling-time boundary, not "close to the damping boundary"), and the
real poles are at -2.22 and -18.3 (neither near its boundary). So the paper's Fig. 13 fits
1 + K G; ``tests/platoon/design/test_stability.py::test_paper_fig13_fits_kg_loop`` asserts this
evidence.

References
----------
[1] S. Tamilarasan, L. Guvenc, "Impact of Different Desired Velocity Profiles and Controller
    Gains on Convoy Driveability of CACC Operated Platoons", SAE 2017-01-0111.
[2] G. Naus et al., "String-Stable CACC Design and Experimental Validation: A Frequency-Domain
    Approach", IEEE Trans. Veh. Technol. 59(9), 2010.
[3] G. A. Baker, P. Graves-Morris, "Pade Approximants", 2nd ed., Cambridge 1996 (delay Pade
    coefficients).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model import Controller, Vehicle, string_transfer_values

LOOPS = ("kg", "hkg")

#: tolerance on sup|Gamma| - 1 below which a convoy counts as string stable [-]; sup|Gamma| tends
#: to 1 as w -> 0 for every option, so rounding alone puts it a few ulp either side of 1.
STRING_TOL = 1e-10


class DesignError(ValueError):
    """Invalid design or analysis parameter; the message is ``name: must be <range>, got <value>``."""


def check_choice(name: str, value: str, choices: tuple[str, ...]) -> str:
    """`value` if it is one of `choices`, else a `DesignError` naming `name`."""
    if value not in choices:
        raise DesignError(f"{name}: must be one of {', '.join(choices)}, got {value!r}")
    return value


def check_integer(name: str, value, low: int, high: int | None = None) -> int:
    """`value` as an int if it is an integer in [low, high], else a `DesignError` naming `name`."""
    ok = (not isinstance(value, bool) and isinstance(value, (int, np.integer, float)) and math.isfinite(float(value))
          and float(value).is_integer())
    if not ok or value < low or (high is not None and value > high):
        rng = f">= {low}" + (f" and <= {high}" if high is not None else "")
        raise DesignError(f"{name}: must be an integer {rng}, got {value!r}")
    return int(value)


def check_number(name: str, value, unit: str, low: float = 0.0, *, strict: bool = False) -> float:
    """`value` as a float if finite and above `low`, else a `DesignError` naming `name`."""
    try:
        v = math.nan if isinstance(value, (bool, str, bytes)) else float(value)
    except (TypeError, ValueError, OverflowError):
        v = math.nan
    if not math.isfinite(v) or (v <= low if strict else v < low):
        raise DesignError(f"{name}: must be a finite number {'>' if strict else '>='} {low:g} {unit}, got {value!r}")
    return v


# Physical ranges of the design's inputs (`profiles.ranges.Range`): wide enough for any vehicle and
# controller, narrow enough that the polynomial's coefficients (products of gains, lag, delay and
# headway) stay finite and its companion matrix well defined. The command line's flags use the
# same ranges, so a flag and the library parameter get the same message.
from profiles.ranges import Range  # noqa: E402

#: lag tau [s]: 1 ms (below that the s^3 coefficient vanishes) to 100 s.
LAG_RANGE = Range(1e-3, 100.0, "s")
#: delay phi [s]: 0 to 10 s.
DELAY_RANGE = Range(0.0, 10.0, "s")
#: gain kP [1/s^2]: (0, 1e4].
KP_RANGE = Range(0.0, 1e4, "1/s^2", low_open=True)
#: gain kD [1/s]: [0, 1e4].
KD_RANGE = Range(0.0, 1e4, "1/s")
#: time headway h [s]: [0, 100].
HEADWAY_RANGE = Range(0.0, 100.0, "s")
#: settling bound sigma [1/s]: [0, 100] (a time constant of 10 ms).
SIGMA_RANGE = Range(0.0, 100.0, "1/s")
#: damping bound zeta [-]: (0, 1].
ZETA_RANGE = Range(0.0, 1.0, "", low_open=True)
#: bandwidth bound omega_max [rad/s]: (0, 1e4], and > sigma.
OMEGA_MAX_RANGE = Range(0.0, 1e4, "rad/s", low_open=True)
#: Samples per boundary curve: [8, 20000] (each sample is a polynomial solve; 20000 take ~a minute).
MAX_N_POINTS = 20_000


def check_vehicle(vehicle) -> Vehicle:
    """`vehicle` if it is a `Vehicle` whose lag and delay are in range, else a `DesignError`."""
    if not isinstance(vehicle, Vehicle):
        raise DesignError(f"vehicle: must be a platoon.model.Vehicle, got {type(vehicle).__name__}")
    LAG_RANGE.check(vehicle.lag, "lag", DesignError)
    DELAY_RANGE.check(vehicle.delay, "delay", DesignError)
    return vehicle


def check_controller(controller) -> Controller:
    """`controller` if it is a `Controller` whose kp, kd and headway are in range, else a `DesignError`."""
    if not isinstance(controller, Controller):
        raise DesignError(f"controller: must be a platoon.model.Controller, got {type(controller).__name__}")
    KP_RANGE.check(controller.kp, "kp", DesignError)
    KD_RANGE.check(controller.kd, "kd", DesignError)
    HEADWAY_RANGE.check(controller.headway, "headway", DesignError)
    return controller


def pade_coefficients(delay: float, pade_order: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Diagonal Pade approximant of exp(-delay s), numerator and denominator.

    exp(-phi s) ~ P(s)/Q(s) with Q(s) = sum_k c_k (phi s)^k, P(s) = Q(-s) and
    c_k = (2N - k)! N! / ((2N)! k! (N - k)!) ([3], ch. 1).

    Parameters
    ----------
    delay : float
        Dead time phi [s], >= 0.
    pade_order : int
        Approximant order N >= 1 [-].

    Returns
    -------
    num, den : ndarray
        Polynomial coefficients, highest power first (``numpy.polyval`` order), both of length
        N + 1; for ``delay == 0`` they reduce to the constant 1 (leading zeros are kept).
    """
    delay = check_number("delay", delay, "s")
    n = check_integer("pade_order", pade_order, 1)
    c = [math.factorial(2 * n - k) * math.factorial(n)
         / (math.factorial(2 * n) * math.factorial(k) * math.factorial(n - k)) for k in range(n + 1)]
    den = np.array([c[k] * delay ** k for k in range(n + 1)])[::-1]
    num = np.array([c[k] * (-delay) ** k for k in range(n + 1)])[::-1]
    return num, den


@dataclass(frozen=True)
class CharacteristicPolynomial:
    """p(s; kP, kD) = base(s) + kP kp_coeff(s) + kD kd_coeff(s), affine in the PD gains.

    Coefficient arrays are highest power first and of equal length (degree + 1); the
    parameter-space method of `platoon.design.region` relies on this affine structure.

    Attributes
    ----------
    base, kp_coeff, kd_coeff : ndarray
        Coefficients of the gain-free part, of kP and of kD.
    vehicle : Vehicle
        Lag tau [s] and delay phi [s] used to build it.
    headway : float
        h [s] (enters ``loop='hkg'`` only; 0 for ``'kg'``).
    loop : str
        ``'kg'`` (1 + K G = 0) or ``'hkg'`` (1 + H K G = 0).
    pade_order : int
        Order N of the delay approximant.
    """

    base: np.ndarray
    kp_coeff: np.ndarray
    kd_coeff: np.ndarray
    vehicle: Vehicle
    headway: float
    loop: str
    pade_order: int

    @property
    def degree(self) -> int:
        """Nominal degree of p in s [-] (the leading coefficient may still vanish for some gains)."""
        return len(self.base) - 1

    def coefficients(self, kp, kd) -> np.ndarray:
        """Coefficients of p for gains kP [1/s^2], kD [1/s]; broadcast: shape (..., degree + 1)."""
        kp = np.asarray(kp, dtype=float)[..., None]
        kd = np.asarray(kd, dtype=float)[..., None]
        return self.base + kp * self.kp_coeff + kd * self.kd_coeff

    def roots(self, kp: float, kd: float) -> np.ndarray:
        """Closed-loop poles [1/s] for one gain pair, sorted by decreasing real part."""
        r = np.roots(self.coefficients(kp, kd))
        return r[np.lexsort((-r.imag, -r.real))]

    def roots_batch(self, kp, kd) -> np.ndarray:
        """Poles [1/s] for many gain pairs at once (companion-matrix eigenvalues), shape (M, degree).

        Gain pairs whose leading coefficient vanishes get NaN rows (a root at infinity).
        """
        c = np.atleast_2d(self.coefficients(kp, kd))
        c = c.reshape(-1, c.shape[-1])
        lead = c[:, 0]
        n = c.shape[1] - 1
        out = np.full((c.shape[0], n), np.nan + 0j)
        ok = np.abs(lead) > 1e-14 * np.abs(c).max(axis=1)
        if n == 0 or not ok.any():
            return out
        cm = c[ok] / lead[ok, None]
        comp = np.zeros((cm.shape[0], n, n))
        comp[:, 0, :] = -cm[:, 1:]
        if n > 1:
            comp[:, np.arange(1, n), np.arange(n - 1)] = 1.0
        out[ok] = np.linalg.eigvals(comp)
        return out


def _polynomial_parts(lag: float, delay: float, hc_h: float, pade_order: int) -> tuple[np.ndarray, ...]:
    """(M, base, kp_coeff, kd_coeff): the coefficient columns of p and the three arrays."""
    num, den = pade_coefficients(delay, pade_order)
    base = np.polymul([lag, 1.0, 0.0, 0.0], den)
    hc = np.array([hc_h, 1.0])
    kp_c = np.polymul(hc, num)
    kd_c = np.polymul(np.polymul(hc, [1.0, 0.0]), num)
    n = max(len(base), len(kp_c), len(kd_c))
    pad = lambda c: np.concatenate([np.zeros(n - len(c)), c])  # noqa: E731
    base, kp_c, kd_c = pad(base), pad(kp_c), pad(kd_c)
    # Trim leading powers that vanish for every gain pair (phi = 0 or tau = 0), so the degree is real.
    while len(base) > 1 and base[0] == 0.0 and kp_c[0] == 0.0 and kd_c[0] == 0.0:
        base, kp_c, kd_c = base[1:], kp_c[1:], kd_c[1:]
    return np.column_stack([base, kp_c, kd_c]), base, kp_c, kd_c


def characteristic_polynomial(vehicle: Vehicle = Vehicle(), *, loop: str = "kg", headway: float = 0.0,
                              pade_order: int = 1) -> CharacteristicPolynomial:
    """Characteristic polynomial of 1 + K G (``'kg'``) or 1 + H K G (``'hkg'``) with a Pade delay.

    With exp(-phi s) ~ P/Q (`pade_coefficients`), clearing denominators gives

        p(s) = s^2 (tau s + 1) Q(s) + Hc(s) (kP + kD s) P(s),   Hc = 1 ('kg') or 1 + h s ('hkg').

    For N = 1, ``'kg'``: p = (tau phi/2) s^4 + (tau + phi/2) s^3 + (1 - kD phi/2) s^2
    + (kD - kP phi/2) s + kP, degree 4 (two real poles and a complex pair for the paper's gains).
    The headway does not raise the degree (Hc K P has degree N + 2 < N + 3) but adds
    -h kD phi/2 to the s^3 and h kD - h kP phi/2 to the s^2 coefficient, so it moves the sum of
    the poles and with it the far Pade pole.

    Parameters
    ----------
    vehicle : Vehicle
        Low-level lag tau [s] and lumped delay phi [s] (eq. 1); default Table 1.
    loop : str
        ``'kg'`` or ``'hkg'``.
    headway : float
        Time headway h [s], >= 0 (eq. 3); used by ``'hkg'`` only.
    pade_order : int
        Order N >= 1 of the Pade approximant of exp(-phi s).
    """
    check_choice("loop", loop, LOOPS)
    check_vehicle(vehicle)
    headway = HEADWAY_RANGE.check(headway, "headway", DesignError)
    pade_order = check_integer("pade_order", pade_order, 1, 12)
    hc_h = headway if loop == "hkg" else 0.0
    _, base, kp_c, kd_c = _polynomial_parts(vehicle.lag, vehicle.delay, hc_h, pade_order)
    return CharacteristicPolynomial(base, kp_c, kd_c, vehicle, hc_h, loop, int(pade_order))


# --------------------------------------------------------------------------------------------------
# exact quasi-polynomial
# --------------------------------------------------------------------------------------------------

def _quasi(s, kp, kd, lag, delay, hc_h):
    """f(s) = s^2 (tau s + 1) exp(phi s) + Hc(s) K(s) and f'(s): same zeros as 1 + Hc K G."""
    with np.errstate(all="ignore"):  # Newton iterates may wander far right; they are discarded
        e = np.exp(delay * s)
        a = s * s * (lag * s + 1.0)
        da = 3.0 * lag * s * s + 2.0 * s
        k = kp + kd * s
        hc = 1.0 + hc_h * s
        f = a * e + hc * k
        df = (da + delay * a) * e + hc_h * k + hc * kd
    return f, df


def _winding(kp, kd, lag, delay, hc_h, re_min, re_max, im_max) -> int:
    """Zeros of f inside the rectangle by the argument principle (dense, self-checking sampling)."""
    n = 4000
    for _ in range(6):
        t = np.linspace(0.0, 1.0, n, endpoint=False)
        w, h = re_max - re_min, 2.0 * im_max
        edges = [re_min + w * t - 1j * im_max, re_max + 1j * (-im_max + h * t),
                 re_max - w * t + 1j * im_max, re_min + 1j * (im_max - h * t)]
        s = np.concatenate(edges + [np.array([re_min - 1j * im_max])])
        f, _ = _quasi(s, kp, kd, lag, delay, hc_h)
        dphi = np.diff(np.unwrap(np.angle(f)))
        if np.all(np.abs(dphi) < 0.5) and np.all(np.abs(f) > 0):
            return int(round(dphi.sum() / (2.0 * np.pi)))
        n *= 2
    raise DesignError("argument-principle count did not resolve; a root lies on the search rectangle")


def _unstable_root_bound(kp, kd, lag, hc_h) -> float:
    """|s| bound [1/s] for roots with Re s >= 0 of s^2 (tau s + 1) + Hc K e^(-phi s) = 0.

    There |e^(-phi s)| <= 1, so |s|^2 |tau s + 1| <= |Hc K| <= 3 C |s|^2 for |s| >= 1 with C the
    largest |coefficient| of Hc K; and |tau s + 1| >= tau |s| - 1 gives |s| <= (1 + 3 C) / tau.
    Without lag (tau = 0) the left side is |s|^2 and the bound is 3 C (kept >= 1).
    """
    c = float(np.abs(np.polymul([hc_h, 1.0], [kd, kp])).max())
    return 1.0 + ((1.0 + 3.0 * c) / lag if lag > 0 else max(1.0, 3.0 * c))


def _winding_circle(kp, kd, lag, delay, hc_h, centre, radius) -> int:
    """Zeros of f inside the circle |s - centre| = radius (argument principle)."""
    n = 256
    for _ in range(6):
        s = centre + radius * np.exp(2j * np.pi * np.arange(n + 1) / n)
        f, _ = _quasi(s, kp, kd, lag, delay, hc_h)
        dphi = np.diff(np.unwrap(np.angle(f)))
        if np.all(np.abs(dphi) < 0.5) and np.all(np.abs(f) > 0):
            return int(round(dphi.sum() / (2.0 * np.pi)))
        n *= 4
    return 1


def exact_roots(vehicle: Vehicle, controller: Controller, *, loop: str = "kg", re_min: float = -30.0,
                im_max: float = 150.0) -> np.ndarray:
    """All roots of the exact quasi-polynomial 1 + Hc K G = 0 in a rectangle, verified.

    The closed loop with the true delay has infinitely many poles (a retarded quasi-polynomial:
    the chains run off to Re s -> -inf); this finds those with re_min <= Re s and
    |Im s| <= im_max. Newton's method on f(s) = s^2 (tau s + 1) e^(phi s) + Hc K, started from the
    roots of Pade approximants of orders 1-8 and from a seed grid, gives the candidates; the
    argument principle on the rectangle must count the same number, else the seed grid is
    refined (and a `DesignError` raised if it never agrees).

    Parameters
    ----------
    vehicle : Vehicle
        tau [s], phi [s].
    controller : Controller
        kP [1/s^2], kD [1/s] and, for ``loop='hkg'``, the headway h [s] (feedforward unused:
        it does not enter the loop).
    loop : str
        ``'kg'`` (1 + K G) or ``'hkg'`` (1 + H K G).
    re_min, im_max : float
        Rectangle Re s >= re_min [1/s], |Im s| <= im_max [rad/s].

    Returns
    -------
    ndarray
        Complex roots [1/s] sorted by decreasing real part.
    """
    check_choice("loop", loop, LOOPS)
    check_vehicle(vehicle)
    check_controller(controller)
    re_min = check_number("re_min", re_min, "1/s", -1e4)
    im_max = check_number("im_max", im_max, "rad/s", 0.0, strict=True)
    hc_h = controller.headway if loop == "hkg" else 0.0
    return _exact_roots(controller.kp, controller.kd, vehicle.lag, vehicle.delay, hc_h, re_min, im_max)


def _exact_roots(kp: float, kd: float, lag: float, delay: float, hc_h: float, re_min: float,
                 im_max: float) -> np.ndarray:
    """`exact_roots` on plain numbers (any gains, including kP = kD = 0)."""
    kp, kd, lag, delay, hc_h = float(kp), float(kd), float(lag), float(delay), float(hc_h)
    re_max = _unstable_root_bound(kp, kd, lag, hc_h)
    seeds = []
    for n in range(1, 9):
        seeds.append(np.roots(_polynomial_parts(lag, delay, hc_h, n)[0] @ np.array([1.0, kp, kd])))
    seeds = np.concatenate(seeds)
    grid_n = 12
    for _ in range(4):
        xs = np.linspace(re_min, re_max, grid_n)
        ys = np.linspace(0.0, im_max, 2 * grid_n)
        z0 = np.concatenate([seeds, (xs[:, None] + 1j * ys[None, :]).ravel()])
        z = z0.copy()
        for _it in range(60):
            f, df = _quasi(z, kp, kd, lag, delay, hc_h)
            with np.errstate(all="ignore"):
                step = np.where(df != 0, f / df, 0.0)
            z = z - step
            z = np.where(np.isfinite(z), z, np.nan)
        f, df = _quasi(z, kp, kd, lag, delay, hc_h)
        with np.errstate(all="ignore"):
            scale = (np.abs(z * z * (lag * z + 1.0) * np.exp(delay * z))
                     + np.abs((1 + hc_h * z) * (kp + kd * z)) + 1.0)
        good = np.isfinite(z) & (np.abs(f) < 1e-9 * scale)
        good &= (z.real >= re_min) & (z.real <= re_max) & (np.abs(z.imag) <= im_max)
        cand = z[good]
        cand = np.concatenate([cand, cand.conj()])
        roots: list[complex] = []
        for c in cand[np.argsort(-cand.real)]:
            if not any(abs(c - r) < 1e-7 * (1.0 + abs(r)) for r in roots):
                roots.append(complex(c.real, 0.0) if abs(c.imag) < 1e-9 * (1 + abs(c)) else c)
        # Multiplicity of each distinct root from the argument principle on a small circle
        # around it (a double root, e.g. s = 0 for kP = kD = 0, counts twice).
        mult = []
        for i, c in enumerate(roots):
            others = [abs(c - o) for j, o in enumerate(roots) if j != i]
            rad = min(1e-4 * (1.0 + abs(c)), 0.3 * min(others)) if others else 1e-4 * (1.0 + abs(c))
            mult.append(max(1, _winding_circle(kp, kd, lag, delay, hc_h, c, rad)))
        r = np.repeat(np.array(roots, dtype=complex), mult)
        count = _winding(kp, kd, lag, delay, hc_h, re_min, re_max, im_max)
        if len(r) == count:
            return r[np.lexsort((-r.imag, -r.real))]
        grid_n *= 2
    raise DesignError(f"found {len(r)} roots but the argument principle counts {count}")


# --------------------------------------------------------------------------------------------------
# string stability
# --------------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class StringStability:
    """sup_w |Gamma(j w)| of one follower and whether the convoy is string stable.

    Attributes
    ----------
    peak_gain : float
        sup over w > 0 of |Gamma(j w)| [-] (>= 1: |Gamma| -> 1 as w -> 0).
    peak_freq : float
        Where it is reached [rad/s]; 0.0 when the supremum is the w -> 0 limit.
    internally_stable : bool
        The follower loop 1 + H K G = 0 (exact delay) has all its poles in Re s < 0.
    string_stable : bool
        internally_stable and peak_gain <= 1 + STRING_TOL.
    """

    peak_gain: float
    peak_freq: float
    internally_stable: bool
    string_stable: bool


_OMEGA = np.logspace(-4, 3, 2801)


def _gain(w, kp, kd, headway, feedforward, lag, delay):
    return np.abs(string_transfer_values(1j * np.asarray(w, float), lag, delay, kp, kd, headway, feedforward))


def _peak(kp, kd, headway, feedforward, lag, delay) -> tuple[float, float]:
    from scipy.optimize import minimize_scalar

    g = _gain(_OMEGA, kp, kd, headway, feedforward, lag, delay)
    i = int(np.argmax(g))
    if g[i] <= 1.0:
        return 1.0, 0.0
    lo, hi = np.log(_OMEGA[max(i - 1, 0)]), np.log(_OMEGA[min(i + 1, len(_OMEGA) - 1)])
    res = minimize_scalar(lambda lw: -float(_gain(np.exp(lw), kp, kd, headway, feedforward, lag, delay)),
                          bounds=(lo, hi), method="bounded", options={"xatol": 1e-10})
    if -res.fun >= g[i]:
        return float(-res.fun), float(np.exp(res.x))
    return float(g[i]), float(_OMEGA[i])


#: Left edges [1/s] of the rectangle in which `_follower_stable` counts the follower loop's poles,
#: tried in turn. The verdict needs only the poles with Re s >= 0, so the edge is arbitrary, but a
#: stable pole can sit on any one edge by coincidence (kP 0.5 1/s^2, kD 0.8 1/s, h 1.5 s: s = -5.0013),
#: where the argument principle cannot count; another edge then decides.
_STABILITY_LEFT_EDGES = (-5.0, -3.7, -6.3)


def _follower_stable(kp, kd, headway, lag, delay) -> bool:
    bound = _unstable_root_bound(kp, kd, lag, headway)  # a rectangle that tall holds every unstable root
    for re_min in _STABILITY_LEFT_EDGES:
        try:
            r = _exact_roots(kp, kd, lag, delay, headway, re_min, max(60.0, bound))
            break
        except DesignError as exc:
            why = exc
    else:
        raise DesignError(f"kp = {kp:g} 1/s^2, kd = {kd:g} 1/s, headway = {headway:g} s, lag = {lag:g} s, "
                          f"delay = {delay:g} s: the follower loop's poles could not be resolved ({why}); "
                          "these values are at the edge of the design's ranges")
    return bool(len(r) == 0 or r.real.max() < 0.0)


def _string_stability(kp, kd, headway, feedforward, lag, delay) -> StringStability:
    peak, w = _peak(kp, kd, headway, feedforward, lag, delay)
    stable = _follower_stable(kp, kd, headway, lag, delay)
    return StringStability(peak, w, stable, bool(stable and peak <= 1.0 + STRING_TOL))


def follower_stable(vehicle: Vehicle, controller: Controller) -> bool:
    """True when every pole of the follower loop 1 + H K G = 0 (exact delay) has Re s < 0."""
    check_vehicle(vehicle)
    check_controller(controller)
    return _follower_stable(controller.kp, controller.kd, controller.headway, vehicle.lag, vehicle.delay)


def string_stability(vehicle: Vehicle, controller: Controller) -> StringStability:
    """Peak of |Gamma(j w)| (exact delay) and the string-stability verdict.

    The supremum is taken on a log grid 1e-4..1e3 rad/s (2801 points) refined by a bounded
    scalar search around the best grid point; string stability is sup|Gamma| <= 1 (Naus et al.
    2010, sec. III) together with internal stability of the follower loop.

    Parameters
    ----------
    vehicle : Vehicle
        tau [s], phi [s].
    controller : Controller
        kP [1/s^2], kD [1/s], headway h [s] and feedforward.
    """
    check_vehicle(vehicle)
    check_controller(controller)
    return _string_stability(controller.kp, controller.kd, controller.headway, controller.feedforward,
                             vehicle.lag, vehicle.delay)


def min_string_stable_headway(vehicle: Vehicle, controller: Controller, *, h_max: float = 20.0,
                              tol: float = 1e-4) -> float:
    """Smallest headway h [s] for which the convoy is string stable (``math.inf`` if none <= h_max).

    The controller's gains and feedforward are kept and its headway varied. Bisection on h between
    the largest headway found string unstable and the smallest found stable (starting at 0 and
    doubling from 0.05 s). Assumption: the string-stable headways form one interval
    [h_min, h_upper] and the doubling lands in it. Above h_min a longer headway adds phase lead
    (1 + h s) and, for 'filtered' and 'ideal', low-pass filters the feedforward, so sup|Gamma|
    falls with h (Ploeg et al. 2011, Naus et al. 2010). The interval is bounded above because
    H K G has the high-frequency gain h kD / (tau s) and, with the delay, the follower loop itself
    goes unstable for large h kD (the original gains kP = 4, kD = 2 at h ~ 3.7 s).
    ``tests/platoon/design/test_stability.py`` checks the single-interval shape on a headway scan
    for the paper's gains; it is not proven for every gain pair.

    Parameters
    ----------
    vehicle : Vehicle
        tau [s], phi [s].
    controller : Controller
        kP [1/s^2], kD [1/s] and feedforward (its headway is not used).
    h_max : float
        Largest headway searched [s], > 0.
    tol : float
        Bisection tolerance on h [s], > 0.
    """
    check_vehicle(vehicle)
    check_controller(controller)
    h_max = Range(0.0, 100.0, "s", low_open=True).check(h_max, "h_max", DesignError)
    tol = Range(1e-9, 1.0, "s").check(tol, "tol", DesignError)
    kp, kd, ff, lag, delay = controller.kp, controller.kd, controller.feedforward, vehicle.lag, vehicle.delay
    ok = lambda h: _string_stability(kp, kd, h, ff, lag, delay).string_stable  # noqa: E731
    if ok(0.0):
        return 0.0
    lo, hi = 0.0, 0.05
    while not ok(hi):
        lo, hi = hi, 2.0 * hi
        if hi > h_max:
            return math.inf
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if ok(mid):
            hi = mid
        else:
            lo = mid
    return float(hi)


__all__ = ["LOOPS", "STRING_TOL", "DesignError", "pade_coefficients", "CharacteristicPolynomial",
           "characteristic_polynomial", "exact_roots", "StringStability", "follower_stable", "string_stability",
           "min_string_stable_headway"]
