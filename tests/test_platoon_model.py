"""`platoon.model` and `platoon.simulate` API: validation, presets, transfer functions, results."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest

import profiles
import platoon
from platoon import Controller, Platoon, PlatoonError, Vehicle, simulate
from platoon.simulate import _lag_integrals, delay_samples

RAMP = profiles.ramp(distance=60.0, vmax=10.0, accel=3.0)


def test_table1_defaults_and_gain_sets():
    v = Vehicle()
    assert (v.length, v.standstill_gap, v.lag, v.delay) == (10.0, 10.0, 0.5, 0.1)
    assert (v.max_accel, v.max_decel) == (None, None)
    o, n = Controller.original(0.3), Controller.new()
    assert (o.kp, o.kd, o.headway) == (4.0, 2.0, 0.3)
    assert (n.kp, n.kd, n.headway) == (0.1609, 0.6575, 0.6)
    assert platoon.ORIGINAL_GAINS == {"kp": 4.0, "kd": 2.0} and platoon.NEW_GAINS == {"kp": 0.1609, "kd": 0.6575}
    p = Platoon.uniform()
    assert p.n == 5 and p.lead == "virtual" and p.controllers[0] == Controller.new(0.6)


def test_validation_names_value_field_and_limit():
    with pytest.raises(PlatoonError) as exc:
        Vehicle(lag=-0.5, delay=-1.0, standstill_gap=0.0, max_accel=0.0)
    lines = str(exc.value).splitlines()
    assert lines == ["standstill_gap: must be > 0 m, got 0", "lag: must be > 0 s, got -0.5",
                     "delay: must be >= 0 s, got -1", "max_accel: must be > 0 m/s^2, got 0"]
    with pytest.raises(PlatoonError, match=r"kp: must be > 0 1/s\^2, got -1"):
        Controller(-1.0, 1.0, 0.6)
    with pytest.raises(PlatoonError, match="feedforward: must be one of none, filtered, ideal, got 'perfect'"):
        Controller(1.0, 1.0, 0.6, "perfect")
    with pytest.raises(PlatoonError, match="headway: must be > 0 s with feedforward ideal"):
        Controller(1.0, 1.0, 0.0, "ideal")
    with pytest.raises(PlatoonError, match="must be a number >= 0 1/s, got 'x'"):
        Controller(1.0, "x", 0.6)
    with pytest.raises(PlatoonError, match="vehicles: must hold at least 1 vehicle, got 0"):
        Platoon((), ())
    with pytest.raises(PlatoonError, match=r"controllers: must hold one controller per vehicle \(2\), got 1"):
        Platoon((Vehicle(), Vehicle()), (Controller.new(),))
    with pytest.raises(PlatoonError, match="vehicles: must be an integer >= 1, got 0"):
        Platoon.uniform(0)
    with pytest.raises(PlatoonError, match="lead: must be one of virtual, cruise"):
        Platoon.uniform(2, lead="boss")


def test_simulate_input_errors():
    plat = Platoon.uniform(2)
    with pytest.raises(PlatoonError, match=r"vehicle 1: delay: 0.1 s is not a whole number of steps dt = 0.003 s"):
        simulate(RAMP, plat, dt=0.003)
    with pytest.raises(PlatoonError, match="duration: must be >= the profile's duration"):
        simulate(RAMP, plat, duration=1.0)
    with pytest.raises(PlatoonError, match="dt: must be a finite number > 0 s"):
        simulate(RAMP, plat, dt=0.0)
    assert delay_samples(0.1, 1e-3) == 100 and delay_samples(0.1, 0.01) == 10


def _exact_tail(c: float, start: int) -> float:
    """sum_{n >= start} (-1)^n c^n / n! in exact rational arithmetic (no cancellation)."""
    from fractions import Fraction

    x, total, term = Fraction(c), Fraction(0), Fraction(1)
    for n in range(1, start + 1):
        term *= -x / n  # term = (-x)^start / start!
    for n in range(start, start + 60):
        total += term
        term *= -x / (n + 1)
    return float(total)


def test_lag_integrals_match_closed_forms():
    # 1 - e^-c, c - 1 + e^-c and c^2/2 - c + 1 - e^-c are -(tails of the series of e^-c) from
    # n = 1, 2 and 3: summed exactly, they are references free of the cancellation at small c.
    for c in (1e-4, 2e-3, 0.3, 0.99, 1.0, 3.0):
        e1, e2, e3 = _lag_integrals(c)
        assert e1 == pytest.approx(-_exact_tail(c, 1), rel=1e-13, abs=0)
        assert e2 == pytest.approx(_exact_tail(c, 2), rel=1e-12, abs=0)
        assert e3 == pytest.approx(-_exact_tail(c, 3), rel=1e-10, abs=0)
        assert e2 > 0 and e3 > 0


def test_ideal_feedforward_without_delay_gives_gamma_one_over_h():
    """F = (tau s + 1)/(h s + 1) inverts H G s^2 without its delay: then Gamma = 1 / (1 + h s)."""
    s = 1j * np.logspace(-2, 2, 50)
    veh = Vehicle(delay=0.0)
    ctl = Controller(4.0, 2.0, 0.6, "ideal")
    np.testing.assert_allclose(platoon.string_transfer(s, veh, ctl), 1 / (1 + 0.6 * s), rtol=1e-12)
    assert np.all(np.abs(platoon.string_transfer(s, Vehicle(), ctl)) > 0)


def test_string_transfer_predicts_simulated_amplification():
    """Peak |Gamma| > 1 at h 0.3 (original gains, filtered): the simulated peaks grow; at h 0.6
    with the ideal feedforward sup |Gamma| <= 1 and they do not."""
    w = np.logspace(-2, 1.5, 2000)
    unstable = Controller.original(0.3, "filtered")
    stable = Controller.original(0.6, "ideal")
    assert np.abs(platoon.string_transfer(1j * w, Vehicle(), unstable)).max() > 1.2
    assert np.abs(platoon.string_transfer(1j * w, Vehicle(), stable)).max() <= 1.0 + 1e-9
    cubic = profiles.cubic(distance=300.0, vmax=15.0)
    grow = simulate(cubic, Platoon.uniform(6, controller=unstable), store=False)
    calm = simulate(cubic, Platoon.uniform(6, controller=stable), store=False)
    pg = [s["peak_abs_accel_mps2"] for s in grow.summary()]
    pc = [s["peak_abs_accel_mps2"] for s in calm.summary()]
    assert np.all(np.diff(pg) > 0) and np.all(np.diff(pc) <= 1e-9)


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
    for s, i in zip(summ, range(3)):
        assert s["peak_accel_mps2"] == pytest.approx(res.a[i].max())
        assert s["peak_decel_mps2"] == pytest.approx(-res.a[i].min())
        assert s["peak_jerk_mps3"] == pytest.approx(np.abs(res.j[i]).max())
        assert s["peak_jerk_per_ms"] == pytest.approx(s["peak_jerk_mps3"] * 1e-3)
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
