"""`platoon.response`: what `simulate` returns (shapes, accessors, the per-vehicle summary, files)."""

from __future__ import annotations

import json
import math
import zipfile

import numpy as np
import pytest

import profiles
from platoon import Controller, Platoon, Vehicle, simulate
from platoon.response import string_amplification

RAMP = profiles.ramp(distance=60.0, vmax=10.0, accel=3.0)


def test_response_shapes_accessors_and_summary():
    res = simulate(RAMP, Platoon.uniform(3, controller=Controller.original(0.6)))
    n = res.t.size
    assert res.t[0] == 0.0 and res.dt == 1e-3 and n == round(res.t[-1] / 1e-3) + 1
    assert res.t[-1] == pytest.approx(RAMP.duration + 20 + 4 * 3)  # documented default tail
    for key in ("x", "v", "a", "j", "u", "gap", "spacing_error"):
        assert getattr(res, key).shape == (3, n)
    assert res.lead.t.shape == (n,) and res.lead.x[-1] == pytest.approx(60.0)
    tr = res.vehicle(2)
    assert tr.index == 2 and np.array_equal(tr.a, res.a[1]) and np.array_equal(tr.gap, res.gap[1])
    with pytest.raises(IndexError):
        res.vehicle(0)
    np.testing.assert_allclose(res.j[:, :-1], np.diff(res.a, axis=1) / 1e-3)
    np.testing.assert_allclose(res.gap[1], res.x[0] - res.x[1] - 10.0)
    summ = res.summary()
    assert [s["vehicle"] for s in summ] == [1, 2, 3]
    assert list(summ[0]) == ["vehicle", "peak_accel_mps2", "peak_decel_mps2", "peak_abs_accel_mps2",
                             "peak_jerk_mps3", "peak_jerk_mps2_per_ms", "rms_jerk_mps3", "peak_speed_mps",
                             "min_speed_mps", "reversed", "min_gap_m", "collided", "arrival_time_s", "diverged",
                             "diverged_at_s"]
    for s, i in zip(summ, range(3)):
        assert s["peak_accel_mps2"] == pytest.approx(res.a[i].max())
        assert s["peak_decel_mps2"] == pytest.approx(-res.a[i].min())
        assert s["peak_jerk_mps3"] == pytest.approx(np.abs(res.j[i]).max())
        assert s["peak_jerk_mps2_per_ms"] == pytest.approx(s["peak_jerk_mps3"] * 1e-3)
        assert s["peak_abs_accel_mps2"] == pytest.approx(np.abs(res.a[i]).max())
        assert s["rms_jerk_mps3"] == pytest.approx(np.sqrt(np.mean(res.j[i] ** 2)))
        assert s["peak_speed_mps"] == pytest.approx(res.v[i].max())
        assert s["min_gap_m"] == pytest.approx(res.gap[i].min()) == pytest.approx(res.min_gap[i])
        assert s["collided"] is False and s["arrival_time_s"] is not None
        assert s["arrival_time_s"] > RAMP.travel_time
    json.dumps(summ)  # JSON-ready
    assert res.string_amplification == pytest.approx(summ[-1]["peak_abs_accel_mps2"] / summ[0]["peak_abs_accel_mps2"])


def test_store_false_keeps_identical_summaries_only():
    plat = Platoon.uniform(3, controller=Controller.original(0.6))
    full = simulate(RAMP, plat)
    lean = simulate(RAMP, plat, store=False)
    assert lean.summary() == full.summary()
    assert lean.x is None and not lean.stored
    np.testing.assert_array_equal(lean.min_gap, full.min_gap)
    with pytest.raises(ValueError, match="not stored"):
        lean.vehicle(1)
    with pytest.raises(ValueError, match="not stored"):
        _ = lean.gap


