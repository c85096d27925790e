"""The parameter-space D-stable region of the PD gains (kP, kD), its boundary curves and recommended gains.

The closed-loop characteristic polynomial (`platoon.design.stability.characteristic_polynomial`)

    p(s; kP, kD) = A(s) + kP B(s) + kD C(s)

is affine in the two gains. Following the parameter-space approach (Ackermann et al. 2002 [1],
ch. 3-4; Guvenc & Ackermann 2001 [2]; used by the paper [3] for Figs 11-13), the set of gains
whose closed-loop poles all lie in the D-region

    D = {s : Re s <= -sigma,  damping >= zeta (|arg(-s)| <= theta = acos zeta),  |s| <= omega_max}

is bounded by the images of the D-contour dD in the (kP, kD) plane, where a root crosses dD:

* real-root boundaries, a root at the real points of dD:  p(-sigma) = 0 and p(-omega_max) = 0
  (straight lines, since p is affine in the gains);
* complex-root boundaries, a conjugate pair on the complex part of dD: s = x + j y runs along the
  shifted line Re s = -sigma (0 < y <= sigma tan theta), the damping ray s = r e^{j(pi - theta)}
  (sigma / cos theta <= r <= omega_max) and the arc s = omega_max e^{j alpha}
  (pi - theta <= alpha < pi). Re p = 0 and Im p / y = 0 are two real linear equations in (kP, kD),
  solved in closed form at each point. Writing s^k = t_k + j y u_k with the recurrences
  t_{k+1} = 2x t_k - |s|^2 t_{k-1}, u_{k+1} = 2x u_k - |s|^2 u_{k-1} (t_0 = 1, t_1 = x, u_0 = 0,
  u_1 = 1; [1] sec. 4.2) avoids the division by y, so at y = 0 the equations become p = p' = 0
  (the double real root where the complex curve meets the real-root line), and zeta = 1
  (theta = 0) needs no special case;
* the infinite-root boundary, where the leading coefficient of p vanishes (a root through
  s = infinity), a line when that coefficient depends on the gains. For the paper's model it does
  not (the leading coefficient is tau times that of the Pade denominator), so there is none.

These curves cut the plane into cells in each of which the number of roots in D is constant; a
cell is D-stable when the roots at one test point all lie in D. Implementation: the curves (and
the edges of the study box) are intersected with each other and split at the intersections into
edges; each edge is tested at two points just either side of its midpoint; an edge with a
D-stable cell on exactly one side is on the region's boundary, and those edges are chained into
closed loops, the region's polygons. Without a user box a first pass over the full curves finds
the region and a second pass resamples every curve inside a box around it.

Recommended gains: the centre of the largest circle inscribed in the region in coordinates
scaled by the region's extent along each axis (so kP [1/s^2] and kD [1/s] count alike): the
gain pair that tolerates the largest relative perturbation of both gains before any pole leaves
D -- "the largest margin to every boundary" in parameter space.

The planar geometry (splitting curves at their crossings, chaining boundary edges into loops,
point-in-region) is `platoon.design.arrangement`; the design study built on the region (the
paper's gains, fallback gains, string stability) is `platoon.design.study`.

References
----------
* [1] J. Ackermann et al., "Robust Control: the Parameter Space Approach", Springer 2002.
* [2] L. Guvenc, J. Ackermann, "Links between the parameter space and frequency domain methods of
  robust control", Int. J. Robust Nonlinear Control 11(15), 2001.
* [3] S. Tamilarasan, L. Guvenc, SAE 2017-01-0111, section "D-Stability design for controller gains".
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .arrangement import Edge, chain, clip_line, in_box, loops_contain, midpoint, runs, split_at_crossings
from .stability import CharacteristicPolynomial, DesignError, check_integer, check_number

PAPER_SIGMA = 0.5  # settling-time bound sigma [1/s], [3]
PAPER_ZETA = 0.866  # damping bound zeta [-] (theta = 30 deg), [3]
PAPER_OMEGA_MAX = 20.0  # bandwidth bound omega_max [rad/s], [3]

CURVE_LABELS = {
    "real_sigma": "real root at s = -sigma",
    "complex_sigma": "complex roots on Re s = -sigma",
    "complex_theta": "complex roots on the damping ray",
    "complex_omega": "complex roots on |s| = omega_max",
    "real_omega": "real root at s = -omega_max",
    "infinite": "infinite root (leading coefficient 0)",
}


@dataclass(frozen=True)
class DSpec:
    """The D-region: settling time, damping and bandwidth bounds (Fig. 11 of [3]).

    Attributes
    ----------
    sigma : float
        Every pole has Re s <= -sigma [1/s]; sigma in [0, 100] (settling-time bound, boundary d1).
    zeta : float
        Every pole has damping ratio >= zeta [-], 0 < zeta <= 1 (sector half-angle
        theta = acos zeta about the negative real axis, boundary d2).
    omega_max : float
        Every pole has |s| <= omega_max [rad/s], omega_max in (sigma, 1e4] (bandwidth bound, d3).
    """

    sigma: float = PAPER_SIGMA
    zeta: float = PAPER_ZETA
    omega_max: float = PAPER_OMEGA_MAX

    def __post_init__(self) -> None:
        from .stability import OMEGA_MAX_RANGE, SIGMA_RANGE, ZETA_RANGE

        object.__setattr__(self, "sigma", SIGMA_RANGE.check(self.sigma, "sigma", DesignError))
        object.__setattr__(self, "zeta", ZETA_RANGE.check(self.zeta, "zeta", DesignError))
        object.__setattr__(self, "omega_max", OMEGA_MAX_RANGE.check(self.omega_max, "omega_max", DesignError))
        if not self.omega_max > self.sigma:
            raise DesignError(f"omega_max: must be > sigma = {self.sigma:g} rad/s, got {self.omega_max:g}")

    @property
    def theta(self) -> float:
        """Sector half-angle theta = acos(zeta) [rad]."""
        return math.acos(min(self.zeta, 1.0))

    def inside(self, roots, tol: float = 0.0) -> np.ndarray:
        """True for each root (elementwise) that lies in D; NaN roots (at infinity) do not.

        Parameters
        ----------
        roots : array_like
            Complex poles [1/s].
        tol : float
            Slack on each bound [1/s]; positive tolerates roots just outside.
        """
        r = np.asarray(roots, dtype=complex)
        x, y = r.real, np.abs(r.imag)
        with np.errstate(invalid="ignore"):
            ok = (x <= -self.sigma + tol) & (y <= -x * math.tan(self.theta) + tol) & (np.abs(r) <= self.omega_max + tol)
        return ok & np.isfinite(r)

    def contains(self, roots, tol: float = 0.0) -> np.ndarray:
        """True where every root (last axis, shape (..., n)) lies in D (see `inside`)."""
        return self.inside(roots, tol).all(axis=-1)


def _finite(value) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool) \
        and math.isfinite(value)


def pole_margins(roots, spec: DSpec) -> dict[str, float]:
    """Margin of a pole set to each D-boundary in the s-plane (positive inside, negative outside).

    Returns
    -------
    dict
        ``settling_margin_1ps`` = -sigma - max Re s [1/s]; ``min_damping`` = min over poles of
        -Re s / |s| [-] and ``damping_margin`` = that minus zeta [-]; ``angle_margin_deg`` = theta
        minus the largest |arg(-s)| [deg]; ``max_modulus_radps`` = max |s| [rad/s] and
        ``bandwidth_margin_radps`` = omega_max - max |s| [rad/s].
    """
    r = np.asarray(roots, dtype=complex)
    mod = np.abs(r)
    zeta = -r.real / np.where(mod > 0, mod, 1.0)
    ang = np.degrees(np.arctan2(np.abs(r.imag), -r.real))
    return {
        "settling_margin_1ps": float(-spec.sigma - r.real.max()),
        "min_damping": float(zeta.min()),
        "damping_margin": float(zeta.min() - spec.zeta),
        "angle_margin_deg": float(math.degrees(spec.theta) - ang.max()),
        "max_modulus_radps": float(mod.max()),
        "bandwidth_margin_radps": float(spec.omega_max - mod.max()),
    }


# --------------------------------------------------------------------------------------------------
# boundary curves
# --------------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class BoundaryCurve:
    """One boundary of the D-stable set in the (kP, kD) plane.

    Attributes
    ----------
    name : str
        Key of ``CURVE_LABELS``.
    kind : str
        ``'real'``, ``'complex'`` or ``'infinite'``.
    pieces : tuple of ndarray
        Polylines, each (M, 2) of (kP [1/s^2], kD [1/s]) (a complex curve breaks where its
        2 x 2 system is singular).
    s : tuple of ndarray
        The dD point [1/s] each vertex maps (complex curves), or a constant (lines).
    """

    name: str
    kind: str
    pieces: tuple
    s: tuple

    @property
    def label(self) -> str:
        return CURVE_LABELS[self.name]


def _ascending(poly: CharacteristicPolynomial):
    return poly.base[::-1], poly.kp_coeff[::-1], poly.kd_coeff[::-1]


def complex_boundary(poly: CharacteristicPolynomial, s) -> np.ndarray:
    """Gains (kP, kD) that put a root of p at each s (and at its conjugate), shape (M, 2).

    Solves Re p(s) = 0, Im p(s) / Im s = 0 (linear in the gains) with the t_k / u_k recurrences
    of the module docstring; at real s this is p(s) = p'(s) = 0. NaN where the system is singular.
    """
    s = np.atleast_1d(np.asarray(s, dtype=complex))
    x, r2 = s.real, np.abs(s) ** 2
    a, b, c = _ascending(poly)
    n = len(a)
    # t_k = Re s^k and u_k = Im s^k / Im s, k = 0..n-1, by the two-term recurrence.
    t = [np.ones_like(x), x]
    u = [np.zeros_like(x), np.ones_like(x)]
    for _ in range(2, n):
        t.append(2 * x * t[-1] - r2 * t[-2])
        u.append(2 * x * u[-1] - r2 * u[-2])
    T, U = np.array(t[:n]), np.array(u[:n])
    at, au, bt, bu, ct, cu = a @ T, a @ U, b @ T, b @ U, c @ T, c @ U
    det = bt * cu - bu * ct
    scale = np.abs(bt * cu) + np.abs(bu * ct)
    with np.errstate(all="ignore"):
        kp = (-at * cu + au * ct) / det
        kd = (-bt * au + bu * at) / det
    bad = ~(np.abs(det) > 1e-12 * scale) | ~np.isfinite(kp) | ~np.isfinite(kd)
    out = np.column_stack([kp, kd])
    out[bad] = np.nan
    return out


def real_boundary(poly: CharacteristicPolynomial, x: float) -> tuple[float, float, float]:
    """Line a0 + b kP + c kD = 0 of gains that put a real root at s = x [1/s]."""
    return (float(np.polyval(poly.base, x)), float(np.polyval(poly.kp_coeff, x)),
            float(np.polyval(poly.kd_coeff, x)))


def _contour_points(spec: DSpec, name: str, u: np.ndarray) -> np.ndarray:
    """The upper-half D-contour pieces as functions of u in [0, 1]."""
    th, sg, wm = spec.theta, spec.sigma, spec.omega_max
    if name == "complex_sigma":
        return -sg + 1j * sg * math.tan(th) * u
    if name == "complex_theta":
        r0 = sg / math.cos(th)
        # Geometric in r: dense near the vertex, where the D-stable gains usually map from.
        r = r0 * (wm / r0) ** u if r0 > 0 else np.where(u > 0, wm * (1e-6) ** (1.0 - u), 0.0)
        return r * np.exp(1j * (math.pi - th))
    return wm * np.exp(1j * (math.pi - th * (1.0 - u)))


def _complex_names(spec: DSpec) -> list[str]:
    names = []
    if spec.sigma > 0 and spec.theta > 0:
        names.append("complex_sigma")
    names.append("complex_theta")  # theta = 0: the double-real-root curve along [-omega_max, -sigma]
    if spec.theta > 0:
        names.append("complex_omega")
    return names


def _split_finite(pts: np.ndarray, s: np.ndarray, limit: float):
    ok = np.isfinite(pts).all(axis=1) & (np.abs(pts).max(axis=1) < limit)
    pieces, ss = [], []
    idx = np.flatnonzero(ok)
    if len(idx) == 0:
        return pieces, ss
    breaks = np.flatnonzero(np.diff(idx) > 1)
    for part in np.split(idx, breaks + 1):
        if len(part) >= 2:
            pieces.append(pts[part])
            ss.append(s[part])
    return pieces, ss


def _raw_curves(poly, spec, n_points, u_ranges=None):
    """Complex curves sampled in u (n_points each) and the real / infinite lines."""
    out = {}
    for name in _complex_names(spec):
        u0, u1 = (0.0, 1.0) if u_ranges is None else u_ranges.get(name, (0.0, 1.0))
        u = np.linspace(u0, u1, n_points)
        s = _contour_points(spec, name, u)
        out[name] = ("complex", u, s, complex_boundary(poly, s))
    lines = {"real_sigma": real_boundary(poly, -spec.sigma), "real_omega": real_boundary(poly, -spec.omega_max)}
    lead = (float(poly.base[0]), float(poly.kp_coeff[0]), float(poly.kd_coeff[0]))
    if lead[1] != 0.0 or lead[2] != 0.0:
        lines["infinite"] = lead
    for name, ln in lines.items():
        out[name] = ("line", None, None, ln)
    return out


@dataclass(frozen=True)
class DRegion:
    """The D-stable set of (kP, kD) for one characteristic polynomial and D-region.

    Attributes
    ----------
    spec : DSpec
    polynomial : CharacteristicPolynomial
    box : tuple
        Study window (kP_min, kP_max [1/s^2], kD_min, kD_max [1/s]).
    curves : tuple of BoundaryCurve
        All boundary curves clipped to the box.
    loops : tuple of ndarray
        Closed boundary polygons (K, 2) of the D-stable set, counter-clockwise around it.
    n_cells_tested : int
        Number of test points whose roots were computed (two per edge of the arrangement).
    closed : bool
        Every boundary chain closed into a loop (False would flag a numerical problem).
    clipped : bool
        The box edges are part of the boundary (the set extends beyond the box).
    """

    spec: DSpec
    polynomial: CharacteristicPolynomial
    box: tuple
    curves: tuple
    loops: tuple
    n_cells_tested: int
    closed: bool
    clipped: bool
    boundary_owners: tuple = field(default=())

    @property
    def empty(self) -> bool:
        return len(self.loops) == 0

    @property
    def area(self) -> float:
        """Area of the D-stable set [1/s^3] (shoelace over the loops)."""
        a = 0.0
        for L in self.loops:
            a += 0.5 * float(np.sum(L[:-1, 0] * L[1:, 1] - L[1:, 0] * L[:-1, 1]))
        return abs(a)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """Bounding box of the set (kP_min, kP_max [1/s^2], kD_min, kD_max [1/s]); NaN if empty."""
        if self.empty:
            return (math.nan,) * 4
        allp = np.concatenate(self.loops)
        return (float(allp[:, 0].min()), float(allp[:, 0].max()), float(allp[:, 1].min()), float(allp[:, 1].max()))

    def contains(self, kp, kd) -> np.ndarray:
        """True where (kP, kD) lies inside the region's boundary polygons."""
        return loops_contain(self.loops, kp, kd)

    def classify(self, kp, kd) -> np.ndarray:
        """True where all closed-loop roots at (kP, kD) lie in D (direct root computation)."""
        kp, kd = np.broadcast_arrays(np.asarray(kp, float), np.asarray(kd, float))
        r = self.polynomial.roots_batch(kp.ravel(), kd.ravel())
        return self.spec.contains(r).reshape(kp.shape)

    def distance_to_boundaries(self, kp: float, kd: float) -> dict[str, float]:
        """Euclidean distance in the (kP, kD) plane from a gain pair to each boundary curve [-]."""
        pt = np.array([kp, kd], float)
        out = {}
        for c in self.curves:
            best = math.inf
            for P in c.pieces:
                d = np.diff(P, axis=0)
                L2 = (d ** 2).sum(axis=1)
                w = np.clip(((pt - P[:-1]) * d).sum(axis=1) / np.where(L2 > 0, L2, 1), 0, 1)
                best = min(best, float(np.hypot(*(P[:-1] + w[:, None] * d - pt).T).min()))
            out[c.name] = best
        return out


