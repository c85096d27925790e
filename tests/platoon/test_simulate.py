"""`platoon.simulate`: its arguments, the lead on the grid, summaries against direct NumPy measures,
inputs of any layout and parameters of any real type. The trajectories themselves are checked
against independent references in ``test_crosscheck.py``."""

from __future__ import annotations

import importlib

import numpy as np
import pytest

import profiles
from platoon import Controller, Platoon, PlatoonError, Vehicle, simulate
from platoon.simulate import lead_on_grid
from profiles.rest import REST_ACCEL, REST_SPEED, arrival_time

sim = importlib.import_module("platoon.simulate")

RAMP = profiles.ramp(distance=200.0, vmax=12.0, accel=2.0)
SHORT_RAMP = profiles.ramp(distance=60.0, vmax=10.0, accel=3.0)

SUMMARY_KEYS = ["vehicle", "peak_accel_mps2", "peak_decel_mps2", "peak_abs_accel_mps2", "peak_jerk_mps3",
                "peak_jerk_mps2_per_ms", "rms_jerk_mps3", "peak_speed_mps", "min_speed_mps", "reversed", "min_gap_m",
                "collided", "arrival_time_s", "diverged", "diverged_at_s"]


def test_input_errors_name_the_argument():
    plat = Platoon.uniform(2)
    with pytest.raises(PlatoonError, match=r"^profile: must be a VelocityProfile, got str$"):
        simulate("ramp", plat)
    with pytest.raises(PlatoonError, match=r"^platoon: must be a Platoon, got str$"):
        simulate(SHORT_RAMP, "uniform")
    with pytest.raises(PlatoonError, match=r"^platoon: must be a Platoon, got Vehicle$"):
        simulate(SHORT_RAMP, Vehicle())
    with pytest.raises(PlatoonError, match=r"vehicle 1: delay: 0.1 s is not a whole number of steps dt = 0.003 s"):
        simulate(SHORT_RAMP, plat, dt=0.003)
    with pytest.raises(PlatoonError, match="duration: must be >= the profile's duration"):
        simulate(SHORT_RAMP, plat, duration=1.0)
    with pytest.raises(PlatoonError, match="dt: must be a finite number > 0 s"):
        simulate(SHORT_RAMP, plat, dt=0.0)
    with pytest.raises(PlatoonError, match="dt: must be a finite number > 0 s, got True"):
        simulate(SHORT_RAMP, plat, dt=True)
    with pytest.raises(PlatoonError, match="duration: must be a finite number of seconds, got nan"):
        simulate(SHORT_RAMP, plat, duration=float("nan"))


def test_default_duration_adds_the_settling_tail_only_to_a_profile_at_rest():
    plat = Platoon.uniform(3)
    assert sim.default_duration(SHORT_RAMP, plat) == SHORT_RAMP.duration + sim.TAIL_BASE + 3 * sim.TAIL_PER_VEHICLE
    window = profiles.cycles.load("us06", 0.01).window(0, 30)  # ends moving
    assert window.travel_time is None and sim.default_duration(window, plat) == window.duration


def test_unstored_summaries_equal_stored_and_direct_measures():
    plat = Platoon.uniform(4, controller=Controller.new(0.6))
    full = simulate(RAMP, plat, dt=1e-3)
    lean = simulate(RAMP, plat, dt=1e-3, store=False)
    assert full.summary() == lean.summary()
    assert np.array_equal(full.min_gap, lean.min_gap)
    for i, s in enumerate(full.summary()):
        assert list(s) == SUMMARY_KEYS and s["vehicle"] == i + 1
        a, v, j, gap = full.a[i], full.v[i], full.j[i], full.gap[i]
        assert s["min_gap_m"] == pytest.approx(gap.min(), abs=1e-9)
        assert s["peak_accel_mps2"] == a.max() and s["peak_decel_mps2"] == -a.min()
        assert s["peak_abs_accel_mps2"] == np.abs(a).max()
        assert s["peak_speed_mps"] == v.max()
        assert s["peak_jerk_mps3"] == pytest.approx(np.abs(j).max(), rel=1e-12)
        assert s["peak_jerk_mps2_per_ms"] == pytest.approx(s["peak_jerk_mps3"] * 1e-3, rel=1e-15)
        assert s["rms_jerk_mps3"] == pytest.approx(np.sqrt(np.mean(j ** 2)), rel=1e-9)
        assert s["collided"] is False
        # arrival: the one definition of `profiles.rest` (at rest from there to the end). This test
        # used simulate's old speed-only threshold (|v| <= 1e-2 m/s); with |a| <= 1e-2 m/s^2 as well,
        # vehicles 2 and 3 arrive later: 39.146 s (was 39.121 s) and 39.852 s (was 39.079 s).
        arrival = s["arrival_time_s"]
        assert arrival is not None and arrival == arrival_time(full.t, v, a)  # the tail brings it to rest
        assert RAMP.travel_time < arrival < full.t[-1]
        after = full.t >= arrival
        assert np.abs(v[after]).max() <= REST_SPEED and np.abs(a[after]).max() <= REST_ACCEL


