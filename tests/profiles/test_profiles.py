"""VelocityProfile and the analytic profiles: Table 2, closed forms, consistency, files."""

import dataclasses
import math

import numpy as np
import pytest

import profiles
from profiles import ProfileError, VelocityProfile

D, V = 720.0, 15.4


# ---------------------------------------------------------------- Table 2 of the paper
@pytest.mark.parametrize("name, make", [("step", profiles.step), ("ramp", profiles.ramp), ("smooth", profiles.cubic)])
def test_table2_times_within_1p5_percent_and_integer_seconds(name, make):
    paper = profiles.TABLE2_TIMES[name]
    ours = make(D, V).travel_time
    assert abs(ours / paper - 1) < 0.015
    assert int(ours) == int(paper)  # 46, 55, 60 s


def test_table2_rows_keep_the_paper_and_our_times():
    rows = {r["profile"]: r for r in profiles.table2()}
    assert [rows[k]["paper_time_s"] for k in ("step", "ramp", "smooth")] == [46.1582, 55.7001, 60.2573]
    assert [int(rows[k]["travel_time_s"]) for k in ("step", "ramp", "smooth")] == [46, 55, 60]
    assert rows["step"]["travel_time_s"] == pytest.approx(46.754, abs=1e-9)  # D / vmax = 46.7532 s, on the 1 ms grid
    assert rows["ramp"]["travel_time_s"] == pytest.approx(55.707, abs=1e-9)  # D/v + v/a = 55.7063 s, on the grid
    assert rows["smooth"]["travel_time_s"] == pytest.approx(60.184, abs=1e-9)  # D/v + 1.5 v/a = 60.1834 s, on the grid
    for r in rows.values():
        assert r["difference_pct"] == pytest.approx(100 * (r["travel_time_s"] / r["paper_time_s"] - 1), rel=1e-12)
    assert math.isinf(rows["step"]["peak_accel_mps2"]) and math.isinf(rows["ramp"]["peak_jerk_mps3"])
    assert rows["ramp"]["peak_accel_mps2"] == rows["ramp"]["peak_decel_mps2"] == pytest.approx(1.72)
    assert profiles.table2(100.0, 10.0)[0]["paper_time_s"] is None  # the paper's times are for 720 m, 15.4 m/s


def test_smooth_travel_time_is_the_at_rest_arrival():
    """The cubic's speed and acceleration fall to 0 at the end of its motion (60.1834 s), its jerk
    stays at 6 v / T_f^2 to the stop: by `profiles.rest` it arrives at the first sample after it."""
    prof = profiles.cubic(D, V)
    exact = D / V + 1.5 * V / 1.72
    assert prof.meta["travel_time_exact_s"] == pytest.approx(exact, rel=1e-12)
    assert 0.0 <= prof.travel_time - exact <= prof.dt + 1e-9


def test_step_takes_exactly_distance_over_vmax():
    # The lower bound for any motion under the limit; the paper's 46.1582 s is below it.
    prof = profiles.step(D, V)
    assert prof.meta["travel_time_exact_s"] == pytest.approx(720 / 15.4, rel=1e-12)
    assert prof.travel_time == pytest.approx(720 / 15.4, abs=1e-3)
    assert 720 / 15.4 > profiles.TABLE2_TIMES["step"]


def test_text_ramp_at_3_mps2_takes_51_89_s():
    # The paper's text: "maximum acceleration of 3 m/s^2"; symmetric ramp T = D/v + v/a.
    assert profiles.ramp(D, V, accel=3.0).meta["travel_time_exact_s"] == pytest.approx(720 / 15.4 + 15.4 / 3, rel=1e-12)
    assert profiles.ramp(D, V, accel=3.0).travel_time == pytest.approx(51.89, abs=0.01)


def test_default_peak_acceleration_is_derived_from_the_ramp_time():
    implied = V / (profiles.TABLE2_TIMES["ramp"] - D / V)  # 1.7213 m/s^2
    assert profiles.PAPER_PEAK_ACCEL == pytest.approx(implied, abs=0.005)
    # The same peak acceleration then predicts the smooth time: a check, not a fit.
    predicted = D / V + 1.5 * V / profiles.PAPER_PEAK_ACCEL
    assert predicted == pytest.approx(profiles.TABLE2_TIMES["smooth"], rel=0.002)