def _build(poly, spec, n_points, box, u_ranges):
    raw = _raw_curves(poly, spec, n_points, u_ranges)
    span = max(box[1] - box[0], box[3] - box[2])
    limit = 1e6 * (span + abs(box[0]) + abs(box[1]) + abs(box[2]) + abs(box[3]))
    curves, polys = [], []
    for name, (kind, u, s, data) in raw.items():
        if kind == "complex":
            pieces, ss = _split_finite(data, s, limit)
            curves.append(BoundaryCurve(name, "complex", tuple(pieces), tuple(ss)))
        else:
            seg = clip_line(data, box)
            pieces = () if seg is None else (seg,)
            curves.append(BoundaryCurve(name, "infinite" if name == "infinite" else "real", pieces,
                                        (complex(-spec.sigma if name == "real_sigma" else -spec.omega_max),)))
        polys.extend((name, P) for P in curves[-1].pieces)
    bx = np.array([[box[0], box[2]], [box[1], box[2]], [box[1], box[3]], [box[0], box[3]], [box[0], box[2]]])
    polys.append(("box", bx))  # counter-clockwise, so its left side is the inside
    edges, nodes = split_at_crossings(polys, box)
    edges = [e for e in edges if in_box(midpoint(e.pts)[0], box)]
    # Two test points per edge, just either side of its midpoint.
    tests = []
    for e in edges:
        m, d, length = midpoint(e.pts)
        n = np.array([-d[1], d[0]])
        eps = max(1e-4 * length, 1e-10 * (abs(m[0]) + abs(m[1])) + 1e-14 * span)
        tests += [m + eps * n, m - eps * n]
    tests = np.array(tests).reshape(-1, 2)
    stable = np.zeros(len(tests), dtype=bool)
    if len(tests):
        inbox = in_box(tests, box, rel=0.0)
        r = poly.roots_batch(tests[inbox, 0], tests[inbox, 1])
        stable[inbox] = spec.contains(r)
    left, right = stable[0::2], stable[1::2]
    bnd = []
    for e, lft, rgt in zip(edges, left, right):
        if e.owner == "box":
            rgt = False
        if lft != rgt:
            bnd.append(e if lft else Edge(e.pts[::-1], e.b, e.a, e.owner))
    loops, closed = chain(bnd)
    owners = tuple(sorted({e.owner for e in bnd}))
    clipped_curves = []
    for c in curves:
        pieces = []
        for P in c.pieces:
            inside = in_box(P, box, rel=1e-3)
            for part in runs(inside):
                if len(part) >= 2:
                    pieces.append(P[part])
        clipped_curves.append(BoundaryCurve(c.name, c.kind, tuple(pieces), c.s))
    return DRegion(spec, poly, tuple(box), tuple(clipped_curves), tuple(loops), len(tests), closed,
                   "box" in owners, owners), raw


