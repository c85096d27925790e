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
    # the peak is where the approach comes within PLATEAU_TOLERANCE of its largest value
    assert tp == pytest.approx(tau * math.log(1.72 / d.PLATEAU_TOLERANCE), abs=0.02)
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


def test_kick_is_drop_from_the_maximum_to_the_first_trough():
    t = grid(14.0)
    a = overshoot_trace(t)
    # the trough is the dip at 1.5 s (a rises 1 m/s^2 after it), not the planned braking at 10-11 s
    assert d.kick(t, a) == pytest.approx(2.0)
    assert d.first_trough(t, a, 1.0) == (pytest.approx(1.5), pytest.approx(1.0))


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


# ------------------------------------------------------------------ flat tops, tilted tops, ripple
def top_trace(t, tilt=0.0, ripple=0.0):
    """Rise to 3 m/s^2 at 1 s, a 5 s top tilted by `tilt` [m/s^2 per s] with a 10 Hz ripple of
    amplitude `ripple` [m/s^2], fall to 0 at 7 s, rest to the end."""
    a = piecewise(t, [(0, 0), (1.0, 3.0), (6.0, 3.0), (7.0, 0.0)])
    on = (t >= 1.0) & (t <= 6.0)
    a[on] += tilt * (t[on] - 1.0) + ripple * np.sin(2 * np.pi * 10.0 * (t[on] - 1.0))
    return a


@pytest.mark.parametrize("tilt", [1e-9, -1e-9, 1e-8])
def test_tilted_top_has_the_flat_tops_peak_stumble_and_kick(tilt):
    t = grid(12.0)
    flat, tilted = top_trace(t), top_trace(t, tilt=tilt)
    # the flat top: one peak at its start; the drop runs to the rest after the fall, 3 m/s^2
    assert d.first_peak(t, flat) == (pytest.approx(1.0), pytest.approx(3.0))
    assert d.stumble(t, flat) == pytest.approx(3.0) and d.kick(t, flat) == pytest.approx(3.0)
    tp, ap = d.first_peak(t, tilted)
    assert tp == pytest.approx(1.0) and ap == pytest.approx(3.0, abs=d.PLATEAU_TOLERANCE)
    assert d.stumble(t, tilted) == pytest.approx(d.stumble(t, flat), abs=d.PLATEAU_TOLERANCE)
    assert d.kick(t, tilted) == pytest.approx(d.kick(t, flat), abs=d.PLATEAU_TOLERANCE)
    assert d.initial_bump(t, tilted) == pytest.approx(d.initial_bump(t, flat), rel=1e-6)


def test_top_with_ripple_below_the_dead_band_is_one_peak():
    t = grid(12.0)
    ripple = 0.02                                  # peak-to-peak 0.04 < dead band 0.05 m/s^2
    a = top_trace(t, ripple=ripple)
    tp, ap = d.first_peak(t, a)
    assert 1.0 <= tp <= 6.0 and ap == pytest.approx(3.0 + ripple, abs=1e-4)   # its highest crest
    assert d.stumble(t, a) == pytest.approx(3.0 + ripple, abs=1e-4)          # down to the rest, not a ripple trough
    assert d.kick(t, a) == pytest.approx(d.stumble(t, a))
    # a ripple above the dead band is a new peak: the stumble is then the first ripple's drop
    big = top_trace(t, ripple=0.1)
    assert d.stumble(t, big) == pytest.approx(0.2, abs=1e-3)


def test_flat_bottom_counts_as_one_trough_at_its_start():
    t = grid(10.0)
    a = piecewise(t, [(0, 0), (1.0, 2.0), (2.0, 0.5), (4.0, 0.5), (5.0, 2.0)])
    assert d.first_trough(t, a, 1.0) == (pytest.approx(2.0), pytest.approx(0.5))
    assert d.stumble(t, a) == pytest.approx(1.5)