# ---------------------------------------------------------------- closed forms
def test_ramp_asymmetric_closed_form():
    prof = profiles.ramp(D, V, accel=2.0, decel=1.0)
    assert prof.meta["travel_time_exact_s"] == pytest.approx(D / V + V / 4 + V / 2, rel=1e-12)
    assert prof.peak_accel == pytest.approx(2.0)
    assert prof.peak_decel == pytest.approx(1.0)
    assert prof.distance == pytest.approx(D, abs=1e-9)


def test_ramp_too_short_peaks_below_vmax():
    a, d, dist = 1.5, 2.5, 60.0
    prof = profiles.ramp(dist, V, accel=a, decel=d)
    vp = math.sqrt(2 * dist * a * d / (a + d))
    assert vp < V
    assert prof.meta["peak_speed_reached_mps"] == pytest.approx(vp, rel=1e-12)
    assert prof.peak_speed == pytest.approx(vp, abs=max(a, d) * prof.dt)  # apex between samples
    assert prof.meta["reaches_vmax"] is False
    assert prof.distance == pytest.approx(dist, abs=1e-9)
    assert prof.meta["travel_time_exact_s"] == pytest.approx(vp / a + vp / d, rel=1e-12)


def test_cubic_jerk_integral_closed_form():
    # v = V (3 s^2 - 2 s^3): j = 6 V / T^2 (1 - 2 s); integral of j^2 over a phase = 12 V^2 / T^3.
    prof = profiles.cubic(D, V, rise_time=10.0, fall_time=20.0, dt=1e-4)
    expected = 12 * V**2 / 10.0**3 + 12 * V**2 / 20.0**3
    assert prof.jerk_sq_integral == pytest.approx(expected, rel=1e-3)
    assert prof.peak_jerk == pytest.approx(6 * V / 10.0**2, rel=1e-9)
    assert prof.peak_accel == pytest.approx(1.5 * V / 10.0, rel=1e-6)
    assert prof.meta["travel_time_exact_s"] == pytest.approx(D / V + 15.0, rel=1e-12)


def test_cubic_short_distance_keeps_peak_accel_or_times():
    by_accel = profiles.cubic(80.0, V, peak_accel=1.0)
    vp = math.sqrt(80.0 / (0.75 * 2 / 1.0))  # D = 0.75 vp^2 (1/a_r + 1/a_f)
    assert by_accel.meta["peak_speed_reached_mps"] == pytest.approx(vp, rel=1e-12)
    assert by_accel.peak_speed == pytest.approx(vp, rel=1e-6)
    assert by_accel.peak_accel == pytest.approx(1.0, rel=1e-6)
    by_time = profiles.cubic(80.0, V, rise_time=8.0, fall_time=8.0)
    assert by_time.peak_speed == pytest.approx(80.0 / 8.0, rel=1e-6)  # D = vp (Tr + Tf) / 2
    assert by_time.meta["travel_time_exact_s"] == pytest.approx(16.0)
    for prof in (by_accel, by_time):
        assert prof.distance == pytest.approx(80.0, abs=1e-9)
        assert prof.meta["reaches_vmax"] is False


@pytest.mark.parametrize("make", [profiles.step, profiles.ramp, profiles.cubic])
def test_arrays_are_consistent(make):
    prof = make(D, V)
    dt = prof.dt
    # x is the integral of v (trapezoid, to O(dt) at the jumps), v the integral of a (ZOH).
    assert np.abs(np.diff(prof.x) - 0.5 * (prof.v[1:] + prof.v[:-1]) * dt).max() <= V * dt
    assert np.abs(np.cumsum(prof.a[:-1]) * dt - prof.v[1:]).max() < 0.01 * V
    assert prof.v.min() >= 0 and prof.v[0] == 0 and prof.v[-1] == 0
    assert prof.distance == pytest.approx(D, abs=1e-6)


def test_smoothness_decides_unbounded_measures():
    assert math.isinf(profiles.step().peak_accel) and math.isinf(profiles.step().peak_jerk)
    assert math.isfinite(profiles.ramp().peak_accel) and math.isinf(profiles.ramp().peak_jerk)
    assert math.isinf(profiles.ramp().jerk_sq_integral)
    assert math.isfinite(profiles.cubic().peak_jerk)


@pytest.mark.parametrize("kwargs, flag", [
    ({"distance": 0}, "distance"), ({"distance": -5}, "distance"), ({"vmax": float("nan")}, "vmax"),
    ({"accel": 0}, "accel"), ({"decel": -1}, "decel"), ({"dt": 0}, "dt")])
