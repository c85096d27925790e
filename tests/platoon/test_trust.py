"""Results that stay true off the paper's scenarios: moving starts, standstill, divergence, budgets."""

import math

import numpy as np
import pytest

import platoon
import profiles
from platoon import Controller, Platoon, PlatoonError, Vehicle, simulate
from platoon.simulate import DIVERGENCE_ACCEL, MAX_TRAJECTORY_BYTES


def cruising_lead(v0: float, duration: float = 60.0, dt: float = 1e-3) -> profiles.VelocityProfile:
    t = np.arange(int(round(duration / dt)) + 1) * dt
    return profiles.VelocityProfile(t=t, x=v0 * t, v=np.full_like(t, v0), a=np.zeros_like(t), j=np.zeros_like(t),
                                    name="cruise")


@pytest.mark.parametrize("gains", ["original", "new"])
@pytest.mark.parametrize("feedforward", platoon.FEEDFORWARDS)
def test_a_convoy_behind_a_cruising_lead_starts_in_equilibrium(gains, feedforward):
    """A lead already at 25 m/s: every follower at 25 m/s, at the spacing its policy asks for,
    with zero acceleration, and it stays there (only rounding, < 1e-9 m/s^2)."""
    ctl = Controller(headway=0.6, feedforward=feedforward, **platoon.GAIN_SETS[gains])
    res = simulate(cruising_lead(25.0), Platoon.uniform(5, controller=ctl))
    assert np.abs(res.a).max() < 1e-9
    assert np.abs(res.v - 25.0).max() < 1e-9
    assert np.abs(res.spacing_error).max() < 1e-8
    assert res.gap[:, 0] == pytest.approx(10.0 + 0.6 * 25.0)  # r + h v0 (bumper to bumper)


def test_a_cruise_lead_also_starts_at_the_desired_speed():
    plat = Platoon.uniform(3, lead="cruise")
    res = simulate(cruising_lead(20.0, 30.0), plat)
    assert np.abs(res.a).max() < 1e-9 and np.abs(res.v - 20.0).max() < 1e-9


@pytest.mark.parametrize("name", ["fig18", "fig19"])
def test_a_drive_cycle_window_is_followed_as_the_whole_cycle_once_transients_settle(name):
    """US06 from 60 s to 160 s: the convoy starts in equilibrium at the lead's speed; behind the
    string-stable original gains (fig18) its followers' peaks stay within 25 % of the lead's in
    that window (they reached 11-25 m/s^2 when the convoy started at rest; the new gains of fig19
    amplify by up to 1.27, as they do over the whole cycle), and 40 s in, the response is the
    whole cycle's."""
    window = platoon.load_scenario(name, ["profile.window=[60,160]"])
    win = window.simulate()
    lead_peak = np.abs(window.profile.a).max()
    if name == "fig18":
        assert all(s["peak_abs_accel_mps2"] <= 1.25 * lead_peak for s in win.summary())
    full = platoon.load_scenario(name).simulate()
    k0, k = int(round(60 / win.dt)), int(round(40 / win.dt))
    n = win.t.size - 1
    assert np.abs(win.a[:, k:n] - full.a[:, k0 + k:k0 + n]).max() < 1e-4


def test_reversing_is_reported_and_a_brake_hold_prevents_it():
    """The paper's linear model drives the followers of fig14 backwards after the stop (min speed
    down to about -4.9 m/s); every summary says so. With ``standstill: hold`` none reverses."""
    linear = platoon.load_scenario("fig14").simulate(store=False).summary()
    assert all(s["reversed"] and s["min_speed_mps"] < -0.5 for s in linear)
    assert min(s["min_speed_mps"] for s in linear) == pytest.approx(-4.9, abs=0.1)
    held = platoon.load_scenario("fig14", ["platoon.vehicle.standstill=hold"]).simulate()
    assert not held.reversed.any() and held.v.min() >= 0.0
    assert all(s["arrival_time_s"] is not None for s in held.summary())
    # before the first stop the held convoy is the linear one
    lin = platoon.load_scenario("fig14").simulate()
    first_stop = int(np.argmax(lin.v[0] < 0))
    assert np.array_equal(held.a[:, :first_stop - 1], lin.a[:, :first_stop - 1])


