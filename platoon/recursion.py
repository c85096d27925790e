"""One vehicle of the convoy stepped sample by sample: the simulator's inner loop, compiled by numba.

The recursion is the sampled-data model of `platoon.zoh`, written as it reads in the paper: at
t_k = k dt the controller of eq. (3) forms

    u[k] = clip(r[k] - c . s[k], lo, hi),   r[k] = cx xi_p[k] + cv v_p[k] + ca a_p[k] + cw w[k]

from the vehicle's own state s = (xi, v, a) (xi the displacement from its start [m]) and its
predecessor's (xi_p, v_p, a_p), and the plant of eq. (1) moves under the command held and
delayed by m samples, ud[k] = u[k - m] (zero before), by the exact ZOH update of `platoon.zoh.Zoh`:

    a+ = p a + (1 - p) ud,   v+ = v + cva a + cvu ud,   xi+ = xi + dt v + cxa a + cxu ud.

w is the feedforward filter 1 / (h s + 1) of the predecessor's acceleration under ZOH,
w[k+1] = q w[k] + (1 - q) a_p[k]. The coefficient tuples say which controller this is
(`platoon.zoh.input_coefficients`, `cruise_coefficients`): spacing PD with feedforward none,
filtered or ideal, or the cruise lead.

Why compiled: a vehicle sees only its predecessor, so the convoy is simulated one vehicle at a
time over the whole horizon, and the only loop left is this one over samples. Stepped in machine
code it costs a few nanoseconds per sample (`benchmarks/bench_simulate.py` measures it against a
loop in Python floats and python-control); actuator limits, zero delay and mixed vehicles need no
special case. Where numba cannot be imported or compile, the same function runs as Python: the
results are the same (tested bit for bit against the compiled code), about 100 times slower.
"""

from __future__ import annotations

import math
import warnings
from functools import lru_cache
from typing import Callable


def vehicle_steps(pxi, pv, pa, cr, c, zoh, q, m, lo, hi, tiny, init, hold, bound, xi, v, a, u):
    """Step one vehicle over the horizon of its predecessor's samples (module notes).

    Parameters
    ----------
    pxi, pv, pa : float64 arrays (n,)
        The predecessor's displacement from its start [m], speed [m/s], acceleration [m/s^2].
    cr : (cx, cv, ca, cw, r0)
        Coefficients of r[k] on xi_p [1/s^2], v_p [1/s], a_p [-] and w [-], and a constant
        r0 [m/s^2] (kP h v0 for a convoy that starts moving at v0: `platoon.zoh`).
    c : (c0, c1, c2)
        Feedback on the own state: u = r - c0 xi - c1 v - c2 a [1/s^2, 1/s, -].
    zoh : (dt, p, cva, cvu, cxa, cxu)
        The exact ZOH coefficients over one step [s, -, s, s, s^2, s^2].
    q : float
        Pole of the feedforward filter, e^(-dt / h) [-].
    m : int
        Delay in samples, >= 0.
    lo, hi : float
        Command limits [m/s^2] (-inf, inf: none).
    tiny : float
        r is zero before its first sample with |r| >= tiny [m/s^2]: far down a long convoy the
        front of the wave would otherwise underflow into subnormal numbers, ~100x slower.
    init : (v0, a0, w0, u0)
        Initial speed [m/s], acceleration [m/s^2], feedforward filter state [m/s^2] and the
        commands in the delay line before the start [m/s^2] (all 0 for a start at rest).
    hold : bool
        Brake hold at standstill: a vehicle whose speed would fall below zero stops and stays at
        rest (v = a = 0, position kept) while its applied command is <= 0; released by a positive
        command. False: the linear model of the paper, which may drive backwards.
    bound : float
        Divergence bound on |a| [m/s^2]: the vehicle's simulation stops at the first sample whose
        acceleration exceeds it, or whose input is not finite (a diverged predecessor).
    xi, v, a, u : float64 arrays (n,), written
        The vehicle's displacement [m], speed [m/s], acceleration [m/s^2] and command (after
        clipping) [m/s^2] at every sample; u is also the delay line. From a stop on, NaN.

    Returns
    -------
    (float, int)
        The acceleration one sample past the horizon, a[n] [m/s^2] (the last jerk needs it), and
        the number of samples simulated: n, or the index at which the vehicle diverged.
    """
    n = pxi.shape[0]
    cx, cv, ca, cw, r0 = cr
    c0, c1, c2 = c
    dt, p, cva, cvu, cxa, cxu = zoh
    v0, a0, w0, u0 = init
    s0 = 0.0
    s1 = v0
    s2 = a0
    w = w0
    front = True
    held = False
    for k in range(n):
        r = cx * pxi[k] + cv * pv[k] + ca * pa[k] + cw * w + r0
        if not (abs(s2) <= bound and abs(r) < 1e300):  # diverged (a NaN fails both tests)
            for j in range(k, n):
                xi[j] = math.nan
                v[j] = math.nan
                a[j] = math.nan
                u[j] = math.nan
            return math.nan, k
        if front:
            if r >= tiny or r <= -tiny:
                front = False
            else:
                r = 0.0
        uk = r - (c0 * s0 + c1 * s1 + c2 * s2)
        if uk < lo:
            uk = lo
        elif uk > hi:
            uk = hi
        xi[k] = s0
        v[k] = s1
        a[k] = s2
        u[k] = uk
        w = q * w + (1.0 - q) * pa[k]
        ud = u[k - m] if k >= m else u0
        if held and ud <= 0.0:  # at rest on the brakes
            continue
        held = False
        n0, n1, n2 = (s0 + dt * s1 + cxa * s2 + cxu * ud,
                      s1 + cva * s2 + cvu * ud,
                      p * s2 + (1.0 - p) * ud)
        if hold and n1 < 0.0:  # would reverse: stop where it is and hold
            held = True
            n0, n1, n2 = (n0 if n0 > s0 else s0), 0.0, 0.0
        s0, s1, s2 = n0, n1, n2
    return s2, n


@lru_cache(maxsize=1)
def stepper() -> Callable:
    """`vehicle_steps` compiled by numba for C-contiguous float64 arrays, or the Python function.

    Compiled once per machine: the machine code is cached beside this file (or in numba's user
    cache), so later processes only load it. The Python function is returned, with one
    RuntimeWarning per process, when numba is not installed or fails to import or compile; and
    silently when NUMBA_DISABLE_JIT is set (which asks for it).
    """
    from profiles._jit import jit_kernel

    def signature(types):
        f8 = types.float64
        read = types.Array(f8, 1, "C", readonly=True)  # takes writable arrays too: profiles' are read-only
        write = types.Array(f8, 1, "C")
        return types.Tuple((f8, types.int64))(read, read, read, types.UniTuple(f8, 5), types.UniTuple(f8, 3),
                                              types.UniTuple(f8, 6), f8, types.int64, f8, f8, f8,
                                              types.UniTuple(f8, 4), types.boolean, f8, write, write, write, write)

    kernel, why = jit_kernel(vehicle_steps, signature)
    if kernel is None:
        if why:  # silent under NUMBA_DISABLE_JIT, which asks for the Python function
            warnings.warn(f"{why}; platoon.simulate steps vehicles in plain Python, about 100 times slower",
                          RuntimeWarning, stacklevel=2)
        return vehicle_steps
    return kernel


__all__ = ["vehicle_steps", "stepper"]
