"""Driveability measures on synthetic traces whose answers are computed by hand."""

import math

import numpy as np
import pytest

from evaluation import driveability as d
from evaluation.errors import EvaluationError

DT = 1e-3


def grid(t_end, dt=DT):
    return np.round(np.arange(int(round(t_end / dt)) + 1) * dt, 12)


def piecewise(t, knots):
    """Piecewise-linear a(t) through (time, value) knots, held after the last."""
    kt, kv = zip(*knots)
    return np.interp(t, kt, kv)


# ------------------------------------------------------------------ response time
def test_response_time_linear_rise():
    t = grid(2.0)
    a = 2.0 * t                      # reaches 0.5 m/s^2 at 0.25 s exactly
    assert d.response_time(t, a) == pytest.approx(0.25, abs=1e-12)
    assert d.response_time(t, a, t_request=0.1) == pytest.approx(0.15, abs=1e-12)
    assert d.response_time(t, a, threshold=1.0) == pytest.approx(0.5, abs=1e-12)


def test_response_time_interpolates_between_coarse_samples():
    t = np.array([0.0, 1.0, 2.0])
    a = np.array([0.0, 0.2, 1.0])    # 0.5 is reached 3/8 of the way from 1 s to 2 s
    assert d.response_time(t, a) == pytest.approx(1.375)


def test_response_time_never_reached_is_inf():
    t = grid(1.0)
    assert d.response_time(t, 0.4 * np.ones_like(t)) == math.inf


# ------------------------------------------------------------------ first peak and bump
def test_first_peak_and_bump_of_delayed_linear_rise():
    t = grid(6.0)
    # Rise at k = 2 m/s^3 from d = 0.5 s to 1 m/s^2 at 1 s, hold, fall at 3 s.
    a = piecewise(t, [(0, 0), (0.5, 0), (1.0, 1.0), (3.0, 1.0), (3.5, 0.0)])
    tp, ap = d.first_peak(t, a)
    assert ap == pytest.approx(1.0) and tp == pytest.approx(1.0, abs=DT)
    # 90 % of the peak is reached at 0.5 + 0.45 = 0.95 s: bump = 0.9 / 0.95 = k 0.9A/(0.9A + k d)
    assert d.initial_bump(t, a) == pytest.approx(0.9 / 0.95, rel=1e-9)
    assert d.initial_bump(t, a) == pytest.approx(2 * 0.9 / (0.9 + 2 * 0.5), rel=1e-9)


def test_bump_without_delay_is_the_slope():
    t = grid(3.0)
    a = piecewise(t, [(0, 0), (1.5, 3.0), (2.0, 3.0), (2.5, 0.0)])
    assert d.initial_bump(t, a) == pytest.approx(2.0, rel=1e-9)


def test_bump_falls_as_the_start_is_delayed():
    t = grid(8.0)
    bumps = [d.initial_bump(t, piecewise(t, [(0, 0), (s, 0), (s + 1, 2.0), (s + 3, 2.0), (s + 4, 0)]))
             for s in (0.0, 0.5, 1.0, 2.0)]
    assert all(b1 > b2 for b1, b2 in zip(bumps, bumps[1:]))
    assert bumps[0] == pytest.approx(2.0)


def test_bump_of_exponential_approach_uses_90_percent_not_the_late_peak():
    t = grid(10.0)
    tau = 0.5
    a = 1.72 * (1 - np.exp(-t / tau)) * (t < 9.0)   # plateau whose max is reached only at its end
    tp, _ = d.first_peak(t, a)
    assert tp > 8.0
    # 90 % of ~1.72 is reached at tau ln 10 = 1.151 s: bump = 0.9 * 1.72 / 1.151
    assert d.initial_bump(t, a) == pytest.approx(0.9 * 1.72 / (tau * math.log(10)), rel=2e-3)


def test_bump_of_acceleration_step_is_inf_and_no_rise_is_zero():
    t = grid(2.0)
    assert d.initial_bump(t, np.where(t < 1.0, 1.0, 0.0)) == math.inf
    assert d.initial_bump(t, np.zeros_like(t)) == 0.0
    assert d.first_peak(t, np.zeros_like(t)) is None


# ------------------------------------------------------------------ kick and stumble
def overshoot_trace(t):
    # up to 3 at 1 s, drop to 1 at 1.5 s, recover to 2 at 2.5 s, hold, brake to -2 from 10 s.
    return piecewise(t, [(0, 0), (1.0, 3.0), (1.5, 1.0), (2.5, 2.0), (10.0, 2.0), (11.0, -2.0), (12.0, 0.0)])


def test_kick_is_drop_after_the_maximum_within_the_window():
    t = grid(14.0)
    a = overshoot_trace(t)
    assert d.kick(t, a) == pytest.approx(2.0)
    # A window reaching the braking phase sees the planned braking too: 3 - (-2).
    assert d.kick(t, a, window=20.0) == pytest.approx(5.0)


def test_kick_measures_from_the_end_of_a_plateau():
    t = grid(12.0)
    a = piecewise(t, [(0, 1.72), (8.95, 1.72), (8.951, 0.0)])  # the ramp profile's acceleration
    assert d.kick(t, a) == pytest.approx(1.72)


def test_stumble_equals_kick_for_a_single_peaked_rise():
    t = grid(14.0)
    a = overshoot_trace(t)
    assert d.stumble(t, a) == pytest.approx(2.0)