def test_collision_flag_and_cruise_lead():
    # no feedforward, new gains: the convoy collides on the paper's ramp
    res = simulate(profiles.ramp(accel=3.0), Platoon.uniform(5, controller=Controller.new(0.6, "none")), store=False)
    assert res.collided.any() and res.min_gap.min() < 0
    cruise = simulate(RAMP, Platoon.uniform(3, lead="cruise"))
    assert np.isnan(cruise.gap[0]).all() and cruise.summary()[0]["min_gap_m"] is None
    assert not cruise.collided[0] and np.isinf(cruise.min_gap[0])
    assert cruise.x[0, 0] == 0.0 and abs(cruise.v[0, -1]) < 1e-3
    # the cruise lead tracks speed, not position: it ends within a few metres of the stop
    assert abs(cruise.x[0, -1] - 60.0) < 2.0


def test_resampling_and_heterogeneous_lengths():
    coarse = RAMP.resample(0.01)
    res = simulate(coarse, Platoon((Vehicle(length=4.0), Vehicle(length=12.0)), (Controller.new(),) * 2), dt=1e-3)
    assert res.t.size == round(res.t[-1] / 1e-3) + 1
    # vehicle 2 starts L_1 + r_2 = 4 + 10 behind vehicle 1, vehicle 1 L_0 + r_1 = 4 + 10 behind the lead
    assert res.x[0, 0] == pytest.approx(-14.0) and res.x[1, 0] == pytest.approx(-28.0)
    assert np.allclose(res.gap[:, 0], 10.0)