def test_a_held_vehicle_releases_when_commanded_to_accelerate():
    """A stop-and-go lead (two ramps with a 20 s stop between them): the held followers rest
    during the stop and then leave again."""
    one = profiles.ramp(100, 10, accel=2.0)
    t = np.concatenate((one.t, one.t[-1] + 20.0 + one.t[1:]))
    x = np.concatenate((one.x, one.x[-1] + one.x[1:]))
    two = profiles.VelocityProfile(t=t, x=x, v=np.concatenate((one.v, one.v[1:])),
                                   a=np.concatenate((one.a, one.a[1:])), j=np.concatenate((one.j, one.j[1:])))
    two = two.resample(1e-3)
    plat = Platoon.uniform(3, vehicle=Vehicle(standstill="hold"))  # the new gains overshoot the stop
    res = simulate(two, plat)
    assert res.v.min() >= 0.0
    stop, go = (res.t > 14.0) & (res.t < 20.0), res.t > 36.0
    assert np.any(res.v[0, stop] == 0.0)  # held at rest while the lead waits
    assert np.all(res.v[:, go].max(axis=1) > 5.0)  # and every vehicle leaves again


def test_a_diverging_convoy_is_stopped_and_reported():
    """Fig. 5's string-unstable convoy (h = 0.3 s) grown to 8 vehicles: the last ones leave the
    physical bound |a| <= 100 m/s^2; each is flagged with the time, its simulation stops there,
    and no NaN or inf reaches a summary."""
    res = platoon.load_scenario("fig05", ["platoon.vehicles=8"]).simulate()
    summ = res.summary()
    assert [s["diverged"] for s in summ] == [False] * 5 + [True] * 3
    for s in summ:
        for key, value in s.items():
            assert value is None or isinstance(value, (bool, int)) or math.isfinite(value), (s["vehicle"], key)
        if s["diverged"]:
            assert s["arrival_time_s"] is None and 0 < s["diverged_at_s"] < 20
            assert s["peak_abs_accel_mps2"] <= DIVERGENCE_ACCEL
            k = int(round(s["diverged_at_s"] / res.dt))
            assert np.isnan(res.a[s["vehicle"] - 1, k:]).all() and np.isfinite(res.a[s["vehicle"] - 1, :k]).all()
    assert res.string_amplification is None  # a divergence, not an amplification
    lean = platoon.load_scenario("fig05", ["platoon.vehicles=8"]).simulate(store=False).summary()
    assert lean == summ


def test_budgets_are_checked_before_anything_is_allocated():
    ramp = profiles.ramp()
    with pytest.raises(PlatoonError, match=r"^vehicles x samples: the trajectories of 5,000 vehicles x "):
        simulate(ramp, Platoon.uniform(5000), dt=1e-3, duration=90.0)  # 5000 x 90 s at 1 ms: 14 GB
    assert 4 * 8 * 5000 * 90_001 > MAX_TRAJECTORY_BYTES
    with pytest.raises(PlatoonError, match=r"^duration / dt: .* more than the budget of 20,000,000"):
        simulate(ramp, Platoon.uniform(1), dt=1e-3, duration=1e6)
    with pytest.raises(PlatoonError, match=r"^vehicles x samples: .* vehicle-steps, more than the budget"):
        simulate(ramp, Platoon.uniform(9000), dt=1e-3, duration=15000.0, store=False)


@pytest.mark.parametrize("bad, match", [
    (lambda: Vehicle(lag=1e308), r"lag: must be > 0 and <= 100 s, got 1e\+308"),
    (lambda: Vehicle(standstill="brake"), r"standstill: must be one of linear, hold, got 'brake'"),
    (lambda: Controller(1e308, 1.0, 0.6), r"kp: must be > 0 and <= 10000 1/s\^2"),
    (lambda: Controller(1.0, 1.0, -1.0), r"headway: must be >= 0 and <= 100 s, got -1"),
    (lambda: simulate("ramp", Platoon.uniform(2)), r"profile: must be a VelocityProfile, got str"),
])
def test_parameters_out_of_range_are_refused(bad, match):
    with pytest.raises(PlatoonError, match=match):
        bad()
