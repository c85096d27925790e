"""Tests of platoon.design: the parameter-space D-stable region against gridding, its boundary
curves against the root locations they stand for, the paper's design numbers, recommended gains."""
from __future__ import annotations

import math

import numpy as np
import pytest

from platoon.design import (DesignError, DSpec, complex_boundary, d_stable_region, min_feasible_bandwidth,
                            pole_margins, real_boundary, recommended_gains, run_design, string_peak_grid)
from platoon.stability import NEW_GAINS, characteristic_polynomial, string_stability

TAU, PHI = 0.5, 0.1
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
    poly = characteristic_polynomial(TAU, PHI, loop=loop, headway=h)
    region = d_stable_region(poly, spec, n_points=400)
    assert not region.empty and region.closed and not region.clipped
    _grid_check(region)


def test_region_higher_pade_order():
    poly = characteristic_polynomial(TAU, PHI, loop="hkg", headway=0.6, pade_order=2)
    region = d_stable_region(poly, DSpec(0.5, 0.866, 60.0))
    assert not region.empty
    _grid_check(region)
    # Order 3 adds an approximant pair near -48 +/- 46j (damping 0.72 < 0.866): empty for any gains.
    poly3 = characteristic_polynomial(TAU, PHI, loop="hkg", headway=0.6, pade_order=3)
    assert d_stable_region(poly3, DSpec(0.5, 0.866, 60.0)).empty


def test_complex_boundary_points_put_a_root_on_the_contour():
    poly = characteristic_polynomial(TAU, PHI, loop="hkg", headway=0.6)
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
    poly = characteristic_polynomial(TAU, PHI, loop="kg")
    kp, kd = complex_boundary(poly, np.array([-0.5 + 0j]))[0]
    c = poly.coefficients(kp, kd)
    assert abs(np.polyval(c, -0.5)) < 1e-12 and abs(np.polyval(np.polyder(c), -0.5)) < 1e-12


def test_paper_design_kg_region_is_empty():
    """The paper's bounds on 1 + K G (first-order Pade): no gains meet all three.

    The Pade denominator has its root at s = -2/phi = -20 = -omega_max, so p(-20) =
    2 (kP - 20 kD): the real-root line of the bandwidth bound passes through the origin, and the
    fast real pole lies inside |s| <= 20 only for kD <= kP / 20, which no gain pair with the
    required damping satisfies. The set opens at omega_max = 20.126 rad/s."""
    poly = characteristic_polynomial(TAU, PHI, loop="kg")
    a0, b, c = real_boundary(poly, -20.0)
    assert abs(a0) < 1e-9 and b == pytest.approx(2.0) and c == pytest.approx(-40.0)
    assert d_stable_region(poly, PAPER).empty
    wmin, kp, kd = min_feasible_bandwidth(poly, PAPER)
    assert 20.10 < wmin < 20.15
    # Cross-check by gridding: nothing at 20.10, something at 20.20 (around the set's location).
    kpg, kdg = np.meshgrid(np.linspace(0.10, 0.17, 141), np.linspace(0.55, 0.70, 151), indexing="ij")
    r = poly.roots_batch(kpg.ravel(), kdg.ravel())
    assert not DSpec(0.5, 0.866, 20.10).contains(r).any()
    assert DSpec(0.5, 0.866, 20.20).contains(r).any()


def test_paper_gains_poles_and_margins():
    """Where the paper's gains lie: just outside the damping boundary (zeta 0.8602 < 0.866, the
    pair at 30.66 deg instead of 30.00) and just outside the bandwidth boundary (|s| = 20.143),
    inside the settling boundary with 0.097 1/s to spare."""
    poly = characteristic_polynomial(TAU, PHI, loop="kg")
    r = poly.roots(*NEW_GAINS)
    m = pole_margins(r, PAPER)
    assert m["min_damping"] == pytest.approx(0.86022, abs=1e-4)
    assert m["angle_margin_deg"] == pytest.approx(-0.6558, abs=1e-3)
    assert m["bandwidth_margin_radps"] == pytest.approx(-0.1427, abs=1e-3)
    assert m["settling_margin_1ps"] == pytest.approx(0.0974, abs=1e-3)
    assert not PAPER.contains(r)
    # With omega_max relaxed to 20.5 the set exists; the gains are still outside (damping) and
    # 0.0016 from its damping boundary in the (kP, kD) plane.
    region = d_stable_region(poly, DSpec(0.5, 0.866, 20.5))
    assert not region.contains(*NEW_GAINS) and not region.classify(*NEW_GAINS)
    d = region.distance_to_boundaries(*NEW_GAINS)
    assert d["complex_theta"] == pytest.approx(0.00165, abs=1e-4)
    assert min(d.values()) == d["complex_theta"]


