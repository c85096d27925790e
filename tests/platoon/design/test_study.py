"""Tests of platoon.design.study: the paper's empty D-stable set and where it opens, string
stability over the gain plane, the `run_design` orchestrator, parameter validation."""
from __future__ import annotations

import numpy as np
import pytest

from platoon.design import (DesignError, DSpec, characteristic_polynomial, d_stable_region, min_feasible_omega_max,
                            real_boundary, run_design, string_peak_grid, string_stability)
from platoon.model import NEW_GAINS, Controller, Vehicle

TAU, PHI = 0.5, 0.1
VEH = Vehicle()  # Table 1: lag 0.5 s, delay 0.1 s
NEW = (NEW_GAINS["kp"], NEW_GAINS["kd"])
PAPER = DSpec(0.5, 0.866, 20.0)


def test_paper_design_kg_region_is_empty():
    """The paper's bounds on 1 + K G (first-order Pade): no gains meet all three.

    The Pade denominator has its root at s = -2/phi = -20 = -omega_max, so p(-20) =
    2 (kP - 20 kD): the real-root line of the bandwidth bound passes through the origin, and the
    fast real pole lies inside |s| <= 20 only for kD <= kP / 20, which no gain pair with the
    required damping satisfies. The set opens at omega_max = 20.126 rad/s."""
    poly = characteristic_polynomial(VEH, loop="kg")
    a0, b, c = real_boundary(poly, -20.0)
    assert abs(a0) < 1e-9 and b == pytest.approx(2.0) and c == pytest.approx(-40.0)
    assert d_stable_region(poly, PAPER).empty
    wmin, kp, kd = min_feasible_omega_max(poly, PAPER)
    assert 20.10 < wmin < 20.15
    # Cross-check by gridding: nothing at 20.10, something at 20.20 (around the set's location).
    kpg, kdg = np.meshgrid(np.linspace(0.10, 0.17, 141), np.linspace(0.55, 0.70, 151), indexing="ij")
    r = poly.roots_batch(kpg.ravel(), kdg.ravel())
    assert not DSpec(0.5, 0.866, 20.10).contains(r).any()
    assert DSpec(0.5, 0.866, 20.20).contains(r).any()


def test_string_peak_grid_agrees_with_string_stability():
    kp = np.array([0.1609, 4.0, 2.0])
    kd = np.array([0.6575, 2.0, 3.0])
    peak = string_peak_grid(VEH, kp, kd, 0.6, "filtered")
    for i in range(3):
        ss = string_stability(VEH, Controller(kp[i], kd[i], 0.6, "filtered"))
        assert peak[i] == pytest.approx(ss.peak_gain, rel=1e-3)


def test_run_design_paper_defaults():
    res = run_design(PAPER, VEH, Controller.new(0.6, "filtered"), loop="kg")
    d = res.to_dict()
    assert d["region"]["empty"] and 20.10 < d["region"]["min_feasible_omega_max_radps"] < 20.15
    assert d["paper_gains"]["inside"] is False
    assert len(d["paper_gains"]["poles_1ps"]) == 4
    assert d["recommended"]["score"] < 0  # fallback criterion: still outside, least violation
    ss = d["string_stability"]
    direct = string_stability(VEH, Controller.new(0.6, "filtered"))
    assert ss["peak_gain"] == direct.peak_gain and ss["string_stable"] is False
    assert ss["min_headway_s"] > 0.6  # h = 0.6 s is below the minimum for these gains and F


def test_dspec_validation():
    """Messages ``name: must be <range>, got <value>``, the name as the CLI flag (--omega-max...)."""
    with pytest.raises(DesignError, match=r"sigma: must be a finite number in \[0, 100\]"):
        DSpec(-0.1, 0.8, 20)
    with pytest.raises(DesignError, match="zeta: must be"):
        DSpec(0.5, 0.0, 20)
    with pytest.raises(DesignError, match="zeta"):
        DSpec(0.5, 1.2, 20)
    with pytest.raises(DesignError, match="zeta"):
        DSpec(0.5, float("nan"), 20)
    with pytest.raises(DesignError, match="omega_max: must be"):
        DSpec(0.5, 0.8, 0.5)
    with pytest.raises(DesignError, match="n_points: must be an integer >= 8"):
        run_design(n_points=3)
    with pytest.raises(DesignError, match="pade_order"):
        run_design(pade_order=0)
    with pytest.raises(DesignError, match="loop"):
        run_design(loop="x")
    with pytest.raises(DesignError, match="box"):
        d_stable_region(characteristic_polynomial(VEH), PAPER, box=(1.0, 0.0, 0.0, 1.0))

