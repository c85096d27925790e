"""The follower-jerk map of a linear convoy: each follower's jerk as a matrix times the lead's.

The first half of the convoy-aware optimum (`evaluation.convoy_optimal`): built once per convoy
(`jerk_map`), used for every travel time (`evaluation.convoy_optimal.optimum`).

Why the problem is linear
-------------------------
Without actuator saturation the convoy (paper eqs. 1-3) is linear and time invariant, and it is
simulated by an exact zero-order-hold discretisation (`platoon.simulate`), which is shift
invariant on its grid. Vehicle i's acceleration is A_i(s) = Gamma_1(s) ... Gamma_i(s) A_d(s),
Gamma the string transfer function X_i / X_{i-1} (`platoon.string_transfer`; Naus et al. 2010,
the paper's ref. [6]) from vehicles at rest; so the jerk, s A_i(s), is the same chain applied to
the lead's jerk s A_d(s). Spacing offsets
(standstill gap, vehicle length) are constants in position: they drop out of acceleration and
jerk under differentiation. Each follower's jerk is therefore a linear function of the lead's
jerk, and nothing else.

Transcription
-------------
The lead's jerk is piecewise constant, J_k on [k Dl, (k+1) Dl), k = 0..N-1, with the mesh step
Dl a whole number of simulation steps dt and T = N Dl the travel time. A unit pulse of jerk of
length Dl, driven once through the convoy, gives the kernel g_i(t) (`convoy_kernel`); by
superposition and shift invariance, follower i's jerk at t = m delta (delta = Dl / q, q samples
per mesh step) is

    j_i(m delta) = sum_k g_i(m delta - k Dl) J_k = (H_i J)_m,

H_i a Toeplitz matrix with columns shifted by q rows. Neither g nor H depends on T: the map is
built once per convoy (`JerkMap`, for the longest travel time asked for) and a travel time of N
mesh steps uses its first N columns and the rows up to T + tail. The lead's kinematics at the
mesh nodes follow by exact triple integration of the piecewise-constant jerk (from rest,
m = n - k; `profiles.kinematics.jerk_maps`):

    a_n = Dl sum_{k<n} J_k,   v_n = Dl^2 sum_{k<n} (m - 1/2) J_k,
    x_n = Dl^3 sum_{k<n} (m^2/2 - m/2 + 1/6) J_k.

The matrices are built with numpy from `profiles.kinematics` (exact) and the simulated kernel.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from profiles import VelocityProfile, kinematics

from ..errors import EvaluationError

#: Default mesh step of the lead's piecewise-constant jerk [s].
DEFAULT_MESH_STEP = 0.5
#: Follower jerk samples per mesh step (delta = Dl / q).
DEFAULT_SAMPLES_PER_STEP = 2
#: Settling tail after the lead stops over which the followers' jerk is bounded [s].
DEFAULT_TAIL = 20.0



def _exact_kinematics(jerk: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """x, v, a on the dt grid from rest at 0 for jerk held constant over each step (exact)."""
    return kinematics.node_states(jerk[:-1], dt)


def _steps(mesh_step: float, dt: float) -> int:
    if isinstance(dt, bool) or not isinstance(dt, (int, float)) or not math.isfinite(dt) or dt <= 0:
        raise EvaluationError(f"dt: must be a finite number > 0 s, got {dt!r}")
    if (isinstance(mesh_step, bool) or not isinstance(mesh_step, (int, float)) or not math.isfinite(mesh_step)
            or mesh_step <= 0):
        raise EvaluationError(f"mesh_step: must be a finite number > 0 s, got {mesh_step!r}")
    k = int(round(mesh_step / dt))
    if k < 1 or abs(k * dt - mesh_step) > 1e-9 * max(1.0, mesh_step):
        raise EvaluationError(f"mesh_step: must be a whole number of steps dt = {dt:g} s, got {mesh_step:g} s")
    return k


def pulse_profile(mesh_step: float, dt: float, horizon: float) -> VelocityProfile:
    """Lead motion with jerk 1 m/s^3 on [0, mesh_step) and 0 after, on the dt grid up to `horizon` [s]."""
    k = _steps(mesh_step, dt)
    n = int(round(horizon / dt)) + 1
    if n <= k + 1:
        raise EvaluationError(f"horizon: must exceed mesh_step {mesh_step:g} s, got {horizon!r} s")
    jl = np.zeros(n)
    jl[:k] = 1.0
    x, v, a = _exact_kinematics(jl, dt)
    return VelocityProfile(t=np.arange(n) * dt, x=x, v=v, a=a, j=jl, name="unit jerk pulse", smoothness=2)


def convoy_kernel(platoon: Any, dt: float, mesh_step: float, horizon: float) -> np.ndarray:
    """Every vehicle's jerk response to a unit pulse of lead jerk.

    Parameters
    ----------
    platoon : platoon.Platoon
        The convoy (linear: no vehicle may have actuator limits).
    dt : float [s]
        Simulation step.
    mesh_step : float [s]
        Pulse length Dl, a whole number of steps.
    horizon : float [s]
        Length of the response.

    Returns
    -------
    ndarray, shape (vehicles, horizon / dt + 1) [m/s^3 per m/s^3]
        g_i(t_k): the jerk (a[k+1] - a[k]) / dt of vehicle i when the desired lead's jerk is 1 on
        [0, Dl) and 0 after (the lead then holds acceleration Dl; the followers' jerk settles to 0).
        By superposition, a lead jerk sum_k J_k pulse(t - k Dl) gives jerk sum_k J_k g_i(t - k Dl).

    Raises
    ------
    EvaluationError
        When a vehicle saturates (the convoy would not be linear) or a step is invalid.
    """
    import platoon as pl

    if any(v.saturated for v in platoon.vehicles):
        raise EvaluationError("platoon: a vehicle has actuator limits; the convoy-aware optimum needs a linear convoy")
    prof = pulse_profile(mesh_step, dt, horizon)
    resp = pl.simulate(prof, platoon, dt=dt, duration=prof.duration)
    return np.asarray(resp.j, dtype=float)


def node_matrices(n: int, mesh_step: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Matrices mapping the N mesh jerks to a, v, x at nodes 1..N (exact; module notes)."""
    h = float(mesh_step)
    x_n, v_n, a_n = kinematics.jerk_maps(h * np.arange(1, n + 1), n, h)
    return a_n, v_n, x_n


def speed_matrix(n: int, mesh_step: float, points: int) -> np.ndarray:
    """Matrix mapping the mesh jerks to v at t = (n + p / points) Dl, p = 1..points, n = 0..N-1 (exact)."""
    h = float(mesh_step)
    tau = (np.arange(n)[:, None] + np.arange(1, points + 1)[None, :] / points).ravel()  # [mesh steps]
    return kinematics.jerk_maps(h * tau, n, h)[1]


def toeplitz_rows(kernel: np.ndarray, n: int, shift: int, sub: int, rows: int) -> np.ndarray:
    """H stacked over vehicles: H[i, m, k] = kernel[i, m sub - k shift] (0 before the pulse)."""
    g = kernel[:, ::sub]
    nveh, ns = g.shape
    rows = min(rows, ns)
    step = shift // sub
    H = np.zeros((nveh, rows, n))
    for k in range(n):
        lo = k * step
        if lo >= rows:
            break
        H[:, lo:, k] = g[:, :rows - lo]
    return H.reshape(nveh * rows, n)


@dataclass(frozen=True)
class JerkMap:
    """The follower-jerk map of one convoy (module notes, "Transcription"), built once.

    ``H`` has shape (vehicles, rows, columns): H[i, m, k] = g_i(m delta - k Dl) [m/s^3 per
    m/s^3], for samples m delta up to `horizon_s` and up to `columns` mesh jerks; a travel time
    of N mesh steps uses ``matrix(N)``, a slice of it (the map does not depend on T).
    """

    H: np.ndarray
    dt: float                 # [s] simulation step of the kernel
    mesh_step: float          # [s] Dl
    samples_per_step: int     # q: delta = Dl / q
    horizon_s: float          # [s] last sample time
    build_time_s: float       # [s] kernel simulation and Toeplitz assembly

    #: The lead's kinematic matrices for `columns` mesh jerks, by name (`kinematics`), built on
    #: first use; every N <= columns is a leading block of them.
    _kin: dict = field(default_factory=dict, repr=False, compare=False)

    def kinematics(self, n: int, speed_points: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """a_n, v_n, x_n (nodes 1..N) and the speed matrix at `speed_points` points per interval
        for N mesh jerks (`node_matrices`, `speed_matrix`): leading blocks of the matrices for the
        map's `columns`, which are Toeplitz in the mesh index."""
        if "nodes" not in self._kin:
            self._kin["nodes"] = node_matrices(self.columns, self.mesh_step)
        if ("speed", speed_points) not in self._kin:
            self._kin[("speed", speed_points)] = speed_matrix(self.columns, self.mesh_step, speed_points)
        a_n, v_n, x_n = (m[:n, :n] for m in self._kin["nodes"])
        return a_n, v_n, x_n, self._kin[("speed", speed_points)][:speed_points * n, :n]

    @property
    def vehicles(self) -> int:
        return int(self.H.shape[0])

    @property
    def delta(self) -> float:
        """Sample spacing of the follower jerk [s]."""
        return self.mesh_step / self.samples_per_step

    @property
    def columns(self) -> int:
        return int(self.H.shape[2])

    def rows(self, n: int, tail: float) -> int:
        """Samples per vehicle up to N Dl + tail [s]."""
        return min(self.H.shape[1], int(round((n * self.mesh_step + tail) / self.delta)) + 1)

    def matrix(self, n: int, tail: float) -> np.ndarray:
        """The stacked Toeplitz matrix for N mesh steps, shape (vehicles x rows(N), N)."""
        if n > self.columns or n * self.mesh_step + tail > self.horizon_s + 1e-9:
            raise EvaluationError(f"travel time {n * self.mesh_step:g} s: beyond the map's horizon "
                                  f"{self.horizon_s:g} s (build it for the longest travel time)")
        return np.ascontiguousarray(self.H[:, :self.rows(n, tail), :n]).reshape(-1, n)


def jerk_map(platoon: Any, longest_time: float, *, dt: float = 1e-3, mesh_step: float = DEFAULT_MESH_STEP,
             samples_per_step: int = DEFAULT_SAMPLES_PER_STEP, tail: float = DEFAULT_TAIL) -> JerkMap:
    """Build the follower-jerk map of `platoon` for travel times up to `longest_time` [s].

    One simulation of a unit lead-jerk pulse (`convoy_kernel`) over longest_time + tail, sampled
    every Dl / samples_per_step, and its Toeplitz matrix for floor(longest_time / Dl) columns.
    """
    t0 = time.perf_counter()
    k_step = _steps(mesh_step, dt)
    q = _samples(samples_per_step, k_step)
    h = k_step * dt
    n_max = int(math.floor(float(longest_time) / h + 1e-9))
    horizon = n_max * h + float(tail)
    kernel = convoy_kernel(platoon, dt, h, horizon)
    g = kernel[:, ::k_step // q]
    nveh, rows = g.shape
    H = np.zeros((nveh, rows, n_max))
    for k in range(n_max):  # column k is the kernel delayed by k mesh steps (q samples each)
        H[:, k * q:, k] = g[:, :rows - k * q]
    return JerkMap(H, float(dt), h, q, horizon, time.perf_counter() - t0)


def _samples(samples_per_step: Any, k_step: int) -> int:
    if isinstance(samples_per_step, bool) or not isinstance(samples_per_step, (int, np.integer)):
        raise EvaluationError(f"samples_per_step: must be an integer dividing mesh_step / dt = {k_step}, "
                              f"got {samples_per_step!r}")
    q = int(samples_per_step)
    if q < 1 or k_step % q:
        raise EvaluationError(f"samples_per_step: must divide mesh_step / dt = {k_step}, got {samples_per_step!r}")
    return q

def check_map(jm: Any, dt: float, h: float, q: int) -> None:
    """Raise `EvaluationError` unless `jm` is a `JerkMap` built for step dt [s], mesh step h [s]
    and q samples per mesh step."""
    if not isinstance(jm, JerkMap):
        raise EvaluationError(f"jmap: must be a JerkMap (evaluation.convoy_optimal.jerk_map), got {type(jm).__name__}")
    if abs(jm.dt - dt) > 1e-12 or abs(jm.mesh_step - h) > 1e-12 or jm.samples_per_step != q:
        raise EvaluationError(f"jmap: built for dt {jm.dt:g} s, mesh_step {jm.mesh_step:g} s, samples_per_step "
                              f"{jm.samples_per_step}; asked for {dt:g} s, {h:g} s, {q}")


__all__ = ["JerkMap", "jerk_map", "convoy_kernel", "pulse_profile", "node_matrices", "speed_matrix", "toeplitz_rows",
           "check_map", "DEFAULT_MESH_STEP", "DEFAULT_SAMPLES_PER_STEP", "DEFAULT_TAIL"]