# ------------------------------------------------------------------ the paper's shapes
def damped_overshoot(t, start=0.0, level=3.0, zeta=0.3, wn=1.5):
    """Second-order step response of a [m/s^2] to `level`, starting at `start` [s]."""
    x = np.clip(t - start, 0.0, None)
    wd = wn * math.sqrt(1 - zeta**2)
    phi = math.acos(zeta)
    return level * (1 - np.exp(-zeta * wn * x) / math.sqrt(1 - zeta**2) * np.sin(wd * x + phi))


def test_stumble_of_a_lightly_damped_rise_is_overshoot_plus_undershoot():
    t = grid(30.0)
    zeta, wn = 0.3, 1.5
    a = damped_overshoot(t, zeta=zeta, wn=wn)
    wd = wn * math.sqrt(1 - zeta**2)
    over = math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))         # relative overshoot
    tp, ap = d.first_peak(t, a)
    assert tp == pytest.approx(math.pi / wd, abs=2 * DT) and ap == pytest.approx(3.0 * (1 + over), rel=1e-6)
    # the first trough is one half-period later, at 2 pi / wd, at 3 (1 - over^2)
    tt, at = d.first_trough(t, a, tp)
    assert tt == pytest.approx(2 * math.pi / wd, abs=2 * DT) and at == pytest.approx(3.0 * (1 - over**2), rel=1e-6)
    assert d.stumble(t, a) == pytest.approx(3.0 * (over + over**2), rel=1e-6)
    assert d.kick(t, a) == pytest.approx(d.stumble(t, a))


def test_a_slow_loop_gets_its_whole_drop_not_a_fixed_window():
    t = grid(60.0)
    # the same shape 5 times slower (half-period ~10 s, the new gains' scale): same stumble
    fast = damped_overshoot(t, wn=1.5)
    slow = damped_overshoot(t, wn=0.3)
    assert d.stumble(t, slow) == pytest.approx(d.stumble(t, fast), rel=1e-4)


def test_smooth_trip_drop_ends_at_the_cruise_not_at_the_far_stop_sign():
    t = grid(70.0)
    # a smooth trip: half-sine acceleration 1.7 m/s^2 over 0-14 s, cruise, braking 47-60 s, rest
    a = np.where(t < 14.0, 1.7 * np.sin(np.pi * t / 14.0), 0.0)
    a = np.where((t >= 47.0) & (t < 60.0), -1.7 * np.sin(np.pi * (t - 47.0) / 13.0), a)
    assert d.stumble(t, a) == pytest.approx(1.7, rel=1e-6)
    assert d.first_trough(t, a, 7.0)[0] == pytest.approx(14.0, abs=2 * DT)
    assert d.kick(t, a) == pytest.approx(1.7, rel=1e-6)
    # without the rest rule (no sample is at exactly 0 once the cruise carries a 1e-4 m/s^2
    # residual) the scan would run through the cruise into the braking
    residual = np.where((t >= 14.0) & (t < 47.0), 1e-4, 0.0)
    assert d.stumble(t, a + residual, rest_band=0.0) == pytest.approx(3.4, rel=1e-5)


def test_a_rise_below_the_threshold_has_its_peak_bump_and_stumble():
    """A trace that never reaches 0.5 m/s^2 rises from where it reaches RISE_FLOOR (0.1 m/s^2): its
    bump and stumble continue those of a rise just above the threshold instead of dropping to 0."""
    t = grid(80.0)

    def trip(peak):  # rise over 20 s, cruise, braking 50-70 s
        a = np.where(t < 20.0, peak * np.sin(np.pi * t / 20.0), 0.0)
        return np.where((t >= 50.0) & (t < 70.0), -peak * np.sin(np.pi * (t - 50.0) / 20.0), a)

    assert d.RISE_FLOOR == 0.1
    above, below = trip(0.501), trip(0.499)
    assert d.response_time(t, above) < 10.0 and d.response_time(t, below) == math.inf
    for f in (d.stumble, d.initial_bump):
        assert f(t, below) == pytest.approx(f(t, above) * 0.499 / 0.501, rel=1e-3)
    assert d.stumble(t, below) == pytest.approx(0.499, abs=2e-6)       # the drop to the cruise
    assert d.first_peak(t, below)[0] == pytest.approx(10.0, abs=0.1)
    m = d.driveability_measures(t, below)                               # the compiled scan agrees
    assert (m["stumble_mps2"], m["initial_bump_mps3"]) == (d.stumble(t, below), d.initial_bump(t, below))
    # below the floor: no rise
    assert d.first_peak(t, trip(0.09)) is None
    assert d.stumble(t, trip(0.09)) == 0.0 and d.initial_bump(t, trip(0.09)) == 0.0