def _auto_box(raw, spec):
    """A window holding every boundary curve point (finite ones) and every line crossing."""
    pts = [np.zeros((1, 2))]
    for kind, _u, _s, data in raw.values():
        if kind == "complex":
            ok = np.isfinite(data).all(axis=1)
            if ok.any():
                d = data[ok]
                # Curves run off to infinity at singular points; keep the bulk.
                lim = 1e3 * (np.median(np.abs(d)) + 1.0)
                pts.append(d[np.abs(d).max(axis=1) < lim])
    lines = [data for kind, _u, _s, data in raw.values() if kind == "line"]
    for i in range(len(lines)):
        for j in range(i + 1, len(lines)):
            (a1, b1, c1), (a2, b2, c2) = lines[i], lines[j]
            det = b1 * c2 - b2 * c1
            if abs(det) > 1e-14 * (abs(b1 * c2) + abs(b2 * c1)):
                pts.append(np.array([[(-a1 * c2 + a2 * c1) / det, (-b1 * a2 + b2 * a1) / det]]))
    p = np.concatenate(pts)
    lo, hi = p.min(axis=0), p.max(axis=0)
    pad = 0.1 * (hi - lo) + 1e-3
    return (float(lo[0] - pad[0]), float(hi[0] + pad[0]), float(lo[1] - pad[1]), float(hi[1] + pad[1]))


