"""Tests of platoon.design.region: the parameter-space D-stable region against gridding, its
boundary curves against the root locations they stand for, where the paper's gains lie,
recommended gains."""
from __future__ import annotations

import math

import numpy as np
import pytest

from platoon.design import (DSpec, characteristic_polynomial, complex_boundary, d_stable_region, exact_roots,
                            pole_margins, recommended_gains)
from platoon.model import NEW_GAINS, Controller, Vehicle

TAU, PHI = 0.5, 0.1
VEH = Vehicle()  # Table 1: lag 0.5 s, delay 0.1 s
NEW = (NEW_GAINS["kp"], NEW_GAINS["kd"])
PAPER = DSpec(0.5, 0.866, 20.0)


def _grid_check(region, n=101, rel_band=5e-3):
    """Root-based classification on a grid against the polygon, away from the boundary."""
    b = region.box
    kp, kd = np.meshgrid(np.linspace(b[0], b[1], n), np.linspace(b[2], b[3], n), indexing="ij")
    truth = region.classify(kp, kd)
    poly = region.contains(kp, kd)
    # Distance of each grid point to the polygon edges, in window-relative units: the edges
    # densified to a spacing of rel_band / 4 and searched with a k-d tree.
    from scipy.spatial import cKDTree

    sx, sy = b[1] - b[0], b[3] - b[2]
    dense = []
    for L in region.loops:
        z = (L - [b[0], b[2]]) / [sx, sy]
        for p, q in zip(z[:-1], z[1:]):
            k = max(2, int(np.ceil(np.hypot(*(q - p)) / (rel_band / 4))) + 1)
            dense.append(p + np.linspace(0, 1, k)[:, None] * (q - p))
    pts = np.column_stack([(kp.ravel() - b[0]) / sx, (kd.ravel() - b[2]) / sy])
    dmin = cKDTree(np.concatenate(dense)).query(pts)[0] - rel_band / 8
    far = dmin.reshape(kp.shape) > rel_band
    assert truth.sum() > 50  # the grid sees a real set
    assert np.array_equal(truth[far], poly[far])
    return truth


@pytest.mark.parametrize("loop,h,spec", [
    ("hkg", 0.6, PAPER),
    ("hkg", 0.3, PAPER),
    ("kg", 0.0, DSpec(0.5, 0.866, 20.5)),   # the paper's bounds with omega_max just above 20.126
    ("kg", 0.0, DSpec(0.3, 1.0, 25.0)),     # zeta = 1: only real poles (double-root boundary)
    ("kg", 0.0, DSpec(0.0, 0.5, 25.0)),     # sigma = 0: the sector vertex at the origin
    ("hkg", 0.6, DSpec(0.4, 0.7, 30.0)),
])
def test_region_matches_grid_classification(loop, h, spec):
    poly = characteristic_polynomial(VEH, loop=loop, headway=h)
    region = d_stable_region(poly, spec, n_points=400)
    assert not region.empty and region.closed and not region.clipped
    _grid_check(region)


def test_region_higher_pade_order():
    poly = characteristic_polynomial(VEH, loop="hkg", headway=0.6, pade_order=2)
    region = d_stable_region(poly, DSpec(0.5, 0.866, 60.0))
    assert not region.empty
    _grid_check(region)
    # Order 3 adds an approximant pair near -48 +/- 46j (damping 0.72 < 0.866): empty for any gains.
    poly3 = characteristic_polynomial(VEH, loop="hkg", headway=0.6, pade_order=3)
    assert d_stable_region(poly3, DSpec(0.5, 0.866, 60.0)).empty


def test_complex_boundary_points_put_a_root_on_the_contour():
    poly = characteristic_polynomial(VEH, loop="hkg", headway=0.6)
    th = math.radians(30)
    s = np.concatenate([-0.5 + 1j * np.linspace(0.05, 0.28, 5),
                        np.linspace(0.7, 19, 7) * np.exp(1j * (math.pi - th)),
                        20 * np.exp(1j * np.linspace(math.pi - th, math.pi - 0.01, 5))])
    k = complex_boundary(poly, s)
    for si, (kp, kd) in zip(s, k):
        if not np.isfinite(kp):
            continue
        r = poly.roots(kp, kd)
        assert np.abs(r - si).min() < 1e-7 * (1 + abs(si))
        assert np.abs(r - np.conj(si)).min() < 1e-7 * (1 + abs(si))


def test_complex_curve_ends_in_a_double_real_root():
    # At y = 0 the complex-root equations become p(x) = p'(x) = 0 (t_k/u_k recurrences).
    poly = characteristic_polynomial(VEH, loop="kg")
    kp, kd = complex_boundary(poly, np.array([-0.5 + 0j]))[0]
    c = poly.coefficients(kp, kd)
    assert abs(np.polyval(c, -0.5)) < 1e-12 and abs(np.polyval(np.polyder(c), -0.5)) < 1e-12