def test_slow_trip_cruising_for_less_than_its_rise_keeps_the_braking_out():
    """The rest that ends the event is as long as the rise but at most EVENT_REST_MAX (5 s): a slow
    trip rising for 14 s and cruising for 8 s has its drop end at the cruise, as a fast one does."""
    t = grid(70.0)
    a = np.where(t < 28.0, 0.67 * np.sin(np.pi * t / 28.0), 0.0)
    a = np.where((t >= 36.0) & (t < 64.0), -0.67 * np.sin(np.pi * (t - 36.0) / 28.0), a)
    assert d.EVENT_REST_MAX == 5.0
    # to 2e-6 m/s^2: the peak is the first sample of the top within PLATEAU_TOLERANCE
    assert d.kick(t, a) == pytest.approx(0.67, abs=2e-6)
    assert d.stumble(t, a) == pytest.approx(0.67, abs=2e-6)
    assert d.first_trough(t, a, 14.0)[0] == pytest.approx(28.0, abs=2 * DT)
    # with no cap the rest must last as long as the rise (12.7 s from |a| <= 0.1 m/s^2 to the
    # peak), longer than the cruise stays in the band (10.7 s): the braking counts
    assert d.kick(t, a, max_rest=math.inf) == pytest.approx(1.34, abs=2e-6)
    assert d.kick(t, a, max_rest=10.8) == pytest.approx(1.34, abs=2e-6)
    assert d.kick(t, a, max_rest=9.0) == pytest.approx(0.67, abs=2e-6)
    m = d.driveability_measures(t, a)  # the compiled scan applies the same cap
    assert (m["kick_mps2"], m["stumble_mps2"]) == (d.kick(t, a), d.stumble(t, a))
    for bad in (0.0, -1.0, math.nan, "5", True):
        with pytest.raises(EvaluationError, match="max_rest"):
            d.kick(t, a, max_rest=bad)


def test_a_slower_jerk_optimal_lead_never_scores_worse():
    """The jerk-optimal lead of the paper's trip from 60 to 130 s, behind fig16's and fig09's
    convoys: a slower lead is a gentler one, and the worst vehicle's score does not fall with the
    travel time, nor does fig16's worst kick rise; past 80 s, where the score has levelled out,
    it does not jump up either. Two rules used to break this (2 ms grid, 2 s steps): the rest
    that ends a kick event was as long as the rise, so near 79 s, where the lead's cruise
    (11.2 s) became shorter than its rise (12.3 s), the far stop's braking entered the kick
    (fig16: worst score 6.157 -> 5.789 between 78 and 80 s, fig09 -0.40 at 76 s); and a rise
    that never reached 0.5 m/s^2 had no peak, so past 91 s stumble and bump dropped to 0 and
    the score jumped up (fig16, with the kick rule fixed: 6.286 -> 6.460 between 90 and 92 s).
    Now the steps are -0.003 to +0.023 past 80 s: 0.02 of slack below, 0.05 above."""
    import platoon
    from evaluation.compare import evaluate
    from profiles import optimal
    from profiles.limits import ProfileLimits

    times = np.arange(60.0, 131.0, 2.0)
    leads = [optimal.solve_profile(720.0, ProfileLimits(15.4, 1.72, 1.72), "jerk", float(T)) for T in times]
    for base in ("fig16", "fig09"):
        convoy = platoon.load_scenario(base).platoon
        rows = [evaluate(platoon.simulate(lead, convoy, dt=0.002)) for lead in leads]
        worst = np.array([min(r["driveability_score"] for r in rs) for rs in rows])
        steps = np.diff(worst)
        assert steps.min() > -0.02, (base, times[np.argmin(steps)])
        late = times[1:] > 80.0
        assert steps[late].max() < 0.05, (base, times[1:][late][np.argmax(steps[late])])
        if base == "fig16":
            kick = np.array([max(r["kick_mps2"] for r in rs) for rs in rows])
            assert np.diff(kick).max() < 0.02, times[np.argmax(np.diff(kick))]