def test_lead_on_grid_shares_an_aligned_profile_and_extends_a_short_one():
    p = profiles.ramp(distance=100.0, vmax=10.0, accel=2.0)
    assert lead_on_grid(p, 1e-3, p.duration) is p
    longer = lead_on_grid(p, 1e-3, p.duration + 2.0)
    assert longer.n_samples == p.n_samples + 2000
    assert np.array_equal(longer.t, np.arange(longer.n_samples) * 1e-3)
    assert np.all(longer.v[p.n_samples:] == p.v[-1])
    assert np.all(longer.a[p.n_samples:] == 0.0) and np.all(longer.j[p.n_samples:] == 0.0)
    coarse = lead_on_grid(p, 0.01, p.duration + 1.0)  # resampled to dt
    assert np.array_equal(coarse.t, np.arange(coarse.n_samples) * 0.01)


def test_lead_on_grid_cache_is_per_profile_object():
    p = profiles.ramp(distance=100.0, vmax=10.0, accel=2.0)
    q = profiles.ramp(distance=120.0, vmax=10.0, accel=2.0)
    lp = lead_on_grid(p, 1e-3, 30.0)
    assert lead_on_grid(p, 1e-3, 30.0) is lp  # repeated simulations of one profile share it
    lq = lead_on_grid(q, 1e-3, 30.0)
    assert lq.x[-1] == pytest.approx(q.x[-1]) and lp.x[-1] == pytest.approx(p.x[-1])
    assert lead_on_grid(p, 1e-3, 31.0).n_samples == 31001
    assert simulate(p, Platoon.uniform(2), dt=1e-3, duration=30.0).lead is lp


def test_inputs_the_compiled_recursion_cannot_take_are_copied():
    """Internal on purpose: read-only arrays (every profile's) are passed as they are, other
    layouts and types converted to C-contiguous float64."""
    ro = np.arange(6.0)
    ro.setflags(write=False)
    assert sim._contiguous(ro) is ro
    for arr in (np.arange(12.0)[::2], np.arange(6, dtype=np.float32)):
        c = sim._contiguous(arr)
        assert c.dtype == np.float64 and c.flags.c_contiguous and np.array_equal(c, arr)


def test_read_only_profile_arrays_are_not_written():
    prof = profiles.ramp(distance=100.0, vmax=10.0, accel=2.0)
    assert not prof.x.flags.writeable and not prof.a.flags.writeable
    before = prof.x.copy(), prof.v.copy(), prof.a.copy()
    simulate(prof, Platoon.uniform(2), dt=1e-3, duration=prof.duration)  # the lead is the profile itself
    assert all(np.array_equal(b, getattr(prof, k)) for b, k in zip(before, "xva"))


def test_parameters_of_any_real_type_reach_the_recursion():
    """Validation admits any real number type (np.longdouble crashed the compiled signature once);
    the result is that of the same numbers as floats (long double arithmetic in the coefficients
    may differ in the last bits)."""
    odd = Platoon.uniform(2, controller=Controller(np.longdouble(4), np.int64(2), np.longdouble(0.6)),
                          vehicle=Vehicle(max_accel=np.longdouble(1.5), max_decel=np.int64(3), lag=np.longdouble(0.5),
                                          delay=np.longdouble(0.1)))
    plain = Platoon.uniform(2, controller=Controller(4.0, 2.0, 0.6), vehicle=Vehicle(max_accel=1.5, max_decel=3.0))
    a = simulate(RAMP, odd, dt=np.float64(0.01))
    b = simulate(RAMP, plain, dt=0.01)
    assert a.u.max() == pytest.approx(1.5) and a.u.min() == pytest.approx(-3.0)  # the limits are active
    assert np.abs(a.a - b.a).max() < 1e-12


