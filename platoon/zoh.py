"""The sampled-data convoy model: exact zero-order-hold coefficients of one vehicle and its controller.

The controller of each vehicle is sampled at dt: at t_k = k dt it reads its own state (xi_i, v_i,
a_i; xi the displacement from its start [m]) and its predecessor's (xi_{i-1}, v_{i-1}, a_{i-1},
the latter communicated), forms

    u_i[k] = kP e_i[k] + kD de_i/dt[k] + f_i[k],
    e_i = x_{i-1} - x_i - (L_{i-1} + r_i + h v_i),   de_i/dt = v_{i-1} - v_i - h a_i   (eq. 3)

(the derivative of eq. (2) taken from the measured speeds and accelerations, so no numerical
differentiation), and holds it for one step. Collecting terms, the command is

    u = r - c . s,   r = cx xi_{i-1} + cv v_{i-1} + ca a_{i-1} + cw w,   c = (kP, kP h + kD, kD h),

with w the feedforward filter 1 / (h s + 1) of the predecessor's acceleration (`input_coefficients`
gives (q, cr) for each feedforward option; the standstill spacing L + r is a constant offset of
xi, absorbed by starting each vehicle at its standstill position).

The vehicle G(s) of eq. (1) (a lag tau from the plant input to acceleration) and the feedforward
filter are continuous-time and discretised exactly for that held input (`Zoh`); the delay phi is
an exact shift of m = phi / dt samples (`delay_samples`; phi not a multiple of dt is an error). At
1 ms this is the paper's continuous model to within the hold; it is exactly the discrete system
the independent cross-check in ``tests/platoon/test_crosscheck.py`` builds with
`scipy.signal.cont2discrete` and simulates with `scipy.signal.dlsim`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .model import Controller, PlatoonError, Vehicle


def lag_integrals(c: float) -> tuple[float, float, float]:
    """E1 = 1 - e^-c, E2 = c - E1, E3 = c^2/2 - E2 [-], without cancellation for small c = dt / tau."""
    e1 = -math.expm1(-c)
    if c >= 1.0:
        e2 = c - e1
        return e1, e2, c * c / 2 - e2
    e2 = e3 = 0.0
    term = c  # c^k / k!
    for k in range(2, 30):
        term *= c / k
        e2 += term if k % 2 == 0 else -term
        if k >= 3:
            e3 += term if k % 2 == 1 else -term
    return e1, e2, e3


@dataclass(frozen=True)
class Zoh:
    """Exact ZOH update of (xi, v, a) under a held plant input ud over one step dt [s], lag tau [s]:

        a+ = p a + (1 - p) ud;  v+ = v + cva a + cvu ud;  xi+ = xi + dt v + cxa a + cxu ud.
    """

    dt: float
    p: float
    cva: float
    cvu: float
    cxa: float
    cxu: float

    @classmethod
    def of(cls, lag: float, dt: float) -> "Zoh":
        """The coefficients for lag tau [s] and step dt [s]."""
        e1, e2, e3 = lag_integrals(dt / lag)
        return cls(dt=dt, p=math.exp(-dt / lag), cva=lag * e1, cvu=lag * e2, cxa=lag**2 * e2, cxu=lag**2 * e3)

    def coefficients(self) -> tuple[float, float, float, float, float, float]:
        """(dt, p, cva, cvu, cxa, cxu) as Python floats, the order `platoon.recursion` takes them."""
        return tuple(float(c) for c in (self.dt, self.p, self.cva, self.cvu, self.cxa, self.cxu))

    def matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """State matrix Phi (3x3) and input vector Gamma (3,) of the state (xi, v, a)."""
        phi = np.array([[1.0, self.dt, self.cxa], [0.0, 1.0, self.cva], [0.0, 0.0, self.p]])
        return phi, np.array([self.cxu, self.cvu, 1.0 - self.p])


def delay_samples(delay: float, dt: float, index: int | None = None) -> int:
    """The delay phi [s] as a whole number of steps dt [s]; `PlatoonError` if phi / dt is not an integer."""
    m = delay / dt
    k = int(round(m))
    if abs(m - k) > 1e-6 * max(1.0, m):
        who = f"vehicle {index}: " if index is not None else ""
        raise PlatoonError([(f"{who}delay", f"{delay:g} s is not a whole number of steps dt = {dt:g} s "
                                            f"({m:.6g} steps); choose dt dividing the delay")])
    return k


def feedback_coefficients(controller: Controller) -> tuple[float, float, float]:
    """c = (kP, kP h + kD, kD h) of u = r - c . (xi, v, a) [1/s^2, 1/s, -] (module notes)."""
    c = controller
    return float(c.kp), float(c.kp * c.headway + c.kd), float(c.kd * c.headway)


def input_coefficients(vehicle: Vehicle, controller: Controller, dt: float) -> tuple[float, tuple[float, ...]]:
    """(q, (cx, cv, ca, cw)) of a follower's input from its predecessor, r = cx xi + cv v + ca a + cw w.

    w[k+1] = q w[k] + (1 - q) a_{i-1}[k] is the ZOH of 1 / (h s + 1) (pole q = e^(-dt/h)); the three
    feedforward options (`platoon.model`) are F = 0 (cw = ca = 0), F = 1 / (h s + 1) (cw = 1) and
    F = (tau s + 1) / (h s + 1) = tau/h + (1 - tau/h) / (h s + 1). With h = 0, F = 1 (ca = 1).
    """
    ctl = controller
    kp, kd = float(ctl.kp), float(ctl.kd)
    if ctl.feedforward == "none":
        return 0.0, (kp, kd, 0.0, 0.0)
    if ctl.headway == 0.0:
        return 0.0, (kp, kd, 1.0, 0.0)
    q = math.exp(-dt / ctl.headway)
    if ctl.feedforward == "filtered":
        return q, (kp, kd, 0.0, 1.0)
    k = float(vehicle.lag / ctl.headway)
    return q, (kp, kd, k, 1.0 - k)


def cruise_coefficients(cruise_kp: float, cruise_kd: float) -> tuple[tuple[float, ...], tuple[float, float, float]]:
    """(cr, c) of the cruise lead u = a_d + kcP (v_d - v) + kcD (a_d - a) (`platoon.model`, "The lead")."""
    return (0.0, float(cruise_kp), 1.0 + float(cruise_kd), 0.0), (0.0, float(cruise_kp), float(cruise_kd))


__all__ = ["Zoh", "lag_integrals", "delay_samples", "feedback_coefficients", "input_coefficients",
           "cruise_coefficients"]