def test_packaged_scenarios_troughs_lie_before_the_stop_sign_braking():
    """The measurements behind the module notes: new gains fall for 5-9 s, and no trough is the braking."""
    import platoon
    from evaluation.compare import request_time

    for name, lo, hi in (("fig14", 4.5, 6.0), ("fig16", 7.5, 9.5)):
        res = platoon.load_scenario(name).simulate()
        t, acc, tr = np.asarray(res.t), np.asarray(res.a), request_time(res)
        brake = t[np.flatnonzero(np.asarray(res.lead.a) < -1e-9)[0]]
        for a in acc:
            tp, ap = d.first_peak(t, a, t_request=tr)
            tt, at = d.first_trough(t, a, tp)
            assert lo <= tt - tp <= hi and tt < brake - 20.0
            assert d.stumble(t, a, t_request=tr) == pytest.approx(ap - at)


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
    with pytest.raises(EvaluationError, match="dead_band"):
        d.kick(t, t, dead_band=0.0)
    with pytest.raises(EvaluationError, match="rest_band"):
        d.stumble(t, t, rest_band=-1.0)
    with pytest.raises(EvaluationError, match="t_peak"):
        d.first_trough(t, t, 2.0)
    with pytest.raises(EvaluationError, match="t_request"):
        d.response_time(t, t, t_request=5.0)
    with pytest.raises(ValueError):
        d.min_gap(np.array([]))


# ---------------------------------------------------------------------------------------- one pass
def _numpy_measures(t, a, dt, t0, k0):
    """The measures by the NumPy functions one by one (the reference of the compiled scan)."""
    kp = d._peak_index(t, a, d.RESPONSE_THRESHOLD, d.DEFAULT_PEAK_DEAD_BAND, k0)
    return (d._response_time(t, a, d.RESPONSE_THRESHOLD, t0, k0), d._initial_bump(t, a, t0, k0, kp, 0.9),
            d._kick(t, a, 0.05, 0.1), d._stumble(t, a, kp, 0.05, 0.1), d._time_outside(a, dt, d.COMFORT_ACCEL),
            d._sign_reversals(a, 0.1))


def _random_traces(n_traces: int, seed: int = 5):
    rng = np.random.default_rng(seed)
    for _ in range(n_traces):
        n = int(rng.integers(2, 2000))
        t = np.arange(n) * 10 ** rng.uniform(-3, 0)
        kind = int(rng.integers(0, 5))
        if kind == 0:
            a = rng.standard_normal(n) * rng.uniform(0.01, 3)
        elif kind == 1:
            a = np.round(rng.standard_normal(n).cumsum() * 0.1, 1)  # plateaus and flat bottoms
        elif kind == 2:
            a = np.interp(t, np.sort(rng.uniform(0, t[-1], 6)), rng.uniform(-3, 3, 6))
        elif kind == 3:
            a = np.sin(t * rng.uniform(0.1, 20)) * rng.uniform(0, 4) + rng.standard_normal(n) * 0.02
        else:  # values on the thresholds and bands themselves
            a = np.where(rng.random(n) < 0.5, 0.0, rng.choice([0.05, 0.1, -0.1, 0.5, 0.45, 2.5, -2.5], n))
        yield t, a, int(rng.integers(0, n))


