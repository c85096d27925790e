"""Independent cross-check of `platoon.simulate` (issue item 7) and physical invariants.

The references (``conftest.py``) share no code with the simulator: the whole convoy as one
discrete state space built by `scipy.signal.cont2discrete` and stepped by `scipy.signal.dlsim`
(`oracle_accel`) or python-control's ``forced_response``, and per-step loops of eqs. (1)-(3)
(`step_loop`, and one written out in the test for saturation) that also cover actuator limits
and the cruise lead. The simulator's results are exactly that discrete system: differences are
rounding only (< 1e-9 m/s^2).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import cont2discrete

import profiles
from platoon import Controller, Platoon, Vehicle, simulate

SHORT_RAMP = profiles.ramp(distance=60.0, vmax=10.0, accel=3.0)
RAMP = profiles.ramp(distance=200.0, vmax=12.0, accel=2.0)


@pytest.mark.parametrize("feedforward", ["none", "filtered", "ideal"])
@pytest.mark.parametrize("gains", ["original", "new"])
def test_accelerations_match_state_space_oracle(feedforward, gains, oracle_accel):
    ctl = getattr(Controller, gains)(headway=0.6, feedforward=feedforward)
    plat = Platoon.uniform(3, controller=ctl)
    dt, duration = 1e-3, 12.0
    ours = simulate(SHORT_RAMP, plat, dt=dt, duration=duration).a
    ref = oracle_accel(SHORT_RAMP, plat, dt, duration)
    assert np.abs(ours - ref).max() < 1e-6  # issue item 7: 1e-6 m/s^2
    assert np.abs(ours - ref).max() < 1e-9  # what we actually get (rounding only)


@pytest.mark.parametrize("profile, controllers, duration", [
    (SHORT_RAMP, (Controller.original(0.6), Controller(1.0, 1.2, 0.8, "ideal"), Controller.new(0.5, "none")), 15.0),
    (RAMP, (Controller.new(0.6), Controller(1.0, 1.2, 0.8, "ideal"), Controller.original(0.5, "none")), 40.0),
], ids=["short", "40s"])
def test_heterogeneous_convoy_on_a_coarse_grid_matches_oracle(profile, controllers, duration, oracle_accel):
    """Three lags, three delays, two lengths, three controllers at 10 ms."""
    vehicles = (Vehicle(lag=0.5, delay=0.1), Vehicle(lag=0.3, delay=0.05, length=5.0), Vehicle(lag=0.8, delay=0.2))
    plat = Platoon(vehicles, controllers)
    ours = simulate(profile, plat, dt=0.01, duration=duration).a
    ref = oracle_accel(profile, plat, 0.01, duration)
    assert np.abs(ours - ref).max() < 1e-9


def test_mixed_controllers_at_1ms_match_oracle(oracle_accel):
    """Every feedforward kind and both gain sets in one convoy, against the state space at 1 ms."""
    ctls = (Controller.new(0.6, "ideal"), Controller.original(0.6, "none"), Controller(0.5, 1.0, 0.3, "filtered"),
            Controller(1.0, 1.2, 0.8, "ideal"), Controller.new(1.2, "filtered"))
    plat = Platoon((Vehicle(),) * len(ctls), ctls)
    dt, duration = 1e-3, 40.0
    ours = simulate(RAMP, plat, dt=dt, duration=duration).a
    ref = oracle_accel(RAMP, plat, dt, duration)
    assert np.abs(ours - ref).max() < 1e-9


@pytest.mark.parametrize("lead", ["virtual", "cruise"])
def test_mixed_convoy_matches_the_step_loop(lead, step_loop):
    """Cruise or virtual lead, a clipped vehicle, zero delay, two lags and every feedforward kind
    (h = 0 included) in one convoy, against the per-step loop."""
    vehicles = (Vehicle(), Vehicle(max_accel=1.2, max_decel=1.0), Vehicle(delay=0.0), Vehicle(lag=0.3, delay=0.05),
                Vehicle())
    ctls = (Controller.new(0.6), Controller.original(0.6, "none"), Controller.original(0.6, "ideal"),
            Controller(1.0, 1.2, 0.8, "filtered"), Controller.new(0.0, "filtered"))
    plat = Platoon(vehicles, ctls, lead=lead)
    res = simulate(RAMP, plat, dt=0.01)
    a, u = step_loop(res.lead, plat, 0.01)
    assert res.u[1].max() == pytest.approx(1.2) and res.u[1].min() == pytest.approx(-1.0)  # limits active
    assert np.abs(res.a - a).max() < 1e-9
    assert np.abs(res.u - u).max() < 1e-9


def test_python_control_forced_response_agrees(convoy_state_space):
    control = pytest.importorskip("control")
    plat = Platoon.uniform(2, controller=Controller.original(0.6))
    dt, duration = 0.01, 12.0
    res = simulate(SHORT_RAMP, plat, dt=dt, duration=duration)
    A, B, C, D = convoy_state_space(plat, dt)
    sys = control.ss(A, B, C, D, dt)
    lead = res.lead
    out = control.forced_response(sys, T=res.t, U=np.vstack((lead.x - lead.x[0], lead.v, lead.a)))
    assert np.abs(res.a - out.outputs).max() < 1e-9


def test_zero_delay_and_cruise_lead_match_oracle_loops(oracle_accel):
    """Zero delay against the state space; the cruise lead against a plain state-space loop."""
    dt, duration = 1e-3, 10.0
    plat = Platoon.uniform(2, vehicle=Vehicle(delay=0.0), controller=Controller.original(0.6, "ideal"))
    ours = simulate(SHORT_RAMP, plat, dt=dt, duration=duration).a
    ref = oracle_accel(SHORT_RAMP, plat, dt, duration)
    assert np.abs(ours - ref).max() < 1e-9
    # cruise lead: u1 = a_d + kc (v_d - v1) + kcd (a_d - a1), integrated by the exact ZOH plant
    cruise = Platoon.uniform(1, lead="cruise", cruise_kp=1.5, cruise_kd=0.2)
    res = simulate(SHORT_RAMP, cruise, dt=dt, duration=duration)
    Ad, Bd, *_ = cont2discrete((np.array([[0.0, 1, 0], [0, 0, 1], [0, 0, -2]]), np.array([[0.0], [0], [2]]),
                                np.eye(3), np.zeros((3, 1))), dt, method="zoh")
    s = np.zeros(3)
    hist = np.zeros(res.t.size + 100)
    a = np.empty(res.t.size)
    for k in range(res.t.size):
        a[k] = s[2]
        hist[k + 100] = res.lead.a[k] + 1.5 * (res.lead.v[k] - s[1]) + 0.2 * (res.lead.a[k] - s[2])
        s = Ad @ s + Bd[:, 0] * hist[k]
    assert np.abs(res.a[0] - a).max() < 1e-9


def test_saturation_matches_clipped_step_loop_and_respects_limits():
    veh = Vehicle(max_accel=2.0, max_decel=2.5)
    plat = Platoon.uniform(2, vehicle=veh, controller=Controller.original(0.6))
    dt, duration = 1e-3, 12.0
    res = simulate(SHORT_RAMP, plat, dt=dt, duration=duration)
    assert res.u.max() <= 2.0 + 1e-12 and res.u.min() >= -2.5 - 1e-12
    assert res.a.max() <= 2.0 + 1e-9 and res.a.min() >= -2.5 - 1e-9
    assert res.u[0].max() == pytest.approx(2.0)  # the limit is active
    # independent per-step loop with clipping, written out with this convoy's numbers
    Ad, Bd, *_ = cont2discrete((np.array([[0.0, 1, 0], [0, 0, 1], [0, 0, -2]]), np.array([[0.0], [0], [2]]),
                                np.eye(3), np.zeros((3, 1))), dt, method="zoh")
    n = res.t.size
    prev = np.column_stack((res.lead.x - res.lead.x[0], res.lead.v, res.lead.a))
    q = np.exp(-dt / 0.6)
    for i in range(2):
        s = np.zeros(3)
        w = 0.0
        hist = np.zeros(n + 100)
        states = np.empty((n, 3))
        for k in range(n):
            states[k] = s
            e = prev[k, 0] - s[0] - 0.6 * s[1]
            de = prev[k, 1] - s[1] - 0.6 * s[2]
            hist[k + 100] = min(max(4.0 * e + 2.0 * de + w, -2.5), 2.0)
            w = q * w + (1 - q) * prev[k, 2]
            s = Ad @ s + Bd[:, 0] * hist[k]
        assert np.abs(states[:, 2] - res.a[i]).max() < 1e-9
        prev = states


def test_saturated_vehicle_between_unsaturated_ones_matches_step_loop(step_loop):
    vehicles = (Vehicle(), Vehicle(max_accel=1.2, max_decel=1.5), Vehicle())
    plat = Platoon(vehicles, (Controller.original(0.6, "filtered"),) * 3)
    res = simulate(RAMP, plat, dt=0.01, duration=40.0)
    assert res.u[1].max() == pytest.approx(1.2) and res.u[1].min() == pytest.approx(-1.5)  # limits active
    a, _ = step_loop(res.lead, plat, 0.01)
    assert np.abs(res.a - a).max() < 1e-9


def test_inactive_limits_change_nothing():
    plat = Platoon.uniform(3, controller=Controller.original(0.6))
    wide = plat.with_vehicle(max_accel=50.0, max_decel=50.0)
    a = simulate(SHORT_RAMP, plat, duration=12.0).a
    b = simulate(SHORT_RAMP, wide, duration=12.0).a
    assert np.abs(a - b).max() < 1e-10


def test_long_convoy_with_underflowing_wave_front_matches_oracle(oracle_accel):
    """60 vehicles: the wave's front reaches the last ones below 1e-150 m/s^2 (towards the
    subnormal range, where the simulator sets inputs below `platoon.simulate.TINY` to zero for
    speed); the trajectories still match the state space."""
    plat = Platoon.uniform(60, controller=Controller.original(0.6))
    dt, duration = 0.01, 25.0
    res = simulate(RAMP, plat, dt=dt, duration=duration)
    first = res.a[-1][np.flatnonzero(res.a[-1])[0]]
    assert abs(first) < 1e-150  # the front is tiny far down the convoy
    ref = oracle_accel(RAMP, plat, dt, duration)
    assert np.abs(res.a - ref).max() < 1e-9


@pytest.mark.parametrize("n", [2999, 3000, 3001, 5120])
def test_horizon_edges_match_oracle_and_the_next_sample(n, oracle_accel):
    """Horizons of n samples (m = 10 samples of delay). ``a_next`` is the acceleration one step
    past the horizon: it equals the oracle's next sample and the last sample of a run one step
    longer, and the motion within the horizon does not depend on where it ends."""
    plat = Platoon.uniform(3, controller=Controller.new(0.6))
    dt = 0.01
    duration = (n - 1) * dt
    res = simulate(RAMP, plat, dt=dt, duration=duration)
    assert res.t.size == n
    ref = oracle_accel(RAMP, plat, dt, duration + dt)
    assert np.abs(res.a - ref[:, :n]).max() < 1e-9
    assert np.abs(res.a_next - ref[:, n]).max() < 1e-9
    longer = simulate(RAMP, plat, dt=dt, duration=duration + dt)
    assert np.abs(res.a_next - longer.a[:, n]).max() < 1e-12
    assert np.abs(res.x - longer.x[:, :n]).max() < 1e-9


def test_horizon_shorter_than_the_delay(oracle_accel):
    """n < m samples: nothing reaches any plant within the horizon (vehicles stay at rest)."""
    prof = profiles.VelocityProfile.from_samples(np.array([0.0, 0.01, 0.02]), np.array([0.0, 0.1, 0.0]))
    plat = Platoon.uniform(2)
    res = simulate(prof, plat, dt=0.01, duration=0.05)
    assert res.t.size == 6 and np.all(res.a == 0.0) and np.all(res.v == 0.0)
    ref = oracle_accel(prof, plat, 0.01, 0.05)
    assert np.abs(res.a - ref).max() < 1e-12


@pytest.mark.parametrize("feedforward", ["none", "filtered", "ideal"])
def test_standstill_and_cruise_gaps(feedforward):
    """Invariants: at a steady cruise the gap is r + h v; at rest again it returns to r."""
    prof = profiles.ramp(distance=1500.0, vmax=15.0, accel=1.5)
    ctl = Controller.original(0.6, feedforward)
    plat = Platoon.uniform(4, controller=ctl)
    res = simulate(prof, plat)
    cruise_end = np.searchsorted(res.t, prof.meta["travel_time_exact_s"] - 15.0 / 1.5) - 1
    assert np.allclose(res.gap[:, cruise_end], 10.0 + 0.6 * 15.0, atol=1e-6)
    assert np.allclose(res.v[:, cruise_end], 15.0, atol=1e-8)
    assert np.allclose(res.gap[:, -1], 10.0, atol=1e-4)
    assert np.allclose(res.v[:, -1], 0.0, atol=1e-5)
    assert np.allclose(res.spacing_error[:, cruise_end], 0.0, atol=1e-6)
    # initial condition: at rest at standstill spacing, front bumpers L + r apart
    assert np.allclose(res.gap[:, 0], 10.0) and np.allclose(res.x[:, 0], -20.0 * np.arange(1, 5))
