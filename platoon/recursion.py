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

import warnings
from functools import lru_cache
from typing import Callable


def vehicle_steps(pxi, pv, pa, cr, c, zoh, q, m, lo, hi, tiny, xi, v, a, u):
    """Step one vehicle over the horizon of its predecessor's samples (module notes).

    Parameters
    ----------
    pxi, pv, pa : float64 arrays (n,)
        The predecessor's displacement from its start [m], speed [m/s], acceleration [m/s^2].
    cr : (cx, cv, ca, cw)
        Coefficients of r[k] on xi_p [1/s^2], v_p [1/s], a_p [-] and w [-].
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
    xi, v, a, u : float64 arrays (n,), written
        The vehicle's displacement [m], speed [m/s], acceleration [m/s^2] and command (after
        clipping) [m/s^2] at every sample; it starts at rest. u is also the delay line.

    Returns
    -------
    float
        The acceleration one sample past the horizon, a[n] [m/s^2] (the last jerk needs it).
    """
    n = pxi.shape[0]
    cx, cv, ca, cw = cr
    c0, c1, c2 = c
    dt, p, cva, cvu, cxa, cxu = zoh
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    w = 0.0
    front = True
    for k in range(n):
        r = cx * pxi[k] + cv * pv[k] + ca * pa[k] + cw * w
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
        ud = u[k - m] if k >= m else 0.0
        s0, s1, s2 = (s0 + dt * s1 + cxa * s2 + cxu * ud,
                      s1 + cva * s2 + cvu * ud,
                      p * s2 + (1.0 - p) * ud)
    return s2


@lru_cache(maxsize=1)
def stepper() -> Callable:
    """`vehicle_steps` compiled by numba for C-contiguous float64 arrays, or the Python function.

    Compiled once per machine: the machine code is cached beside this file (or in numba's user
    cache), so later processes only load it. The Python function is returned, with one
    RuntimeWarning per process, when numba is not installed or fails to import or compile; and
    silently when NUMBA_DISABLE_JIT is set (which asks for it).
    """
    try:
        import numba
        from numba import types
    except Exception as exc:  # not installed, or e.g. a numba built for another NumPy
        warnings.warn(f"numba cannot be imported ({exc}); platoon.simulate steps vehicles in plain Python, "
                      "about 100 times slower", RuntimeWarning, stacklevel=2)
        return vehicle_steps
    if numba.config.DISABLE_JIT:
        return vehicle_steps
    f8 = types.float64
    read = types.Array(f8, 1, "C", readonly=True)  # takes writable arrays too: profiles' are read-only
    write = types.Array(f8, 1, "C")
    sig = f8(read, read, read, types.UniTuple(f8, 4), types.UniTuple(f8, 3), types.UniTuple(f8, 6), f8,
             types.int64, f8, f8, f8, write, write, write, write)
    try:
        try:
            return numba.njit(sig, cache=True, nogil=True)(vehicle_steps)
        except RuntimeError:  # no writable cache location: compile for this process only
            return numba.njit(sig, nogil=True)(vehicle_steps)
    except Exception as exc:
        warnings.warn(f"numba cannot compile platoon.recursion ({exc}); platoon.simulate steps vehicles in plain "
                      "Python, about 100 times slower", RuntimeWarning, stacklevel=2)
        return vehicle_steps


__all__ = ["vehicle_steps", "stepper"]