def d_stable_region(poly: CharacteristicPolynomial, spec: DSpec = DSpec(), *, n_points: int = 400,
                    box: tuple | None = None, margin: float = 0.25) -> DRegion:
    """The D-stable set of PD gains by the parameter-space method (see the module docstring).

    Parameters
    ----------
    poly : CharacteristicPolynomial
        From `platoon.design.stability.characteristic_polynomial`.
    spec : DSpec
        sigma [1/s], zeta [-], omega_max [rad/s].
    n_points : int
        Samples per complex-root boundary curve [-].
    box : tuple, optional
        Study window (kP_min, kP_max [1/s^2], kD_min, kD_max [1/s]). Default: found
        automatically -- a first pass over the full curves locates the set, a second resamples
        every curve (n_points each) inside the set's extent widened by ``margin`` on every side.
    margin : float
        Relative widening of the automatic window [-].
    """
    from .stability import MAX_N_POINTS, CharacteristicPolynomial

    if not isinstance(poly, CharacteristicPolynomial):
        raise DesignError(f"poly: must be a CharacteristicPolynomial, got {type(poly).__name__}")
    if not isinstance(spec, DSpec):
        raise DesignError(f"spec: must be a DSpec, got {type(spec).__name__}")
    n_points = check_integer("n_points", n_points, 8, MAX_N_POINTS)
    margin = check_number("margin", margin, "", 0.0)
    raw = _raw_curves(poly, spec, n_points)
    if box is not None:
        try:
            box = tuple(float(b) for b in box)
        except (TypeError, ValueError):
            raise DesignError(f"box: must be 4 numbers (kp_min, kp_max, kd_min, kd_max), got {box!r}") from None
        if len(box) != 4 or not all(map(math.isfinite, box)) or not (box[0] < box[1] and box[2] < box[3]):
            raise DesignError(f"box: must be (kp_min < kp_max, kd_min < kd_max), got {box!r}")
    else:
        box1 = _auto_box(raw, spec)
        region1, _ = _build(poly, spec, n_points, box1, None)
        for _ in range(3):  # a set cut by the first window: widen it (an unbounded set stays clipped)
            if not region1.clipped:
                break
            c0, c1 = 0.5 * (box1[0] + box1[1]), 0.5 * (box1[2] + box1[3])
            w0, w1 = 2.0 * (box1[1] - box1[0]), 2.0 * (box1[3] - box1[2])
            box1 = (c0 - w0, c0 + w0, c1 - w1, c1 + w1)
            region1, _ = _build(poly, spec, n_points, box1, None)
        if region1.empty:
            return region1
        e = region1.extent
        wx, wy = e[1] - e[0], e[3] - e[2]
        box = (e[0] - margin * wx, e[1] + margin * wx, e[2] - margin * wy, e[3] + margin * wy)
    return _build(poly, spec, n_points, box, _u_ranges(raw, box))[0]