def test_compiled_scan_equals_the_numpy_measures_bit_for_bit():
    """`measures_trusted` (compiled index scans) against the measure functions' NumPy code, on
    random traces with plateaus, band-edge values and requests on and between samples."""
    if d._scan_kernel() is None:
        pytest.skip("numba not available: measures_trusted runs the NumPy code itself")
    checked = 0
    for t, a, j in _random_traces(600):
        dt = float((t[-1] - t[0]) / (t.size - 1))
        for tr in (None, float(t[j]), float(t[j] + 0.37 * dt) if j < t.size - 1 else None):
            t0, k0 = d._request_index(t, tr)
            m = d.measures_trusted(t, a, dt, t0, k0)
            got = (m["response_time_s"], m["initial_bump_mps3"], m["kick_mps2"], m["stumble_mps2"],
                   m["time_outside_comfort_s"], m["sign_reversals"])
            assert got == _numpy_measures(t, a, dt, t0, k0)
            checked += 1
    assert checked >= 1200


def test_driveability_measures_equal_the_public_measure_functions():
    """One validated pass gives each public function's number, bit for bit."""
    t = np.arange(20001) * 1e-3
    a = np.interp(t, [0, 1.0, 1.5, 2.5, 10.0, 11.0, 12.0], [0, 3.0, 1.0, 2.0, 2.0, -2.0, 0.0]) + 0.3 * np.sin(7 * t)
    for tr in (None, 0.25):
        m = d.driveability_measures(t, a, t_request=tr)
        assert m["response_time_s"] == d.response_time(t, a, t_request=tr)
        assert m["initial_bump_mps3"] == d.initial_bump(t, a, t_request=tr)
        assert m["kick_mps2"] == d.kick(t, a)
        assert m["stumble_mps2"] == d.stumble(t, a, t_request=tr)
        assert m["vdv_mps175"] == d.vdv(t, a)
        assert m["rms_weighted_accel_mps2"] == d.rms_weighted_accel(t, a)
        assert m["time_outside_comfort_s"] == d.time_outside(t, a)
        assert m["sign_reversals"] == d.sign_reversals(a)


def test_min_time_gap_compiled_equals_numpy():
    rng = np.random.default_rng(3)
    for _ in range(50):
        g, v = rng.uniform(-1, 30, 500), rng.uniform(-2, 20, 500)
        moving = v > d.MOVING_SPEED
        assert d.min_time_gap(g, v) == ((g[moving] / v[moving]).min() if moving.any() else math.inf)
    assert d.min_time_gap(np.ones(3), np.zeros(3)) == math.inf


def test_time_gap_scan_divides_only_candidates_and_finds_the_same_minimum():
    """`time_gap_scan` skips the division where g > low s (widened): against the masked quotient
    on traces built to sit on that bound (quotients equal or one ulp apart, negative gaps,
    tiny gaps and speeds just above the moving threshold), compiled and as its Python source."""
    from evaluation import _scans

    rng = np.random.default_rng(8)
    kernel = _scans._gap_kernel()
    for trial in range(400):
        n = int(rng.integers(1, 300))
        v = rng.uniform(0.5, 30.0, n)
        v[rng.random(n) < 0.1] = np.nextafter(d.MOVING_SPEED, 2.0)
        q0 = rng.choice([rng.uniform(-2, 5), 1e-310, 0.0, -1e-300])
        q = q0 * (1 + rng.integers(-3, 4, n) * 2.0 ** -52)  # quotients within a few ulps of q0
        g = q * v
        g[rng.random(n) < 0.2] = rng.uniform(-5, 50, int(np.sum(rng.random(n) < 0.2)) or 1)[0]
        moving = v > d.MOVING_SPEED
        want = float((g[moving] / v[moving]).min()) if moving.any() else math.inf
        assert _scans.time_gap_scan(g, v, d.MOVING_SPEED) == want
        if kernel is not None:
            assert kernel(g, v, d.MOVING_SPEED) == want
