"""`platoon.zoh`: the exact zero-order-hold coefficients against closed forms in exact arithmetic
and `scipy.signal.cont2discrete`, the delay in whole samples, the controller's coefficients."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from scipy.signal import cont2discrete

from platoon import Controller, PlatoonError, Vehicle
from platoon.zoh import (Zoh, cruise_coefficients, delay_samples, feedback_coefficients, input_coefficients,
                         lag_integrals)


def _exact_tail(c: float, start: int) -> float:
    """sum_{n >= start} (-1)^n c^n / n! in exact rational arithmetic (no cancellation)."""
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
        e1, e2, e3 = lag_integrals(c)
        assert e1 == pytest.approx(-_exact_tail(c, 1), rel=1e-13, abs=0)
        assert e2 == pytest.approx(_exact_tail(c, 2), rel=1e-12, abs=0)
        assert e3 == pytest.approx(-_exact_tail(c, 3), rel=1e-10, abs=0)
        assert e2 > 0 and e3 > 0


@pytest.mark.parametrize("lag, dt", [(0.5, 1e-3), (0.5, 0.01), (0.3, 0.05), (0.8, 1.0), (0.2, 2.0)])
def test_zoh_matrices_match_cont2discrete(lag, dt):
    """(Phi, Gamma) of (xi, v, a) under a held input, a' = (u - a) / lag: scipy's matrix exponential."""
    Ac = np.array([[0.0, 1, 0], [0, 0, 1], [0, 0, -1 / lag]])
    Bc = np.array([[0.0], [0], [1 / lag]])
    Ad, Bd, *_ = cont2discrete((Ac, Bc, np.eye(3), np.zeros((3, 1))), dt, method="zoh")
    zoh = Zoh.of(lag, dt)
    phi, gamma = zoh.matrices()
    np.testing.assert_allclose(phi, Ad, rtol=1e-12, atol=1e-16)
    np.testing.assert_allclose(gamma, Bd[:, 0], rtol=1e-10, atol=1e-18)
    coef = zoh.coefficients()
    assert coef == (dt, zoh.p, zoh.cva, zoh.cvu, zoh.cxa, zoh.cxu) and all(type(c) is float for c in coef)


def test_delay_samples():
    assert delay_samples(0.1, 1e-3) == 100 and delay_samples(0.1, 0.01) == 10 and delay_samples(0.0, 0.01) == 0
    assert delay_samples(0.3, 0.1) == 3  # 0.3 / 0.1 = 2.9999999999999996: a whole number within rounding
    with pytest.raises(PlatoonError, match=r"^vehicle 2: delay: 0.1 s is not a whole number of steps dt = 0.003 s "
                                           r"\(33.3333 steps\); choose dt dividing the delay$"):
        delay_samples(0.1, 0.003, 2)
    with pytest.raises(PlatoonError, match=r"^delay: 0.1 s"):
        delay_samples(0.1, 0.003)


def test_feedback_and_input_coefficients():
    """u = r - c . (xi, v, a), r = cx xi_p + cv v_p + ca a_p + cw w, for each feedforward (module
    notes of `platoon.zoh`): the expansion of kP e + kD de/dt + F a_p."""
    veh, dt = Vehicle(lag=0.5), 0.01
    ctl = Controller(4.0, 2.0, 0.6, "filtered")
    assert feedback_coefficients(ctl) == (4.0, 4.0 * 0.6 + 2.0, 2.0 * 0.6)
    q = math.exp(-dt / 0.6)
    assert input_coefficients(veh, ctl, dt) == (q, (4.0, 2.0, 0.0, 1.0))
    assert input_coefficients(veh, Controller(4.0, 2.0, 0.6, "none"), dt) == (0.0, (4.0, 2.0, 0.0, 0.0))
    k = 0.5 / 0.6
    assert input_coefficients(veh, Controller(4.0, 2.0, 0.6, "ideal"), dt) == (q, (4.0, 2.0, k, 1.0 - k))
    assert input_coefficients(veh, Controller(4.0, 2.0, 0.0, "filtered"), dt) == (0.0, (4.0, 2.0, 1.0, 0.0))
    # cruise lead: u = a_d + kcP (v_d - v) + kcD (a_d - a)
    assert cruise_coefficients(1.5, 0.2) == ((0.0, 1.5, 1.2, 0.0), (0.0, 1.5, 0.2))