def test_recommended_gains_have_the_largest_inscribed_circle():
    poly = characteristic_polynomial(TAU, PHI, loop="hkg", headway=0.6)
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
    line kD = 1/h is an infinite-root boundary; the region respects it (grid check)."""
    poly = characteristic_polynomial(0.0, PHI, loop="hkg", headway=0.5)
    np.testing.assert_allclose([poly.base[0], poly.kp_coeff[0], poly.kd_coeff[0]], [PHI / 2, 0, -0.5 * PHI / 2])
    region = d_stable_region(poly, DSpec(0.3, 0.6, 40.0), box=(0.0, 12.0, 0.0, 4.0))
    names = {c.name for c in region.curves}
    assert "infinite" in names
    inf = [c for c in region.curves if c.name == "infinite"][0]
    np.testing.assert_allclose(inf.pieces[0][:, 1], 2.0, atol=1e-12)  # kD = 1/h
    _grid_check(region)
    assert not region.contains(1.0, 2.5).any()  # beyond kD = 1/h a root has gone through infinity


def test_explicit_box_clipping_flagged():
    poly = characteristic_polynomial(TAU, PHI, loop="hkg", headway=0.6)
    region = d_stable_region(poly, PAPER, box=(0.0, 3.0, 0.0, 5.0))
    assert region.clipped and not region.empty
    _grid_check(region)


def test_string_peak_grid_agrees_with_string_stability():
    kp = np.array([0.1609, 4.0, 2.0])
    kd = np.array([0.6575, 2.0, 3.0])
    peak = string_peak_grid(kp, kd, 0.6, "filtered", TAU, PHI)
    for i in range(3):
        ss = string_stability(kp[i], kd[i], 0.6, "filtered", TAU, PHI)
        assert peak[i] == pytest.approx(ss.peak_gain, rel=1e-3)


def test_run_design_paper_defaults():
    res = run_design(PAPER, loop="kg", headway=0.6, feedforward="filtered")
    d = res.to_dict()
    assert d["region"]["empty"] and 20.10 < d["region"]["min_feasible_omega_max_radps"] < 20.15
    assert d["paper_gains"]["inside"] is False
    assert len(d["paper_gains"]["poles"]) == 4
    assert d["recommended"]["score"] < 0  # fallback criterion: still outside, least violation
    ss = d["string_stability"]
    direct = string_stability(*NEW_GAINS, 0.6, "filtered", TAU, PHI)
    assert ss["peak_gain"] == direct.peak_gain and ss["string_stable"] is False
    assert ss["min_headway_s"] > 0.6  # h = 0.6 s is below the minimum for these gains and F


def test_dspec_validation():
    with pytest.raises(DesignError, match="sigma"):
        DSpec(-0.1, 0.8, 20)
    with pytest.raises(DesignError, match="zeta"):
        DSpec(0.5, 0.0, 20)
    with pytest.raises(DesignError, match="zeta"):
        DSpec(0.5, 1.2, 20)
    with pytest.raises(DesignError, match="omega_max"):
        DSpec(0.5, 0.8, 0.5)
    with pytest.raises(DesignError, match="kp"):
        run_design(kp=-1.0)


def test_grid_check_detects_a_wrong_polygon():
    """The cross-check can fail: a region whose polygon is shifted by 3 % of its extent."""
    import dataclasses

    poly = characteristic_polynomial(TAU, PHI, loop="hkg", headway=0.6)
    region = d_stable_region(poly, PAPER)
    e = region.extent
    shifted = dataclasses.replace(region, loops=tuple(L + [0.03 * (e[1] - e[0]), 0.0] for L in region.loops))
    with pytest.raises(AssertionError):
        _grid_check(shifted)


def test_hkg_recommended_gains_keep_exact_delay_roots_in_d():
    """The Pade-1 design checked on the exact quasi-polynomial: every exact root with
    |s| <= omega_max lies in D (the Pade-1 fast pair -7.9 +/- 1.6j is really -7.13 and -12.48)."""
    from platoon.stability import exact_roots

    poly = characteristic_polynomial(TAU, PHI, loop="hkg", headway=0.6)
    kp, kd, _ = recommended_gains(d_stable_region(poly, PAPER))
    r = exact_roots(kp, kd, TAU, PHI, loop="hkg", headway=0.6, re_min=-40.0, im_max=100.0)
    near = r[np.abs(r) <= PAPER.omega_max]
    assert len(near) == 4 and PAPER.contains(near)
    assert np.abs(r[np.abs(r) > PAPER.omega_max]).min() > 60