def test_stumble_and_kick_differ_for_a_hesitation():
    t = grid(6.0)
    # first peak 1.0 at 0.5 s, dip to 0.6 at 0.8 s, rise to 2.5 at 2 s, ease to 2.0 at 2.5 s
    a = piecewise(t, [(0, 0), (0.5, 1.0), (0.8, 0.6), (2.0, 2.5), (2.5, 2.0)])
    tp, ap = d.first_peak(t, a)
    assert (tp, ap) == (pytest.approx(0.5), pytest.approx(1.0))
    assert d.stumble(t, a) == pytest.approx(0.4)
    assert d.kick(t, a) == pytest.approx(0.5)


def test_stumble_includes_a_shuffle_into_negative_acceleration():
    t = grid(5.0)
    a = piecewise(t, [(0, 0), (0.5, 2.0), (1.0, -0.5), (1.5, 1.0), (5.0, 1.0)])
    assert d.stumble(t, a) == pytest.approx(2.5)


def test_no_rise_no_stumble():
    t = grid(2.0)
    assert d.stumble(t, 0.3 * np.ones_like(t)) == 0.0


def test_sign_reversals_counts_beyond_dead_band():
    t = grid(3.0)
    assert d.sign_reversals(np.sin(2 * np.pi * t + 0.1)) == 5          # + - + - + -
    assert d.sign_reversals(np.array([0.5, 0.05, -0.05, 0.5, -0.5])) == 1
    assert d.sign_reversals(np.zeros(10)) == 0


# ------------------------------------------------------------------ jerk, VDV, comfort band
def test_peak_and_rms_jerk_of_a_ramp():
    t = grid(2.0)
    a = 3.0 * t
    assert d.peak_jerk(t, a) == pytest.approx(3.0)
    assert d.rms_jerk(t, a) == pytest.approx(3.0)


def test_vdv_of_constant_unweighted_acceleration():
    t = grid(1.0)
    a = 2.0 * np.ones_like(t)
    # (sum a^4 dt)^(1/4) = (1001 * 1e-3 * 16)^(1/4)
    assert d.vdv(t, a, weighting=None) == pytest.approx((1.001 * 16) ** 0.25, rel=1e-12)


def test_vdv_band_filter_removes_a_slow_trip():
    t = grid(60.0)
    slow = 1.5 * np.sin(2 * np.pi * t / 60.0)     # 0.017 Hz: far below the 1 Hz band edge
    fast = 1.5 * np.sin(2 * np.pi * 4.0 * t)      # 4 Hz: in the 1-32 Hz band, passed ~unchanged
    assert d.vdv(t, slow) < 0.02 * d.vdv(t, slow, weighting=None)
    assert d.vdv(t, fast) == pytest.approx(d.vdv(t, fast, weighting=None), rel=0.03)


def test_peak_abs_accel_and_time_outside_comfort():
    t = np.arange(6) * 0.5
    a = np.array([0.0, 3.0, 3.0, -3.0, 2.5, 0.0])    # 3 samples beyond 2.5 m/s^2, 2.5 itself is inside
    assert d.peak_abs_accel(t, a) == 3.0
    assert d.time_outside(t, a) == pytest.approx(1.5)
    assert d.time_outside(t, a, limit=2.0) == pytest.approx(2.0)


def test_rms_weighted_accel_of_a_sine_in_the_flat_part_of_wd():
    t = grid(20.0)
    a = np.sin(2 * np.pi * 1.0 * t)                 # Wd gain at 1 Hz is ~1 (ISO 2631-1 Table 3: 1.011)
    assert d.rms_weighted_accel(t, a) == pytest.approx(1 / math.sqrt(2), rel=0.03)


# ------------------------------------------------------------------ convoy level
def test_min_gap_and_time_gap():
    gap = np.array([10.0, 5.0, 8.0])
    v = np.array([0.5, 10.0, 4.0])
    assert d.min_gap(gap) == 5.0
    assert d.min_time_gap(gap, v) == pytest.approx(0.5)        # 5/10; sample 0 is not moving
    assert d.min_time_gap(gap, np.zeros(3)) == math.inf


def test_string_amplification():
    from platoon.response import string_amplification

    assert string_amplification(2.0, 3.0) == pytest.approx(1.5)
    assert string_amplification(0.0, 0.0) == 1.0
    assert string_amplification(0.0, 1.0) == math.inf


def test_measure_trace_keys_and_units():
    t = grid(14.0)
    row = d.measure_trace(t, overshoot_trace(t))
    assert set(d.PAPER_MEASURES) <= set(row)
    assert row["kick_mps2"] == pytest.approx(2.0)
    assert row["peak_jerk_mps2_per_ms"] == pytest.approx(row["peak_jerk_mps3"] * 1e-3)


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize("t,a,match", [
    (np.array([]), np.array([]), "empty"),
    (np.array([0.0]), np.array([1.0]), "at least 2"),
    (np.arange(3.0), np.array([0.0, np.nan, 1.0]), "NaN"),
    (np.arange(3.0), np.array([0.0, np.inf, 1.0]), "NaN or infinite"),
    (np.array([0.0, 1.0, 3.0]), np.zeros(3), "uniform"),
    (np.array([0.0, 1.0, 1.0]), np.zeros(3), "increasing"),
    (np.arange(4.0), np.zeros(3), "same length"),
])
def test_bad_traces_raise(t, a, match):
    with pytest.raises(EvaluationError, match=match):
        d.response_time(t, a)


def test_bad_options_raise():
    t = grid(1.0)
    with pytest.raises(EvaluationError, match="window"):
        d.kick(t, t, window=0.0)
    with pytest.raises(EvaluationError, match="t_request"):
        d.response_time(t, t, t_request=5.0)
    with pytest.raises(ValueError):
        d.min_gap(np.array([]))
