"""Independent references for the convoy simulator, shared by the tests of ``tests/platoon``.

Both are written from the paper's eqs. (1)-(3) and share no code with `platoon.simulate`:

* `convoy_state_space`: the whole interconnected convoy as ONE discrete-time LTI state space, each
  vehicle's continuous plant (xi, v, a) and feedforward filter discretised by
  `scipy.signal.cont2discrete` (matrix exponential, zero-order hold), the delay as a chain of m
  unit-delay states, the sampled controller u = kP e + kD de/dt + f written out, all vehicles
  stacked; `oracle_accel` steps it with `scipy.signal.dlsim` (the benchmark steps it with
  python-control's ``forced_response``).
* `step_loop`: a per-step loop over samples and vehicles with the same ``cont2discrete`` plant,
  which also covers what a linear state space cannot: actuator limits (the command clipped as it
  is formed) and the cruise lead.

Test modules do not import each other (``--import-mode=importlib``): they take these through the
fixtures of the same names. ``benchmarks/bench_simulate.py`` loads this file by its path.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import cont2discrete, dlsim

import platoon as _platoon
from platoon import Platoon


def _plant(lag: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(Ad, Bd) of (xi, v, a) under a held input u, a' = (u - a) / lag, by cont2discrete."""
    Ac = np.array([[0.0, 1, 0], [0, 0, 1], [0, 0, -1 / lag]])
    Bc = np.array([[0.0], [0], [1 / lag]])
    Ad, Bd, *_ = cont2discrete((Ac, Bc, np.eye(3), np.zeros((3, 1))), dt, method="zoh")
    return Ad, Bd[:, 0]


def convoy_state_space(plat: Platoon, dt: float):
    """(A, B, C, D) of the sampled convoy with a virtual lead and no actuator limits; input
    (x0 - x0(0), v0, a0) of the lead, output the accelerations a_1..a_N. Per vehicle the state is
    (xi, v, a, w, d_1..d_m): displacement from its start, speed, acceleration, feedforward filter
    state and the delay line."""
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
        Ad, Bd = _plant(tau, dt)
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
            A[o:o + 3, o + 4 + m - 1] += Bd
            A[o + 4, :] = us
            B[o + 4, :] = ui
            for k in range(1, m):
                A[o + 4 + k, o + 4 + k - 1] = 1.0
        else:
            A[o:o + 3, :] += np.outer(Bd, us)
            A[o:o + 3, o:o + 3] += Ad
            B[o:o + 3, :] += np.outer(Bd, ui)
        # filter w+ = Af w + Bf a_pred
        A[o + 3, o + 3] = Af[0, 0]
        pred(A[o + 3], B[o + 3], Bf[0, 0], 2)
        C[i, o + 2] = 1.0
    return A, B, C, np.zeros((N, 3))


def oracle_accel(profile, plat: Platoon, dt: float, duration: float) -> np.ndarray:
    """Accelerations (vehicles, samples) of the convoy state space stepped by `scipy.signal.dlsim`,
    driven by the lead on the simulator's grid (the lead only: nothing else of the run is used)."""
    lead = _platoon.simulate(profile, plat, dt=dt, duration=duration, store=True).lead
    A, B, C, D = convoy_state_space(plat, dt)
    u = np.column_stack((lead.x - lead.x[0], lead.v, lead.a))
    _, y, _ = dlsim((A, B, C, D, dt), u)
    return y.T


def step_loop(lead, plat: Platoon, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(a, u), each (vehicles, samples), of a per-step loop of eqs. (1)-(3) over the lead's grid.

    Follower: u = clip(kP e + kD de/dt + f, -max_decel, max_accel) with e = xi_p - xi - h v and
    de/dt = v_p - v - h a (the standstill spacing absorbed in xi, each vehicle starting at it), f
    from the feedforward (none: 0; h = 0: a_p; filtered: w; ideal: tau/h a_p + (1 - tau/h) w, w the
    ZOH of 1 / (h s + 1) of a_p). Cruise lead: u = a_d + kcP (v_d - v) + kcD (a_d - a). The plant
    moves under u delayed by m = delay / dt samples through the exact ZOH of `cont2discrete`.
    """
    n = lead.t.size
    prev = np.column_stack((lead.x - lead.x[0], lead.v, lead.a))
    accel, command = [], []
    for i, (veh, ctl) in enumerate(zip(plat.vehicles, plat.controllers)):
        Ad, Bd = _plant(veh.lag, dt)
        m = int(round(veh.delay / dt))
        lo = -veh.max_decel if veh.max_decel is not None else -math.inf
        hi = veh.max_accel if veh.max_accel is not None else math.inf
        cruise = i == 0 and plat.lead == "cruise"
        h, tau = ctl.headway, veh.lag
        q = math.exp(-dt / h) if h > 0 else 0.0
        s, w = np.zeros(3), 0.0
        hist = np.zeros(n + m)
        states = np.empty((n, 3))
        for k in range(n):
            states[k] = s
            p_xi, p_v, p_a = prev[k]
            if cruise:
                u = p_a + plat.cruise_kp * (p_v - s[1]) + plat.cruise_kd * (p_a - s[2])
            else:
                if ctl.feedforward == "none":
                    f = 0.0
                elif h == 0:
                    f = p_a
                elif ctl.feedforward == "filtered":
                    f = w
                else:
                    f = tau / h * p_a + (1 - tau / h) * w
                u = ctl.kp * (p_xi - s[0] - h * s[1]) + ctl.kd * (p_v - s[1] - h * s[2]) + f
            hist[k + m] = min(max(u, lo), hi)
            w = q * w + (1 - q) * p_a
            s = Ad @ s + Bd * hist[k]
        accel.append(states[:, 2].copy())
        command.append(hist[m:].copy())
        prev = states
    return np.array(accel), np.array(command)


@pytest.fixture(name="convoy_state_space")
def _convoy_state_space_fixture():
    """`convoy_state_space` (module notes)."""
    return convoy_state_space


@pytest.fixture(name="oracle_accel")
def _oracle_accel_fixture():
    """`oracle_accel` (module notes)."""
    return oracle_accel


@pytest.fixture(name="step_loop")
def _step_loop_fixture():
    """`step_loop` (module notes)."""
    return step_loop


def _fields(res) -> list:
    return [res.x, res.v, res.a, res.u, res.a_next, res.min_gap] + [list(s.items()) for s in res.summaries]


@pytest.fixture
def bit_identical():
    """A function telling whether two ConvoyResponses hold the same numbers bit for bit
    (trajectories, the samples past the horizon, min gaps and every summary)."""
    def same(a, b) -> bool:
        fa, fb = _fields(a), _fields(b)
        return len(fa) == len(fb) and all(np.array_equal(p, q) if isinstance(p, np.ndarray) else p == q
                                          for p, q in zip(fa, fb))
    return same
