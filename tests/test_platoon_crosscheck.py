"""Independent cross-check of `platoon.simulate` (issue item 7) and physical invariants.

The oracle builds the whole interconnected convoy as ONE discrete-time LTI state space: each
vehicle's continuous plant (x, v, a) and feedforward filter discretised by
`scipy.signal.cont2discrete` (matrix exponential, zero-order hold), the delay as a chain of m
unit-delay states, the sampled controller u = kP e + kD de/dt + f written out from the paper's
eqs. (2)-(3), all vehicles stacked, and `scipy.signal.dlsim` stepping it. It shares no code with
the simulator (which uses series-expanded ZOH coefficients and block maps).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import cont2discrete, dlsim

import profiles
import platoon
from platoon import Controller, Platoon, Vehicle, simulate


def convoy_state_space(plat: Platoon, dt: float):
    """(A, B, C, D) of the sampled convoy; input (x0 - x0(0), v0, a0) of the virtual lead,
    output the accelerations a_1..a_N. Per vehicle the state is (xi, v, a, w, d_1..d_m)."""
    N = plat.n
    sizes, offs = [], []
    for veh in plat.vehicles:
        m = int(round(veh.delay / dt))
        offs.append(sum(sizes))
        sizes.append(4 + m)
    nx = sum(sizes)
    A = np.zeros((nx, nx))
    B = np.zeros((nx, 3))
    C = np.zeros((N, nx))
    for i, (veh, ctl) in enumerate(zip(plat.vehicles, plat.controllers)):
        o = offs[i]
        m = sizes[i] - 4
        tau, h = veh.lag, ctl.headway
        Ac = np.array([[0.0, 1, 0], [0, 0, 1], [0, 0, -1 / tau]])
        Bc = np.array([[0.0], [0], [1 / tau]])
        Ad, Bd, *_ = cont2discrete((Ac, Bc, np.eye(3), np.zeros((3, 1))), dt, method="zoh")
        Af, Bf, *_ = cont2discrete((np.array([[-1 / h]]), np.array([[1 / h]]), np.eye(1), np.zeros((1, 1))), dt,
                                   method="zoh")
        # predecessor's (xi, v, a) as a row selector: lead input or the previous vehicle's state
        def pred(row_state, row_input, coef, col):
            if i == 0:
                row_input[col] += coef
            else:
                row_state[offs[i - 1] + col] += coef
        # u = kp (xi_p - xi - h v) + kd (v_p - v - h a) + f
        us = np.zeros(nx)
        ui = np.zeros(3)
        pred(us, ui, ctl.kp, 0)
        pred(us, ui, ctl.kd, 1)
        us[o + 0] -= ctl.kp
        us[o + 1] -= ctl.kp * h + ctl.kd
        us[o + 2] -= ctl.kd * h
        if ctl.feedforward == "filtered":
            us[o + 3] += 1.0
        elif ctl.feedforward == "ideal":
            us[o + 3] += 1.0 - tau / h
            pred(us, ui, tau / h, 2)
        # plant driven by the oldest delay state (or u itself when m = 0)
        if m:
            A[o:o + 3, o:o + 3] = Ad
            A[o:o + 3, o + 4 + m - 1] += Bd[:, 0]
            A[o + 4, :] = us
            B[o + 4, :] = ui
            for k in range(1, m):
                A[o + 4 + k, o + 4 + k - 1] = 1.0
        else:
            A[o:o + 3, :] += np.outer(Bd[:, 0], us)
            A[o:o + 3, o:o + 3] += Ad
            B[o:o + 3, :] += np.outer(Bd[:, 0], ui)
        # filter w+ = Af w + Bf a_pred
        A[o + 3, o + 3] = Af[0, 0]
        pred(A[o + 3], B[o + 3], Bf[0, 0], 2)
        C[i, o + 2] = 1.0
    return A, B, C, np.zeros((N, 3))


def oracle_accel(profile, plat: Platoon, dt: float, duration: float) -> np.ndarray:
    lead = platoon.simulate(profile, plat, dt=dt, duration=duration, store=True).lead
    A, B, C, D = convoy_state_space(plat, dt)
    u = np.column_stack((lead.x - lead.x[0], lead.v, lead.a))
    _, y, _ = dlsim((A, B, C, D, dt), u)
    return y.T


SHORT_RAMP = profiles.ramp(distance=60.0, vmax=10.0, accel=3.0)


@pytest.fixture(params=["compiled", "numpy"])
def backend(request):
    """Every check runs on both of `simulate`'s backends: the compiled recursion and the block scheme."""
    return request.param


@pytest.mark.parametrize("feedforward", ["none", "filtered", "ideal"])
@pytest.mark.parametrize("gains", ["original", "new"])
def test_accelerations_match_state_space_oracle(feedforward, gains, backend):
    ctl = getattr(Controller, gains)(headway=0.6, feedforward=feedforward)
    plat = Platoon.uniform(3, controller=ctl)
    dt, duration = 1e-3, 12.0
    ours = simulate(SHORT_RAMP, plat, dt=dt, duration=duration, backend=backend).a
    ref = oracle_accel(SHORT_RAMP, plat, dt, duration)
    assert np.abs(ours - ref).max() < 1e-6  # issue item 7: 1e-6 m/s^2
    assert np.abs(ours - ref).max() < 1e-9  # what we actually get (rounding only)