def test_float32_parameters_give_the_float64_system():
    """lag = np.float32(0.5) and headway = np.float32(0.5) are the exact numbers 0.5, so the
    simulated system should be that of 0.5 as a float."""
    f32 = Platoon.uniform(2, vehicle=Vehicle(lag=np.float32(0.5)), controller=Controller(4.0, 2.0, np.float32(0.5)))
    f64 = Platoon.uniform(2, vehicle=Vehicle(lag=0.5), controller=Controller(4.0, 2.0, 0.5))
    assert np.abs(simulate(RAMP, f32, dt=0.01).a - simulate(RAMP, f64, dt=0.01).a).max() < 1e-12


def test_on_vehicle_sees_each_finished_vehicle_in_order():
    """simulate(on_vehicle=f): f gets every vehicle's samples once, in order, with the gap that
    ConvoyResponse.gap computes, and its results become vehicle_results."""
    plat = Platoon.uniform(3)
    seen = []

    def grab(s):
        k = s.valid
        seen.append(s.index)
        return (s.v[:k].copy(), s.a[:k].copy(), None if s.gap is None else s.gap[:k].copy(), s.dt, s.lead.t.size)

    stored = simulate(RAMP, plat, dt=0.01)
    for store in (True, False):
        resp = simulate(RAMP, plat, dt=0.01, store=store, on_vehicle=grab)
        assert [r[3] for r in resp.vehicle_results] == [0.01] * 3
        for i, (v, a, gap, _, n) in enumerate(resp.vehicle_results):
            assert n == stored.t.size
            assert np.array_equal(v, stored.v[i]) and np.array_equal(a, stored.a[i])
            assert np.array_equal(gap, stored.gap[i])
    assert seen == [1, 2, 3, 1, 2, 3]
    assert simulate(RAMP, plat, dt=0.01).vehicle_results is None


def _edge_cases():
    """Convoys at the edges of the finish pass: a divergence (valid < n), a collision, a
    reversing overshoot, a brake hold, a cruise lead without predecessor, a moving start (a
    drive-cycle window), a coarse grid."""
    import platoon

    yield platoon.load_scenario("fig05", ["platoon.vehicles=7"]).profile, \
        platoon.load_scenario("fig05", ["platoon.vehicles=7"]).platoon, 1e-3
    yield profiles.ramp(accel=3.0), Platoon.uniform(4, controller=Controller.new(0.6, "none")), 1e-3
    yield SHORT_RAMP, Platoon.uniform(3, controller=Controller(kp=4.0, kd=0.4, headway=0.3)), 1e-3
    yield SHORT_RAMP, Platoon.uniform(3, vehicle=Vehicle(standstill="hold"),
                                      controller=Controller(kp=4.0, kd=0.4, headway=0.3)), 1e-3
    yield SHORT_RAMP, Platoon.uniform(3, lead="cruise"), 1e-3
    yield profiles.cycles.load("us06", 0.01).window(20, 60), Platoon.uniform(3), 0.01
    yield RAMP, Platoon.uniform(3, controller=Controller.new(0.6)), 0.02


@pytest.mark.parametrize("threads", ["1", "2"])
def test_summaries_stored_unstored_and_of_the_trajectories_agree_bit_for_bit(monkeypatch, threads):
    """The simulator's finish pass, with trajectories kept or not, on one thread or two, is
    `vehicle_summary` of the stored trajectories to the bit, and its min gap the stored gap's."""
    from platoon.response import vehicle_summary

    monkeypatch.setenv("PLATOON_THREADS", threads)
    seen = set()
    for profile, plat, dt in _edge_cases():
        full = simulate(profile, plat, dt=dt)
        lean = simulate(profile, plat, dt=dt, store=False)
        assert [_hex(s) for s in full.summary()] == [_hex(s) for s in lean.summary()]
        assert np.array_equal(full.min_gap, lean.min_gap)
        for i, s in enumerate(full.summary()):
            k = full.t.size if not s["diverged"] else int(np.searchsorted(full.t, s["diverged_at_s"] - 1e-12))
            a, v = full.a[i, :k], full.v[i, :k]
            gap = full.gap[i, :k]
            min_gap = None if np.isnan(gap).all() else float(gap.min())
            a_next = full.a_next[i] if k == full.t.size else (a[-1] if k else 0.0)
            ref = vehicle_summary(i + 1, full.t[:k], v, a, a_next, min_gap, dt,
                                  diverged_at=s["diverged_at_s"])
            assert _hex(ref) == _hex(s), (i, s)
            seen |= {key for key in ("diverged", "collided", "reversed") if s[key]}
    assert seen == {"diverged", "collided", "reversed"}


def _hex(d):
    return {k: v.hex() if isinstance(v, float) else v for k, v in d.items()}
