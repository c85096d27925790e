"""The D-stability design study of the PD gains (kP, kD): the paper's gains against the D-region,
recommended or least-violating gains, the smallest feasible bandwidth bound, and string stability
over the gain plane; `run_design` is the orchestrator behind ``platoon design``.

The region itself (the parameter-space approach, boundary curves, recommended gains) is
`platoon.design.region`; the figures are `platoon.design.plots`.

Findings for the paper's design (asserted in ``tests/platoon/design/test_study.py``)
-----------------------------------------------------------------------------------
* ``loop='kg'`` (the loop the paper's Fig. 13 fits, see `platoon.design.stability`), first-order
  Pade, sigma = 0.5, zeta = 0.866, omega_max = 20: the D-stable set is **empty**. The Pade
  denominator vanishes at s = -2/phi = -20 = -omega_max, so p(-20) = 2 (kP - 20 kD): the fast
  real pole lies inside |s| <= 20 only when kD <= kP/20, which no gain pair meeting the damping
  bound satisfies. The set opens at omega_max = 20.126 rad/s (at 20.5: kP in [0.110, 0.159],
  kD in [0.577, 0.665]).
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

Reference: S. Tamilarasan, L. Guvenc, SAE 2017-01-0111, section "D-Stability design for
controller gains" (the parameter-space method and its references: `platoon.design.region`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..model import NEW_GAINS, Controller, Vehicle, string_transfer_values
from .region import DRegion, DSpec, d_stable_region, pole_margins, recommended_gains
from .stability import (CharacteristicPolynomial, DesignError, StringStability, _exact_roots,
                        characteristic_polynomial, check_integer, min_string_stable_headway, string_stability)

# --------------------------------------------------------------------------------------------------
# string stability over the (kP, kD) plane
# --------------------------------------------------------------------------------------------------


def string_peak_grid(vehicle: Vehicle, kp, kd, headway: float, feedforward: str, *,
                     pade_order: int = 6) -> np.ndarray:
    """sup_w |Gamma(j w)| [-] on a grid of gains; +inf where the follower loop is unstable.

    The supremum is over the log grid 1e-3..1e2 rad/s (600 points, exact delay); the internal
    stability of 1 + H K G uses the Pade approximant of ``pade_order`` (its dominant roots agree
    with the exact quasi-polynomial to ~1e-6 for the paper's model, see the tests). Meant for
    drawing the string-stable set; `platoon.design.stability.string_stability` is the precise one.

    Parameters
    ----------
    vehicle : Vehicle
        tau [s], phi [s].
    kp, kd : array_like
        Gains kP [1/s^2], kD [1/s] (broadcast together).
    headway : float
        h [s].
    feedforward : {"none", "filtered", "ideal"}
        F(s) (`platoon.model`).
    pade_order : int
        Order of the delay approximant of the internal-stability check.
    """
    kp, kd = np.broadcast_arrays(np.asarray(kp, float), np.asarray(kd, float))
    w = 1j * np.logspace(-3, 2, 600)
    flat_p, flat_d = kp.ravel(), kd.ravel()
    peak = np.empty(flat_p.shape)
    for i0 in range(0, len(flat_p), 256):
        sl = slice(i0, i0 + 256)
        g = np.abs(string_transfer_values(w[None, :], vehicle.lag, vehicle.delay, flat_p[sl, None],
                                          flat_d[sl, None], headway, feedforward))
        peak[sl] = np.maximum(g.max(axis=1), 1.0)
    poly = characteristic_polynomial(vehicle, loop="hkg", headway=headway, pade_order=pade_order)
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


def least_violating_gains(poly: CharacteristicPolynomial, spec: DSpec,
                          start: tuple[float, float]) -> tuple[float, float, float]:
    """Gains maximising the smallest normalised pole margin (negative: no gains meet every bound).

    The margins are settling / sigma, damping angle / theta and bandwidth / omega_max
    (`pole_margins`); Nelder-Mead from ``start`` = (kP [1/s^2], kD [1/s]). Used when the
    D-stable set is empty.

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


def min_feasible_omega_max(poly: CharacteristicPolynomial, spec: DSpec, *,
                           n_points: int = 400) -> tuple[float, float, float]:
    """Smallest bandwidth bound omega_max [rad/s] for which the D-stable set is not empty.

    The set for (sigma, zeta) alone (omega_max very large) is found by the parameter-space
    method; inside it max |s| over the poles is minimised (a grid over the set, then Nelder-Mead
    kept inside). Returns (omega_max [rad/s], kP [1/s^2], kD [1/s]) of the minimiser, or
    (inf, nan, nan) when even the unbounded-bandwidth set is empty.
    """
    from scipy.optimize import minimize

    # an internal bound beyond the user range of omega_max (checked by DSpec): built unchecked
    wide = object.__new__(DSpec)
    for key, val in (("sigma", spec.sigma), ("zeta", spec.zeta), ("omega_max", max(1e3, 50.0 * spec.omega_max))):
        object.__setattr__(wide, key, float(val))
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
        s-plane margins (`pole_margins`).
    distances : dict
        Distance in the (kP, kD) plane to each boundary curve (`DRegion.distance_to_boundaries`).
    """

    kp: float
    kd: float
    poles: np.ndarray
    exact_poles: np.ndarray
    inside: bool
    margins: dict
    distances: dict

    def to_dict(self) -> dict:
        return {"kp_1ps2": self.kp, "kd_1ps": self.kd, "poles_1ps": _pairs(self.poles), "inside": self.inside,
                "exact_delay_poles_1ps": _pairs(self.exact_poles), "margins": self.margins,
                "distance_to_boundaries": self.distances}


def analyse_gains(region: DRegion, kp: float, kd: float) -> GainReport:
    """Poles (Pade and exact delay), D-membership and margins of one gain pair kP [1/s^2], kD [1/s]."""
    poly = region.polynomial
    poles = poly.roots(kp, kd)
    try:
        exact = _exact_roots(kp, kd, poly.vehicle.lag, poly.vehicle.delay, poly.headway,
                             -(region.spec.omega_max + 10.0), max(60.0, 3 * region.spec.omega_max))
    except DesignError:
        exact = np.array([], dtype=complex)
    return GainReport(float(kp), float(kd), poles, exact, bool(region.spec.contains(poles)),
                      pole_margins(poles, region.spec), region.distance_to_boundaries(kp, kd))


@dataclass(frozen=True)
class DesignResult:
    """Everything ``platoon design`` reports (see `run_design`).

    Attributes
    ----------
    region : DRegion
        The D-stable set (when empty: the boundaries in a window around the gains of interest).
    paper, gains : GainReport
        The paper's new gains; the controller's gains (the same by default).
    recommended : GainReport or None
        Recommended gains (inscribed circle), or least-violating ones when the set is empty.
    recommended_criterion : str
        How ``recommended`` was chosen (``CRITERION_INSCRIBED`` or ``CRITERION_FALLBACK``).
    recommended_score : float
        Inscribed radius [-] (fraction of the extent), or the smallest normalised margin [-].
    min_omega_max : tuple
        (omega_max [rad/s], kP [1/s^2], kD [1/s]) of `min_feasible_omega_max` when the set is
        empty, else NaNs.
    string : StringStability
        sup|Gamma| of the controller on the vehicle.
    min_headway : float
        Smallest string-stable headway [s] for the controller's gains and feedforward (inf: none).
    vehicle, controller : Vehicle, Controller
        The analysed model.
    """

    region: DRegion
    paper: GainReport
    gains: GainReport
    recommended: GainReport | None
    recommended_criterion: str
    recommended_score: float
    min_omega_max: tuple
    string: StringStability
    min_headway: float
    vehicle: Vehicle
    controller: Controller

    def to_dict(self) -> dict:
        """The JSON document of ``platoon design --json`` (dimensional keys carry their unit)."""
        reg, sp, poly, ctl = self.region, self.region.spec, self.region.polynomial, self.controller
        e = reg.extent
        return {
            "spec": {"sigma_1ps": sp.sigma, "zeta": sp.zeta, "theta_deg": math.degrees(sp.theta),
                     "omega_max_radps": sp.omega_max},
            "model": {"lag_s": self.vehicle.lag, "delay_s": self.vehicle.delay, "pade_order": poly.pade_order,
                      "loop": poly.loop, "headway_s": ctl.headway, "feedforward": ctl.feedforward,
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
                       "min_feasible_omega_max_radps": self.min_omega_max[0]},
            "paper_gains": self.paper.to_dict(),
            "gains": self.gains.to_dict(),
            "recommended": None if self.recommended is None else {**self.recommended.to_dict(),
                                                                    "criterion": self.recommended_criterion,
                                                                    "score": self.recommended_score},
            "string_stability": {"kp_1ps2": ctl.kp, "kd_1ps": ctl.kd, "headway_s": ctl.headway,
                                 "feedforward": ctl.feedforward, "peak_gain": self.string.peak_gain,
                                 "peak_freq_radps": self.string.peak_freq,
                                 "internally_stable": self.string.internally_stable,
                                 "string_stable": self.string.string_stable,
                                 "min_headway_s": None if math.isinf(self.min_headway) else self.min_headway},
        }


CRITERION_INSCRIBED = ("centre of the largest circle inscribed in the D-stable set, axes scaled by the "
                       "set's extent (score: radius as a fraction of the extent)")
CRITERION_FALLBACK = ("D-stable set empty: gains maximising the smallest normalised pole margin "
                      "(settling/sigma, damping angle/theta, bandwidth/omega_max; score < 0 = still outside)")


def run_design(spec: DSpec = DSpec(), vehicle: Vehicle = Vehicle(), controller: Controller = Controller.new(), *,
               loop: str = "kg", pade_order: int = 1, n_points: int = 400) -> DesignResult:
    """The whole ``platoon design`` analysis for one model and D-region.

    Parameters
    ----------
    spec : DSpec
        sigma [1/s], zeta [-], omega_max [rad/s].
    vehicle : Vehicle
        tau [s], phi [s] (default Table 1).
    controller : Controller
        Gains kP [1/s^2], kD [1/s] to analyse, headway h [s] (in the ``'hkg'`` polynomial and the
        string stability) and feedforward (string stability); default the paper's new gains,
        h = 0.6 s and the simulator's default feedforward.
    loop : str
        Design loop ``'kg'`` (1 + K G, fits the paper's Fig. 13) or ``'hkg'`` (1 + H K G).
    pade_order : int
        Order of the delay's Pade approximant in the design polynomial.
    n_points : int
        Samples per complex-root boundary curve, in [8, 20000] (`stability.MAX_N_POINTS`).

    Raises
    ------
    DesignError
        For inputs out of their physical range (`platoon.design.stability`: lag [1e-3, 100] s,
        delay [0, 10] s, kp (0, 1e4] 1/s^2, kd [0, 1e4] 1/s, headway [0, 100] s; `DSpec`).
    """
    from .stability import MAX_N_POINTS, check_controller, check_vehicle

    if not isinstance(spec, DSpec):
        raise DesignError(f"spec: must be a DSpec, got {type(spec).__name__}")
    check_vehicle(vehicle)
    check_controller(controller)
    n_points = check_integer("n_points", n_points, 8, MAX_N_POINTS)
    kp, kd = controller.kp, controller.kd
    new = (NEW_GAINS["kp"], NEW_GAINS["kd"])
    poly = characteristic_polynomial(vehicle, loop=loop, headway=controller.headway, pade_order=pade_order)
    region = d_stable_region(poly, spec, n_points=n_points)
    wmin = (math.nan, math.nan, math.nan)
    if not region.empty:
        rkp, rkd, score = recommended_gains(region)
        crit = CRITERION_INSCRIBED
    else:
        wmin = min_feasible_omega_max(poly, spec, n_points=n_points)
        starts = [(kp, kd), new] + ([wmin[1:]] if math.isfinite(wmin[0]) else [])
        rkp, rkd, score = max((least_violating_gains(poly, spec, s) for s in starts), key=lambda t: t[2])
        crit = CRITERION_FALLBACK
        # Nothing to zoom on: show (and measure distances in) a window around the gains of interest.
        pts = np.array([new, (kp, kd), (rkp, rkd)] + ([wmin[1:]] if math.isfinite(wmin[0]) else []))
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        pad = 0.5 * (hi - lo) + 0.05 * np.abs(hi) + 1e-3
        region = d_stable_region(poly, spec, n_points=n_points,
                                 box=(lo[0] - pad[0], hi[0] + pad[0], lo[1] - pad[1], hi[1] + pad[1]))
    paper = analyse_gains(region, *new)
    gains = analyse_gains(region, kp, kd)
    rec = analyse_gains(region, rkp, rkd) if math.isfinite(rkp) else None
    ss = string_stability(vehicle, controller)
    hmin = min_string_stable_headway(vehicle, controller)
    return DesignResult(region, paper, gains, rec, crit, score, wmin, ss, hmin, vehicle, controller)


def relaxed_region(result: DesignResult) -> DRegion | None:
    """When the D-stable set is empty but a larger omega_max opens it: the set in the same window
    with omega_max 2 % above its minimum (rounded up to 0.1 rad/s), to show where it appears."""
    w = result.min_omega_max[0]
    if not result.region.empty or not math.isfinite(w):
        return None
    sp = result.region.spec
    w_relax = math.ceil(w * 1.02 * 10) / 10
    return d_stable_region(result.region.polynomial, replace(sp, omega_max=w_relax), box=result.region.box)


__all__ = ["string_peak_grid", "least_violating_gains", "min_feasible_omega_max", "GainReport", "analyse_gains",
           "DesignResult", "CRITERION_INSCRIBED", "CRITERION_FALLBACK", "run_design", "relaxed_region"]