def test_heterogeneous_convoy_and_coarse_grid_match_oracle(backend):
    vehicles = (Vehicle(lag=0.5, delay=0.1), Vehicle(lag=0.3, delay=0.05, length=5.0), Vehicle(lag=0.8, delay=0.2))
    ctls = (Controller.original(0.6), Controller(1.0, 1.2, 0.8, "ideal"), Controller.new(0.5, "none"))
    plat = Platoon(vehicles, ctls)
    ours = simulate(SHORT_RAMP, plat, dt=0.01, duration=15.0, backend=backend).a
    ref = oracle_accel(SHORT_RAMP, plat, 0.01, 15.0)
    assert np.abs(ours - ref).max() < 1e-9


def test_python_control_forced_response_agrees(backend):
    control = pytest.importorskip("control")
    plat = Platoon.uniform(2, controller=Controller.original(0.6))
    dt, duration = 0.01, 12.0
    res = simulate(SHORT_RAMP, plat, dt=dt, duration=duration, backend=backend)
    A, B, C, D = convoy_state_space(plat, dt)
    sys = control.ss(A, B, C, D, dt)
    lead = res.lead
    out = control.forced_response(sys, T=res.t, U=np.vstack((lead.x - lead.x[0], lead.v, lead.a)))
    assert np.abs(res.a - out.outputs).max() < 1e-9


def test_zero_delay_and_cruise_lead_match_oracle_loops(backend):
    """Zero delay (the per-step path) and the cruise lead against a plain state-space loop."""
    dt, duration = 1e-3, 10.0
    plat = Platoon.uniform(2, vehicle=Vehicle(delay=0.0), controller=Controller.original(0.6, "ideal"))
    ours = simulate(SHORT_RAMP, plat, dt=dt, duration=duration, backend=backend).a
    ref = oracle_accel(SHORT_RAMP, plat, dt, duration)
    assert np.abs(ours - ref).max() < 1e-9
    # cruise lead: u1 = a_d + kc (v_d - v1) + kcd (a_d - a1), integrated by the exact ZOH plant
    cruise = Platoon.uniform(1, lead="cruise", cruise_kp=1.5, cruise_kd=0.2)
    res = simulate(SHORT_RAMP, cruise, dt=dt, duration=duration, backend=backend)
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


def test_saturation_matches_clipped_step_loop_and_respects_limits(backend):
    veh = Vehicle(max_accel=2.0, max_decel=2.5)
    plat = Platoon.uniform(2, vehicle=veh, controller=Controller.original(0.6))
    dt, duration = 1e-3, 12.0
    res = simulate(SHORT_RAMP, plat, dt=dt, duration=duration, backend=backend)
    assert res.u.max() <= 2.0 + 1e-12 and res.u.min() >= -2.5 - 1e-12
    assert res.a.max() <= 2.0 + 1e-9 and res.a.min() >= -2.5 - 1e-9
    assert res.u[0].max() == pytest.approx(2.0)  # the limit is active
    # independent per-step loop with clipping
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


def test_inactive_limits_change_nothing(backend):
    plat = Platoon.uniform(3, controller=Controller.original(0.6))
    wide = plat.with_vehicle(max_accel=50.0, max_decel=50.0)
    a = simulate(SHORT_RAMP, plat, duration=12.0, backend=backend).a
    b = simulate(SHORT_RAMP, wide, duration=12.0, backend=backend).a
    assert np.abs(a - b).max() < 1e-10


@pytest.mark.parametrize("feedforward", ["none", "filtered", "ideal"])
def test_standstill_and_cruise_gaps(feedforward, backend):
    """Invariants: at a steady cruise the gap is r + h v; at rest again it returns to r."""
    prof = profiles.ramp(distance=1500.0, vmax=15.0, accel=1.5)
    ctl = Controller.original(0.6, feedforward)
    plat = Platoon.uniform(4, controller=ctl)
    res = simulate(prof, plat, backend=backend)
    cruise_end = np.searchsorted(res.t, prof.meta["travel_time_exact_s"] - 15.0 / 1.5) - 1
    assert np.allclose(res.gap[:, cruise_end], 10.0 + 0.6 * 15.0, atol=1e-6)
    assert np.allclose(res.v[:, cruise_end], 15.0, atol=1e-8)
    assert np.allclose(res.gap[:, -1], 10.0, atol=1e-4)
    assert np.allclose(res.v[:, -1], 0.0, atol=1e-5)
    assert np.allclose(res.spacing_error[:, cruise_end], 0.0, atol=1e-6)
    # initial condition: at rest at standstill spacing, front bumpers L + r apart
    assert np.allclose(res.gap[:, 0], 10.0) and np.allclose(res.x[:, 0], -20.0 * np.arange(1, 5))
