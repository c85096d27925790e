"""D-stability design of the PD gains (kP, kD): the paper's gains against the D-region, recommended
or least-violating gains, the smallest feasible bandwidth, and string stability over the gain plane.

The region itself (the parameter-space approach, boundary curves, recommended gains) is
`platoon.dregion`; the figures are `platoon.design_plots`. Their names are re-exported here.

Findings for the paper's design (asserted in ``tests/test_design.py``)
-------------------------------------------------------------------
* ``loop='kg'`` (the loop the paper's Fig. 13 fits, see ``platoon.stability``), first-order Pade,
  sigma = 0.5, zeta = 0.866, omega_max = 20: the D-stable set is **empty**. The Pade denominator
  vanishes at s = -2/phi = -20 = -omega_max, so p(-20) = 2 (kP - 20 kD): the fast real pole lies
  inside |s| <= 20 only when kD <= kP/20, which no gain pair meeting the damping bound satisfies.
  The set opens at omega_max = 20.126 rad/s (at 20.5: kP in [0.110, 0.159], kD in [0.577, 0.665]).
* The paper's gains kP = 0.1609, kD = 0.6575: poles -0.5974 +/- 0.3541j, -0.6625, -20.143 --
  just outside the damping boundary (damping 0.8602 < 0.866, 30.66 deg against 30; 0.0016 from
  the damping curve in the (kP, kD) plane) and just outside the bandwidth boundary (|s| = 20.143),
  inside the settling boundary by 0.097 1/s.
* Higher Pade orders add approximant poles that no gain moves far: order 2 a pair at
  -30 +/- 17j (|s| = 34.7 > 20), order 3 a pair of damping 0.72 (< 0.866): the set is empty for
  any gains. With the exact delay the chain roots (|s| > 90 here) lie outside every finite disk,
  so the bandwidth bound is meaningful only for the first-order model, as the paper used it.
* ``loop='hkg'`` with h = 0.6 s: kP in [0.266, 8.52], kD in [1.02, 3.97]; neither of the
  paper's gain sets is inside; the recommended pair is kP = 2.638, kD = 3.105.

Reference: [3] S. Tamilarasan, L. Guvenc, SAE 2017-01-0111, section "D-Stability design for
controller gains" ([1], [2]: the parameter-space method, in `platoon.dregion`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from platoon.design_plots import plot_pole_map, plot_region, plot_string_gain
from platoon.dregion import (CURVE_LABELS, PAPER_OMEGA_MAX, PAPER_SIGMA, PAPER_ZETA, BoundaryCurve, DesignError,
                             DRegion, DSpec, complex_boundary, d_stable_region, pole_margins, real_boundary,
                             recommended_gains)
from platoon.stability import (PAPER_DELAY, PAPER_LAG, CharacteristicPolynomial, StabilityError,
                               characteristic_polynomial, string_transfer)


# --------------------------------------------------------------------------------------------------
# string stability over the (kP, kD) plane
# --------------------------------------------------------------------------------------------------

def string_peak_grid(kp, kd, headway: float, feedforward: str = "ideal", lag: float = PAPER_LAG,
                     delay: float = PAPER_DELAY, *, pade_order: int = 6) -> np.ndarray:
    """sup_w |Gamma(j w)| [-] on a grid of gains; +inf where the follower loop is unstable.

    The supremum is over the log grid 1e-3..1e2 rad/s (600 points, exact delay); the internal
    stability of 1 + H K G uses the Pade approximant of ``pade_order`` (its dominant roots agree
    with the exact quasi-polynomial to ~1e-6 for the paper's model, see the tests). Meant for
    drawing the string-stable set; ``platoon.stability.string_stability`` is the precise one.
    """
    kp, kd = np.broadcast_arrays(np.asarray(kp, float), np.asarray(kd, float))
    w = np.logspace(-3, 2, 600)
    flat_p, flat_d = kp.ravel(), kd.ravel()
    peak = np.empty(flat_p.shape)
    for i0 in range(0, len(flat_p), 256):
        sl = slice(i0, i0 + 256)
        g = np.abs(string_transfer(w[None, :], flat_p[sl, None], flat_d[sl, None], headway, feedforward, lag, delay))
        peak[sl] = np.maximum(g.max(axis=1), 1.0)
    poly = characteristic_polynomial(lag, delay, loop="hkg", headway=headway, pade_order=pade_order)
    r = poly.roots_batch(flat_p, flat_d)
    unstable = ~(np.nan_to_num(r.real, nan=1.0).max(axis=1) < 0)
    peak[unstable] = np.inf
    return peak.reshape(kp.shape)


# --------------------------------------------------------------------------------------------------
# bandwidth feasibility, fallback gains, and the orchestrator
# --------------------------------------------------------------------------------------------------

def _normalized_margin(poly, spec, kp, kd) -> float:
    """min over the three bounds of the pole margin divided by the bound's own scale [-]."""
    m = pole_margins(poly.roots(kp, kd), spec)
    th = max(math.degrees(spec.theta), 1.0)
    return min(m["settling_margin_1ps"] / max(spec.sigma, 1e-3), m["angle_margin_deg"] / th,
               m["bandwidth_margin_radps"] / spec.omega_max)


def least_violating_gains(poly: CharacteristicPolynomial, spec: DSpec, start: tuple[float, float]) -> tuple[float, float, float]:
    """Gains maximising the smallest normalised pole margin (negative: no gains meet every bound).

    The margins are settling / sigma, damping angle / theta and bandwidth / omega_max
    (``pole_margins``); Nelder-Mead from ``start``. Used when the D-stable set is empty.

    Returns
    -------
    kp, kd, margin : float
        kP [1/s^2], kD [1/s], the attained smallest normalised margin [-].
    """
    from scipy.optimize import minimize

    x0 = np.array(start, float)
    scale = np.maximum(np.abs(x0), 1e-3)
    # Non-negative gains only: |z| keeps the search in the quadrant without a penalty.
    f = lambda z: -_normalized_margin(poly, spec, *(np.abs(z) * scale))  # noqa: E731
    res = minimize(f, np.ones(2), method="Nelder-Mead", options={"xatol": 1e-9, "fatol": 1e-12, "maxiter": 4000})
    kp, kd = np.abs(res.x) * scale
    return float(kp), float(kd), float(-res.fun)


def min_feasible_bandwidth(poly: CharacteristicPolynomial, spec: DSpec, *, n_points: int = 400) -> tuple[float, float, float]:
    """Smallest bandwidth bound omega_max [rad/s] for which the D-stable set is not empty.

    The set for (sigma, zeta) alone (omega_max very large) is found by the parameter-space
    method; inside it max |s| over the poles is minimised (a grid over the set, then Nelder-Mead
    kept inside). Returns (omega_min [rad/s], kP [1/s^2], kD [1/s]) of the minimiser, or
    (inf, nan, nan) when even the unbounded-bandwidth set is empty.
    """
    from scipy.optimize import minimize

    wide = DSpec(spec.sigma, spec.zeta, max(1e3, 50.0 * spec.omega_max))
    reg = d_stable_region(poly, wide, n_points=n_points)
    if reg.empty:
        return math.inf, math.nan, math.nan
    e = reg.extent
    g = np.linspace(0.0, 1.0, 50)
    kp, kd = np.meshgrid(e[0] + g * (e[1] - e[0]), e[2] + g * (e[3] - e[2]), indexing="ij")
    ins = reg.contains(kp.ravel(), kd.ravel())
    if not ins.any():
        kp0, kd0, _ = recommended_gains(reg)
    else:
        cand = np.column_stack([kp.ravel()[ins], kd.ravel()[ins]])
        mod = np.abs(poly.roots_batch(cand[:, 0], cand[:, 1])).max(axis=1)
        kp0, kd0 = cand[int(np.argmin(mod))]
    sx, sy = e[1] - e[0], e[3] - e[2]

    def obj(z):
        p = (kp0 + z[0] * sx, kd0 + z[1] * sy)
        if not wide.contains(poly.roots(*p)):
            return math.inf
        return float(np.abs(poly.roots(*p)).max())

    res = minimize(obj, np.zeros(2), method="Nelder-Mead", options={"xatol": 1e-10, "fatol": 1e-12, "maxiter": 4000})
    z = res.x if np.isfinite(res.fun) else np.zeros(2)
    return float(obj(z)), float(kp0 + z[0] * sx), float(kd0 + z[1] * sy)


def _pairs(poles) -> list[list[float]]:
    return [[float(p.real), float(p.imag)] for p in np.asarray(poles)]


@dataclass(frozen=True)
class GainReport:
    """One gain pair analysed: poles, D-membership and margins.

    Attributes
    ----------
    kp, kd : float
        kP [1/s^2], kD [1/s].
    poles : ndarray
        Closed-loop poles [1/s] of the design polynomial (Pade), decreasing real part.
    exact_poles : ndarray
        Poles [1/s] of the exact quasi-polynomial with Re s >= -(omega_max + 10) (dominant ones).
    inside : bool
        All ``poles`` lie in D.
    margins : dict
        s-plane margins (``pole_margins``).
    distances : dict
        Distance in the (kP, kD) plane to each boundary curve (``DRegion.distance_to_boundaries``).
    """

    kp: float
    kd: float
    poles: np.ndarray
    exact_poles: np.ndarray
    inside: bool
    margins: dict
    distances: dict

    def to_dict(self) -> dict:
        return {"kp": self.kp, "kd": self.kd, "poles": _pairs(self.poles), "inside": self.inside,
                "exact_delay_poles": _pairs(self.exact_poles), "margins": self.margins,
                "distance_to_boundaries": self.distances}


def analyse_gains(region: DRegion, kp: float, kd: float) -> GainReport:
    """Poles (Pade and exact delay), D-membership and margins of one gain pair."""
    from platoon.stability import exact_roots

    poly = region.polynomial
    poles = poly.roots(kp, kd)
    try:
        exact = exact_roots(kp, kd, poly.lag, poly.delay, loop=poly.loop, headway=poly.headway,
                            re_min=-(region.spec.omega_max + 10.0), im_max=max(60.0, 3 * region.spec.omega_max))
    except StabilityError:
        exact = np.array([], dtype=complex)
    return GainReport(float(kp), float(kd), poles, exact, bool(region.spec.contains(poles)),
                      pole_margins(poles, region.spec), region.distance_to_boundaries(kp, kd))


@dataclass(frozen=True)
class DesignResult:
    """Everything ``platoon design`` reports (see ``run_design``)."""

    region: DRegion
    paper: GainReport
    gains: GainReport
    recommended: GainReport | None
    recommended_criterion: str
    recommended_score: float
    min_bandwidth: tuple
    string: object
    min_headway_s: float
    headway: float
    feedforward: str

    def to_dict(self) -> dict:
        reg, sp, poly = self.region, self.region.spec, self.region.polynomial
        e = reg.extent
        d = {
            "spec": {"sigma_1ps": sp.sigma, "zeta": sp.zeta, "theta_deg": math.degrees(sp.theta),
                     "omega_max_radps": sp.omega_max},
            "model": {"lag_s": poly.lag, "delay_s": poly.delay, "pade_order": poly.pade_order, "loop": poly.loop,
                      "headway_s": self.headway, "feedforward": self.feedforward,
                      "polynomial_degree": poly.degree,
                      "coefficients": {"base": poly.base.tolist(), "kp": poly.kp_coeff.tolist(),
                                       "kd": poly.kd_coeff.tolist()}},
            "region": {"empty": reg.empty, "area_1ps3": reg.area,
                       "kp_range_1ps2": None if reg.empty else [e[0], e[1]],
                       "kd_range_1ps": None if reg.empty else [e[2], e[3]],
                       "window": {"kp_1ps2": [reg.box[0], reg.box[1]], "kd_1ps": [reg.box[2], reg.box[3]]},
                       "boundaries": [{"name": c.name, "kind": c.kind, "label": c.label,
                                       "n_points": int(sum(len(p) for p in c.pieces))} for c in reg.curves],
                       "active_boundaries": [o for o in reg.boundary_owners if o != "box"],
                       "n_loops": len(reg.loops), "n_test_points": reg.n_cells_tested, "closed": reg.closed,
                       "clipped_by_window": reg.clipped,
                       "min_feasible_omega_max_radps": self.min_bandwidth[0]},
            "paper_gains": self.paper.to_dict(),
            "gains": self.gains.to_dict(),
            "recommended": None if self.recommended is None else {**self.recommended.to_dict(),
                                                                    "criterion": self.recommended_criterion,
                                                                    "score": self.recommended_score},
            "string_stability": {"kp": self.gains.kp, "kd": self.gains.kd, "headway_s": self.headway,
                                 "feedforward": self.feedforward, "peak_gain": self.string.peak_gain,
                                 "peak_freq_rad_s": self.string.peak_freq_rad_s,
                                 "internally_stable": self.string.internally_stable,
                                 "string_stable": self.string.string_stable,
                                 "min_headway_s": None if math.isinf(self.min_headway_s) else self.min_headway_s},
        }
        return d


CRITERION_INSCRIBED = ("centre of the largest circle inscribed in the D-stable set, axes scaled by the "
                       "set's extent (score: radius as a fraction of the extent)")
CRITERION_FALLBACK = ("D-stable set empty: gains maximising the smallest normalised pole margin "
                      "(settling/sigma, damping angle/theta, bandwidth/omega_max; score < 0 = still outside)")


def run_design(spec: DSpec = DSpec(), *, lag: float = PAPER_LAG, delay: float = PAPER_DELAY, loop: str = "kg",
               headway: float = 0.6, pade_order: int = 1, feedforward: str | None = None,
               kp: float | None = None, kd: float | None = None, n_points: int = 400) -> DesignResult:
    """The whole ``platoon design`` analysis for one model and D-region.

    Parameters
    ----------
    spec : DSpec
        sigma [1/s], zeta [-], omega_max [rad/s].
    lag, delay : float
        tau [s], phi [s].
    loop : str
        Design loop ``'kg'`` (1 + K G, fits the paper's Fig. 13) or ``'hkg'`` (1 + H K G).
    headway : float
        h [s]: in the ``'hkg'`` polynomial and in the string-stability analysis.
    pade_order : int
        Order of the delay's Pade approximant in the design polynomial.
    feedforward : str, optional
        ``'none'``, ``'filtered'`` or ``'ideal'`` (string stability); default the simulator's
        ``platoon.model.DEFAULT_FEEDFORWARD``.
    kp, kd : float, optional
        Gains to analyse [1/s^2], [1/s]; default the paper's new gains.
    n_points : int
        Samples per complex-root boundary curve.
    """
    from platoon.stability import NEW_GAINS, min_string_stable_headway, string_stability

    for name, v, unit in (("kp", kp, "[1/s^2]"), ("kd", kd, "[1/s]")):
        if v is not None and not (math.isfinite(v) and v >= 0):
            raise DesignError(f"{name} must be >= 0 {unit}, got {v!r}")
    if feedforward is None:
        from platoon.model import DEFAULT_FEEDFORWARD as feedforward
    kp = NEW_GAINS[0] if kp is None else float(kp)
    kd = NEW_GAINS[1] if kd is None else float(kd)
    poly = characteristic_polynomial(lag, delay, loop=loop, headway=headway, pade_order=pade_order)
    region = d_stable_region(poly, spec, n_points=n_points)
    wmin = (math.nan, math.nan, math.nan)
    if not region.empty:
        rkp, rkd, score = recommended_gains(region)
        crit = CRITERION_INSCRIBED
    else:
        wmin = min_feasible_bandwidth(poly, spec, n_points=n_points)
        starts = [(kp, kd), NEW_GAINS] + ([wmin[1:]] if math.isfinite(wmin[0]) else [])
        rkp, rkd, score = max((least_violating_gains(poly, spec, s) for s in starts), key=lambda t: t[2])
        crit = CRITERION_FALLBACK
        # Nothing to zoom on: show (and measure distances in) a window around the gains of interest.
        pts = np.array([NEW_GAINS, (kp, kd), (rkp, rkd)] + ([wmin[1:]] if math.isfinite(wmin[0]) else []))
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        pad = 0.5 * (hi - lo) + 0.05 * np.abs(hi) + 1e-3
        region = d_stable_region(poly, spec, n_points=n_points,
                                 box=(lo[0] - pad[0], hi[0] + pad[0], lo[1] - pad[1], hi[1] + pad[1]))
    paper = analyse_gains(region, *NEW_GAINS)
    gains = analyse_gains(region, kp, kd)
    rec = analyse_gains(region, rkp, rkd) if math.isfinite(rkp) else None
    ss = string_stability(kp, kd, headway, feedforward, lag, delay)
    hmin = min_string_stable_headway(kp, kd, feedforward, lag, delay)
    return DesignResult(region, paper, gains, rec, crit, score, wmin, ss, hmin, float(headway), feedforward)


__all__ = ["string_peak_grid", "least_violating_gains", "min_feasible_bandwidth", "GainReport", "analyse_gains",
           "DesignResult", "CRITERION_INSCRIBED", "CRITERION_FALLBACK", "run_design",
           # re-exported from platoon.dregion and platoon.design_plots
           "PAPER_SIGMA", "PAPER_ZETA", "PAPER_OMEGA_MAX", "CURVE_LABELS", "DesignError", "DSpec", "pole_margins",
           "BoundaryCurve", "complex_boundary", "real_boundary", "DRegion", "d_stable_region", "recommended_gains",
           "plot_region", "plot_pole_map", "plot_string_gain"]