def _u_ranges(raw, box) -> dict:
    """Parameter sub-range of each complex curve that lands in the box (to resample it there)."""
    u_ranges = {}
    for name, (kind, u, _s, data) in raw.items():
        if kind != "complex":
            continue
        inside = np.flatnonzero(in_box(data, box, rel=0.05) & np.isfinite(data).all(axis=1))
        if len(inside):
            i0, i1 = max(inside[0] - 1, 0), min(inside[-1] + 1, len(u) - 1)
            u_ranges[name] = (float(u[i0]), float(u[i1]))
        else:
            u_ranges[name] = (0.0, 1.0)
    return u_ranges


def recommended_gains(region: DRegion, grid: int = 60) -> tuple[float, float, float]:
    """Centre of the largest inscribed circle of the region in extent-scaled coordinates.

    Returns
    -------
    kp, kd, radius : float
        kP [1/s^2], kD [1/s] and the circle radius as a fraction of the region's extent [-]
        (the largest relative gain perturbation that keeps every pole in D). NaN if empty.
    """
    from scipy.optimize import minimize

    if region.empty:
        return math.nan, math.nan, math.nan
    e = region.extent
    sx, sy = (e[1] - e[0]) or 1.0, (e[3] - e[2]) or 1.0
    segs = np.concatenate([np.stack([L[:-1], L[1:]], axis=1) for L in region.loops])
    a = (segs[:, 0] - [e[0], e[2]]) / [sx, sy]
    d = (segs[:, 1] - segs[:, 0]) / [sx, sy]
    L2 = np.where((d ** 2).sum(axis=1) > 0, (d ** 2).sum(axis=1), 1.0)

    # Gains are physical only when non-negative: the axes kP = 0 and kD = 0 bound the search too.
    ax0, ay0 = (0.0 - e[0]) / sx, (0.0 - e[2]) / sy

    def dist(z):  # z: (M, 2) scaled points -> distance to the nearest boundary segment or axis
        w = np.clip(((z[:, None, :] - a[None]) * d[None]).sum(-1) / L2, 0, 1)
        q = a[None] + w[..., None] * d[None]
        dd = np.sqrt(((q - z[:, None, :]) ** 2).sum(-1)).min(axis=1)
        return np.minimum(dd, np.minimum(z[:, 0] - ax0, z[:, 1] - ay0))

    g = (np.arange(grid) + 0.5) / grid
    zz = np.stack(np.meshgrid(g, g, indexing="ij"), -1).reshape(-1, 2)
    real = zz * [sx, sy] + [e[0], e[2]]
    ins = region.contains(real[:, 0], real[:, 1]) & (real >= 0).all(axis=1)
    if not ins.any():
        z0 = (a + 0.5 * d).mean(axis=0)
    else:
        dd = np.where(ins, dist(zz), -1.0)
        z0 = zz[int(np.argmax(dd))]

    def obj(z):
        p = z * [sx, sy] + [e[0], e[2]]
        if not region.contains(p[0], p[1]) or p[0] < 0 or p[1] < 0:
            return 1.0
        return -float(dist(z[None])[0])

    res = minimize(obj, z0, method="Nelder-Mead", options={"xatol": 1e-7, "fatol": 1e-10})
    z = res.x if res.fun <= obj(z0) else z0
    p = z * [sx, sy] + [e[0], e[2]]
    return float(p[0]), float(p[1]), float(-obj(z))


__all__ = ["PAPER_SIGMA", "PAPER_ZETA", "PAPER_OMEGA_MAX", "CURVE_LABELS", "DSpec", "pole_margins",
           "BoundaryCurve", "complex_boundary", "real_boundary", "DRegion", "d_stable_region", "recommended_gains"]