def test_files_are_exact_and_reproducible(tmp_path):
    res = simulate(RAMP, Platoon.uniform(2), duration=12.0)
    res.to_npz(tmp_path / "a.npz")
    res.to_npz(tmp_path / "b.npz")
    assert (tmp_path / "a.npz").read_bytes() == (tmp_path / "b.npz").read_bytes()
    with np.load(tmp_path / "a.npz") as data:
        np.testing.assert_array_equal(data["a2_mps2"], res.a[1])
        np.testing.assert_array_equal(data["gap1_m"], res.gap[0])
        assert "time_s" in data and "lead_v_mps" in data
    assert zipfile.ZipFile(tmp_path / "a.npz").infolist()[0].date_time == (1980, 1, 1, 0, 0, 0)
    res.to_csv(tmp_path / "t.csv")
    head = (tmp_path / "t.csv").read_text().splitlines()
    assert head[0].split(",")[:5] == ["time_s", "lead_x_m", "lead_v_mps", "lead_a_mps2", "x1_m"]
    assert len(head) == res.t.size + 1
    data = np.loadtxt(tmp_path / "t.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(data[:, head[0].split(",").index("v2_mps")], res.v[1], rtol=1e-9, atol=1e-12)



def test_string_amplification_of_peaks():
    assert string_amplification(2.0, 3.0) == 1.5 and string_amplification(4.0, 1.0) == 0.25
    assert string_amplification(0.0, 0.5) == math.inf  # only the last vehicle accelerates
    assert string_amplification(0.0, 0.0) == 1.0  # neither does
    assert type(string_amplification(np.float64(2.0), np.float64(1.0))) is float


def test_summary_is_a_copy_and_vehicle_index_checks():
    res = simulate(RAMP, Platoon.uniform(2), dt=0.01)
    res.summary()[0]["vehicle"] = 99
    assert res.summary()[0]["vehicle"] == 1
    assert res.vehicle(np.int64(2)).index == 2
    for bad in (0, 3, True, 1.0):
        with pytest.raises(IndexError, match=r"vehicle: index must be an integer in 1..2"):
            res.vehicle(bad)
    with pytest.raises(ValueError, match="every: must be an integer >= 1, got 0"):
        res.columns(every=0)
    assert res.columns(every=10)["time_s"].size == -(-res.t.size // 10)


def _motion_cases():
    """(t, v, a, a_next) traces for `finish_pass`: moving to the end, a rest tail, never moving,
    one sample, jerk-only motion at the end, and a reversing vehicle."""
    rng = np.random.default_rng(11)
    n = 3000
    t = np.arange(n) * 1e-3
    a = np.cumsum(rng.standard_normal(n)) * 0.01
    v = np.cumsum(a) * 1e-3
    yield t, v, a, float(a[-1] + 0.001)
    rest = np.where(t < 2.0, 1.0, 0.0)
    yield t, v * rest, a * rest, 0.0
    yield t, np.zeros(n), np.zeros(n), 0.0
    yield t[:1], np.array([0.5]), np.array([0.2]), 0.1
    yield t, np.zeros(n), np.zeros(n), 0.5                      # only a_next's jerk moves it
    yield t, -np.abs(v) - 0.02, a, float(a[-1])


def test_finish_pass_compiled_numpy_and_python_agree_bit_for_bit(monkeypatch):
    """`finish_pass` (the finished vehicle's one pass) against its NumPy path and against the
    kernel's own Python source, and its last moving sample against `profiles.rest.last_moving`."""
    from platoon import response
    from profiles import rest

    rng = np.random.default_rng(2)
    got = []
    for t, v, a, a_next in _motion_cases():
        n = t.size
        xi, px = np.cumsum(np.abs(v)) * 1e-3, 50.0 + np.cumsum(np.abs(v) + 0.1) * 1e-3 + rng.uniform(0, 1e-3, n)
        x, gap = np.empty(n), np.empty(n)
        stats, low = response.finish_pass(t, v, a, a_next, (xi, 3.0, px, 4.5, x, gap))
        assert stats[7] == rest.last_moving(v, a, rest.grid_step(t), a_next)
        assert np.array_equal(x, xi + 3.0) and np.array_equal(gap, (px - x) - 4.5) and low == (px - x).min()
        assert response.finish_pass(t, v, a, a_next)[0] == stats  # no position: the same summary numbers
        if response._finish_kernel() is not None:
            args = (xi, 3.0, px, 4.5, v, a, np.empty(n), np.empty(n))
            assert response.finish_steps(*args) == (*stats[:7], low)
        got.append((stats, low, x.copy(), gap.copy()))
    monkeypatch.setattr(response, "_finish_kernel", lambda: None)
    for (t, v, a, a_next), (stats, low, x, gap) in zip(_motion_cases(), got):
        n = t.size
        xi, px = x - 3.0, gap + 4.5 + x
        x2, gap2 = np.empty(n), np.empty(n)
        s2, l2 = response.finish_pass(t, v, a, a_next, (x - 3.0, 3.0, (gap + 4.5) + x, 4.5, x2, gap2), np.empty(n))
        assert s2 == stats
        assert np.array_equal(x2, xi + 3.0)
        assert np.array_equal(gap2, (px - x2) - 4.5) and l2 == (px - x2).min()


def test_vehicle_summary_against_numpy_definitions():
    """The summary's one pass against the definitions: jerk extremes and r.m.s. (the squares in
    sample order differ from NumPy's pairwise mean in the last bits only), extremes of a and v,
    the arrival of `profiles.rest.arrival_time`, the reversal flag."""
    from platoon.response import vehicle_summary
    from profiles import rest

    for t, v, a, a_next in _motion_cases():
        if t.size < 2:
            continue
        s = vehicle_summary(4, t, v, a, a_next, 1.5, 1e-3)
        j = np.diff(np.r_[a, a_next]) / 1e-3
        assert s["peak_jerk_mps3"] == np.abs(j).max()
        assert s["rms_jerk_mps3"] == pytest.approx(np.sqrt(np.mean(j ** 2)), rel=1e-13)
        assert s["peak_accel_mps2"] == max(a.max(), 0.0) and s["peak_decel_mps2"] == max(-a.min(), 0.0)
        assert s["peak_speed_mps"] == v.max() and s["min_speed_mps"] == v.min()
        assert s["arrival_time_s"] == rest.arrival_time(t, v, a, a_next)
        assert s["reversed"] == bool(v.min() < -rest.REST_SPEED)
        assert s["min_gap_m"] == 1.5 and not s["collided"]