def test_paper_gains_poles_and_margins():
    """Where the paper's gains lie: just outside the damping boundary (zeta 0.8602 < 0.866, the
    pair at 30.66 deg instead of 30.00) and just outside the bandwidth boundary (|s| = 20.143),
    inside the settling boundary with 0.097 1/s to spare."""
    poly = characteristic_polynomial(VEH, loop="kg")
    r = poly.roots(*NEW)
    m = pole_margins(r, PAPER)
    assert m["min_damping"] == pytest.approx(0.86022, abs=1e-4)
    assert m["angle_margin_deg"] == pytest.approx(-0.6558, abs=1e-3)
    assert m["bandwidth_margin_radps"] == pytest.approx(-0.1427, abs=1e-3)
    assert m["settling_margin_1ps"] == pytest.approx(0.0974, abs=1e-3)
    assert not PAPER.contains(r)
    # With omega_max relaxed to 20.5 the set exists; the gains are still outside (damping) and
    # 0.0016 from its damping boundary in the (kP, kD) plane.
    region = d_stable_region(poly, DSpec(0.5, 0.866, 20.5))
    assert not region.contains(*NEW) and not region.classify(*NEW)
    d = region.distance_to_boundaries(*NEW)
    assert d["complex_theta"] == pytest.approx(0.00165, abs=1e-4)
    assert min(d.values()) == d["complex_theta"]


def test_recommended_gains_have_the_largest_inscribed_circle():
    poly = characteristic_polynomial(VEH, loop="hkg", headway=0.6)
    region = d_stable_region(poly, PAPER)
    kp, kd, rad = recommended_gains(region)
    assert region.contains(kp, kd) and region.classify(kp, kd)
    e = region.extent
    sx, sy = e[1] - e[0], e[3] - e[2]
    rng = np.random.default_rng(1)
    pts = rng.uniform([e[0], e[2]], [e[1], e[3]], size=(800, 2))
    pts = pts[region.contains(pts[:, 0], pts[:, 1])]
    segs = np.concatenate([np.stack([L[:-1], L[1:]], 1) for L in region.loops])
    a = (segs[:, 0] - [e[0], e[2]]) / [sx, sy]
    d = (segs[:, 1] - segs[:, 0]) / [sx, sy]
    z = (pts - [e[0], e[2]]) / [sx, sy]
    w = np.clip(((z[:, None] - a[None]) * d[None]).sum(-1) / np.maximum((d ** 2).sum(-1), 1e-300), 0, 1)
    dist = np.sqrt(((a[None] + w[..., None] * d[None] - z[:, None]) ** 2).sum(-1)).min(1)
    assert dist.max() <= rad + 1e-6
    # Every pole inside D with a margin.
    m = pole_margins(poly.roots(kp, kd), PAPER)
    assert min(m["settling_margin_1ps"], m["angle_margin_deg"], m["bandwidth_margin_radps"]) > 0


def test_infinite_root_boundary_appears_without_lag():
    """tau = 0 with 1 + H K G: the leading coefficient (phi/2)(1 - h kD) depends on kD, so the
    line kD = 1/h is an infinite-root boundary; the region respects it (grid check).

    A `Vehicle` must have tau > 0, so the polynomial is built from the internal coefficient
    builder on purpose: the region algorithm is tested on an affine polynomial whose leading
    coefficient depends on the gains (the ``vehicle`` attribute is then only a placeholder)."""
    from platoon.design import CharacteristicPolynomial
    from platoon.design.stability import _polynomial_parts

    _, base, kp_c, kd_c = _polynomial_parts(0.0, PHI, 0.5, 1)
    poly = CharacteristicPolynomial(base, kp_c, kd_c, VEH, 0.5, "hkg", 1)
    np.testing.assert_allclose([poly.base[0], poly.kp_coeff[0], poly.kd_coeff[0]], [PHI / 2, 0, -0.5 * PHI / 2])
    region = d_stable_region(poly, DSpec(0.3, 0.6, 40.0), box=(0.0, 12.0, 0.0, 4.0))
    names = {c.name for c in region.curves}
    assert "infinite" in names
    inf = [c for c in region.curves if c.name == "infinite"][0]
    np.testing.assert_allclose(inf.pieces[0][:, 1], 2.0, atol=1e-12)  # kD = 1/h
    _grid_check(region)
    assert not region.contains(1.0, 2.5).any()  # beyond kD = 1/h a root has gone through infinity


def test_explicit_box_clipping_flagged():
    poly = characteristic_polynomial(VEH, loop="hkg", headway=0.6)
    region = d_stable_region(poly, PAPER, box=(0.0, 3.0, 0.0, 5.0))
    assert region.clipped and not region.empty
    _grid_check(region)


def test_grid_check_detects_a_wrong_polygon():
    """The cross-check can fail: a region whose polygon is shifted by 3 % of its extent."""
    import dataclasses

    poly = characteristic_polynomial(VEH, loop="hkg", headway=0.6)
    region = d_stable_region(poly, PAPER)
    e = region.extent
    shifted = dataclasses.replace(region, loops=tuple(L + [0.03 * (e[1] - e[0]), 0.0] for L in region.loops))
    with pytest.raises(AssertionError):
        _grid_check(shifted)


def test_hkg_recommended_gains_keep_exact_delay_roots_in_d():
    """The Pade-1 design checked on the exact quasi-polynomial: every exact root with
    |s| <= omega_max lies in D (the Pade-1 fast pair -7.9 +/- 1.6j is really -7.13 and -12.48)."""
    poly = characteristic_polynomial(VEH, loop="hkg", headway=0.6)
    kp, kd, _ = recommended_gains(d_stable_region(poly, PAPER))
    r = exact_roots(VEH, Controller(kp, kd, 0.6), loop="hkg", re_min=-40.0, im_max=100.0)
    near = r[np.abs(r) <= PAPER.omega_max]
    assert len(near) == 4 and PAPER.contains(near)
    assert np.abs(r[np.abs(r) > PAPER.omega_max]).min() > 60