def test_ramp_rejects_bad_parameters(kwargs, flag):
    with pytest.raises(ProfileError, match=flag):
        profiles.ramp(**kwargs)


def test_cubic_rejects_bad_parameters():
    with pytest.raises(ProfileError, match="rise_time"):
        profiles.cubic(rise_time=0.0)
    with pytest.raises(ProfileError, match="not both"):
        profiles.cubic(rise_time=5.0, peak_accel=1.0)


# ---------------------------------------------------------------- the VelocityProfile object
def test_profile_is_frozen():
    prof = profiles.cubic()
    with pytest.raises(dataclasses.FrozenInstanceError):
        prof.v = prof.v  # type: ignore[misc]
    with pytest.raises(ValueError):
        prof.v[10] = 1.0


def test_from_samples_matches_the_analytic_profile():
    ref = profiles.cubic(D, V, dt=0.01)
    prof = VelocityProfile.from_samples(ref.t, ref.v, name="resampled")
    assert prof.distance == pytest.approx(D, rel=1e-5)
    assert np.abs(prof.a - ref.a).max() < 0.5 * 0.01  # O(peak jerk x dt), at the stop's kink
    assert prof.travel_time == pytest.approx(ref.travel_time, abs=0.01)


def test_from_samples_rejects_bad_input():
    with pytest.raises(ProfileError, match="strictly increasing"):
        VelocityProfile.from_samples([0, 1, 1, 2], [0, 1, 1, 0])
    with pytest.raises(ProfileError, match=">= 0"):
        VelocityProfile.from_samples([0, 1, 2], [0, -1, 0])
    with pytest.raises(ProfileError, match="NaN"):
        VelocityProfile.from_samples([0, 1, 2], [0, float("nan"), 0])


def test_at_time_and_resample():
    prof = profiles.ramp(D, V)
    s = prof.at_time(2.0)
    assert s["v"] == pytest.approx(1.72 * 2.0, rel=1e-9)
    assert s["x"] == pytest.approx(0.5 * 1.72 * 4.0, rel=1e-9)
    assert prof.at_time(1e6)["v"] == 0.0  # at rest after the stop
    coarse = prof.resample(0.01)
    assert coarse.dt == pytest.approx(0.01)
    assert coarse.travel_time == pytest.approx(prof.travel_time, abs=0.01)
    assert coarse.distance == pytest.approx(D, abs=1e-6)


def test_travel_time_is_none_when_not_at_rest():
    assert profiles.cubic().window(0.0, 20.0).travel_time is None


def test_csv_and_json_round_trip_bit_for_bit(tmp_path):
    prof = profiles.cubic(200.0, 12.0, dt=0.01)
    prof.to_csv(tmp_path / "p.csv")
    prof.to_json(tmp_path / "p.json")
    for back in (VelocityProfile.from_csv(tmp_path / "p.csv"), VelocityProfile.from_json(tmp_path / "p.json")):
        for key in "txvaj":
            assert np.array_equal(getattr(back, key), getattr(prof, key))
        assert back.name == prof.name and back.smoothness == prof.smoothness
    first = (tmp_path / "p.csv").read_bytes()
    prof.to_csv(tmp_path / "p.csv")
    assert (tmp_path / "p.csv").read_bytes() == first
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.csv", "p.json"]  # no temporary left


def test_seeded_random_profiles_keep_their_invariants():
    rng = np.random.default_rng(20170111)
    for _ in range(150):
        dist = float(rng.uniform(5.0, 2000.0))
        vmax = float(rng.uniform(2.0, 40.0))
        acc, dec = (float(x) for x in rng.uniform(0.3, 4.0, size=2))
        for prof in (profiles.ramp(dist, vmax, accel=acc, decel=dec, dt=0.01),
                     profiles.cubic(dist, vmax, peak_accel=acc, peak_decel=dec, dt=0.01)):
            assert prof.distance == pytest.approx(dist, rel=1e-9)
            assert prof.v.min() >= 0.0 and prof.peak_speed <= vmax * (1 + 1e-12)
            assert prof.peak_accel <= acc * (1 + 1e-9) and prof.peak_decel <= dec * (1 + 1e-9)
            assert abs(prof.travel_time - prof.meta["travel_time_exact_s"]) <= prof.dt + 1e-9
            assert prof.travel_time >= dist / vmax
