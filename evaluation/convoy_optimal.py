"""Convoy-aware lead profile: minimise the followers' jerk, not the lead's.

Why
---
The lead-only optimum of `profiles.optimal` minimises the comfort of the *desired* lead motion.
Behind the paper's new gains (h = 0.6 s) the convoy amplifies sustained low-frequency jerk by
about 12 % per vehicle, so a lead profile with a low but long jerk plateau ends up with a higher
worst-vehicle peak jerk than the paper's cubic "smooth" profile (see `evaluation.pareto`). This
module optimises the lead profile for the convoy behind it.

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

H_i a Toeplitz matrix with columns shifted by q rows. The lead's kinematics at the mesh nodes
follow by exact triple integration of the piecewise-constant jerk (from rest, m = n - k):

    a_n = Dl sum_{k<n} J_k,   v_n = Dl^2 sum_{k<n} (m - 1/2) J_k,
    x_n = Dl^3 sum_{k<n} (m^2/2 - m/2 + 1/6) J_k.

Problem (a convex QP, solved by qpOASES through `casadi.conic`)::

    minimise   s + w_smooth sum_k (J_{k+1} - J_k)^2 / Dl + w_energy sum_i,m (H_i J)_m^2 delta / T
    subject to -s <= H_i J <= s              (every follower, every sample up to T + tail)
               a_N = 0, v_N = 0, x_N = D     (rest to rest over the distance D)
               -dmax <= a_n <= amax          (a is piecewise linear: exact)
               0 <= v(t_p) <= vmax - margin  (speed_points points t_p per interval)
               |J_k| <= jmax                 (2 m/s^3 when the limits have no jerk limit)

The first term is the worst follower's peak jerk (minimax). Minimax alone makes the lead's jerk
chatter (the LP has many optimal vertices; a prototype had lead jerk peaks of 9.4 m/s^3), whose
fast jerk changes raise the 1-32 Hz band-limited VDV; the difference penalty (``w_smooth``) and
the lead jerk bound remove that. The speed limit is enforced between nodes too: v is quadratic
in t within an interval, so it is bounded at ``speed_points`` points per interval and tightened
by the largest possible overshoot between two such points, jmax delta_v^2 / 8 (delta_v =
Dl / speed_points): v <= vmax holds at every instant, not only at the points.

Solving
-------
Only the samples near the followers' jerk peaks are active at the optimum. The QP is solved by
constraint generation: start from the follower-jerk samples 1 s apart, solve, add the (at most
200) most violated samples, repeat until no sample exceeds s (relative 1e-6); a few rounds and a
fraction of the samples suffice (the profile's ``meta`` records both). Solving the full problem
at once was far slower with every solver tried (HiGHS's QP solver and DAQP failed on it).

The QP's follower jerks are sampled, so they are not the final word: the returned profile is
built exactly on the dt grid and the caller drives it through `platoon.simulate` (tests and
`evaluation.pareto` judge the real, simulated peak jerk and VDV).
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import sys
import time
from typing import Any, Iterator

import numpy as np

from profiles import VelocityProfile, kinematics
from profiles.errors import InfeasibleProfileError, ProfileError
from profiles.limits import ProfileLimits

from .errors import EvaluationError

#: Default mesh step of the lead's piecewise-constant jerk [s].
DEFAULT_MESH_STEP = 0.5
#: Follower jerk samples per mesh step (delta = Dl / q).
DEFAULT_SAMPLES_PER_STEP = 2
#: Settling tail after the lead stops over which the followers' jerk is bounded [s].
DEFAULT_TAIL = 20.0
#: Default weight of the jerk-difference penalty [s] (relative to the peak-jerk term).
DEFAULT_W_SMOOTH = 0.05
#: Default weight of the followers' mean-square jerk [s^3/m].
DEFAULT_W_ENERGY = 0.0
#: The QP solver (module notes, "Solving").
_QP = "qpoases"
_QP_OPTS = {"error_on_fail": False, "printLevel": "none", "nWSR": 100000}
#: Tiny ridge on J [s^5/m^2 ...]: keeps the Hessian definite for the active-set solver.
_REGULARISATION = 1e-9
#: Spacing of the follower-jerk samples the constraint generation starts from [s].
_SEED_SPACING = 1.0
#: Relative excess over s at which a follower-jerk sample is added.
_ROW_TOL = 1e-6
#: Samples added per round, and the cap on rounds.
_ROWS_PER_ROUND = 200
_MAX_ROUNDS = 30
#: Lead jerk bound imposed when the limits have none [m/s^3] (the speed margin needs one).
_FALLBACK_JMAX = 2.0


@contextlib.contextmanager
def _quiet_stdout() -> Iterator[None]:
    """Silence file descriptor 1: qpOASES prints its licence banner on first use whatever
    ``printLevel`` says, which would corrupt ``evaluation pareto --json`` on stdout."""
    sys.stdout.flush()
    try:
        saved = os.dup(1)
    except OSError:  # no real stdout (embedded interpreter): nothing to protect
        with contextlib.redirect_stdout(io.StringIO()):
            yield
        return
    try:
        # both: CasADi routes its plugins' printing to Python's sys.stdout when it can
        with open(os.devnull, "w") as null, contextlib.redirect_stdout(io.StringIO()):
            os.dup2(null.fileno(), 1)
            yield
    finally:
        _flush_c_stdio()  # the banner sits in C's stdout buffer: flush it into /dev/null, not after
        os.dup2(saved, 1)
        os.close(saved)


def _flush_c_stdio() -> None:
    try:
        import ctypes

        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):  # no C library to flush (not POSIX): nothing buffered there
        pass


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


def convoy_optimal_profile(distance: float, limits: ProfileLimits, platoon: Any, travel_time: float, *,
                           dt: float = 1e-3, mesh_step: float = DEFAULT_MESH_STEP,
                           samples_per_step: int = DEFAULT_SAMPLES_PER_STEP, tail: float = DEFAULT_TAIL,
                           w_smooth: float = DEFAULT_W_SMOOTH, w_energy: float = DEFAULT_W_ENERGY,
                           speed_points: int = 2, name: str = "convoy-optimal") -> VelocityProfile:
    """Rest-to-rest lead profile minimising the worst follower's peak jerk (module notes).

    Parameters
    ----------
    distance : float [m]
        Distance between the stops, > 0.
    limits : ProfileLimits
        Speed [m/s], acceleration and deceleration [m/s^2], optional jerk [m/s^3] limits of the lead
        (no jerk limit: |j| <= 2 m/s^3 is imposed, module notes).
    platoon : platoon.Platoon
        The convoy behind the lead (linear: no actuator limits).
    travel_time : float [s]
        Target travel time; the profile uses N = floor(travel_time / mesh_step) mesh steps, so it
        is never longer.
    dt : float [s]
        Step of the simulation and of the returned profile's grid.
    mesh_step : float [s]
        Step Dl of the lead's piecewise-constant jerk, a whole number of dt.
    samples_per_step : int
        Follower jerk samples per mesh step in the minimax constraints (the kernel is sampled at
        Dl / samples_per_step); must divide Dl / dt.
    tail : float [s]
        Time after the lead stops over which follower jerk is still bounded.
    w_smooth : float [s]
        Weight of sum (J_{k+1} - J_k)^2 / Dl (against chattering lead jerk).
    w_energy : float [s^3/m]
        Weight of the followers' mean-square jerk, sum_i int j_i^2 dt / T.
    speed_points : int
        Points per mesh interval at which v <= vmax - margin is imposed.
    name : str
        Name of the returned profile.

    Returns
    -------
    VelocityProfile
        Uniform dt grid from 0 to N Dl, integrated exactly from the piecewise-constant jerk
        (smoothness 2), at rest at x = distance at the end. ``meta``: ``status``, ``iterations``,
        ``solve_time_s`` [s] (QP only), ``build_time_s`` [s] (kernel and matrices),
        ``objective``, ``qp_worst_peak_jerk_mps3`` (the sampled bound s), ``mesh_step_s``,
        ``travel_time_exact_s``, and the limits.

    Raises
    ------
    InfeasibleProfileError
        When no profile reaches `distance` in N Dl under the limits (travel time too short).
    EvaluationError
        Invalid options, a saturating convoy, or a solver failure other than infeasibility.
    """
    import casadi as ca

    t_build = time.perf_counter()
    if not isinstance(limits, ProfileLimits):
        raise EvaluationError(f"limits: must be a ProfileLimits, got {type(limits).__name__}")
    try:
        D = float(distance)
        T_target = float(travel_time)
    except (TypeError, ValueError):
        raise ProfileError(f"distance/travel_time: must be numbers, got {distance!r}, {travel_time!r}") from None
    if not math.isfinite(D) or D <= 0:
        raise ProfileError(f"distance: must be a finite number > 0 m, got {D:g}")
    if not math.isfinite(T_target) or T_target <= 0:
        raise ProfileError(f"travel_time: must be a finite number > 0 s, got {T_target:g}")
    k_step = _steps(mesh_step, dt)
    q = int(samples_per_step)
    if q < 1 or k_step % q:
        raise EvaluationError(f"samples_per_step: must divide mesh_step / dt = {k_step}, got {samples_per_step!r}")
    if not (isinstance(speed_points, int) and speed_points >= 1):
        raise EvaluationError(f"speed_points: must be an integer >= 1, got {speed_points!r}")
    for key, w in (("w_smooth", w_smooth), ("w_energy", w_energy), ("tail", tail)):
        if not (isinstance(w, (int, float)) and math.isfinite(w) and w >= 0):
            raise EvaluationError(f"{key}: must be a finite number >= 0, got {w!r}")
    h = k_step * dt
    N = int(math.floor(T_target / h + 1e-9))
    if N < 4:
        raise InfeasibleProfileError(f"infeasible: travel time {T_target:g} s is under 4 mesh steps of {h:g} s")
    T = N * h
    horizon = T + float(tail)
    kernel = convoy_kernel(platoon, dt, h, horizon)
    rows = int(round(horizon / (h / q))) + 1
    H = toeplitz_rows(kernel, N, k_step, k_step // q, rows)
    delta = h / q
    a_n, v_n, x_n = node_matrices(N, h)
    jmax = limits.max_jerk
    jcap = jmax if jmax is not None else _FALLBACK_JMAX
    v_sub = speed_matrix(N, h, speed_points)
    margin = jcap * (h / speed_points) ** 2 / 8

    # variables z = [J (N), s]; the minimax rows are generated lazily (below)
    nz = N + 1
    inf = np.inf
    zcol = lambda m: np.zeros((m.shape[0], 1))  # noqa: E731
    # a at the nodes (piecewise linear: exact bounds); v at speed_points points per interval, the
    # last of which is node n + 1 (so node N carries v_N = 0); x_N = D
    fixed = np.vstack([np.hstack([a_n, zcol(a_n)]), np.hstack([v_sub, zcol(v_sub)]), np.hstack([x_n[-1:], [[0.0]]])])
    f_lo = np.concatenate([np.full(N, -limits.max_decel), np.zeros(v_sub.shape[0]), [D]])
    f_hi = np.concatenate([np.full(N, limits.max_accel), np.full(v_sub.shape[0], limits.max_speed - margin), [D]])
    f_lo[N - 1] = f_hi[N - 1] = 0.0  # a_N = 0
    f_lo[N + v_sub.shape[0] - 1] = f_hi[N + v_sub.shape[0] - 1] = 0.0  # v_N = 0
    fs = 1.0 / np.abs(fixed).max(axis=1)  # row scaling: x_N's coefficients are ~Dl^3 N^2, H's ~1e-2
    fixed, f_lo, f_hi = fixed * fs[:, None], f_lo * fs, f_hi * fs
    hrow = np.abs(H).max(axis=1)
    hs = 1.0 / np.maximum(hrow, 1e-3 * hrow.max())  # rows before the response starts are ~0
    lbx = np.full(nz, -inf)
    ubx = np.full(nz, inf)
    lbx[:N], ubx[:N] = -jcap, jcap
    lbx[N] = 0.0
    Q = np.zeros((nz, nz))
    Dm = np.diff(np.eye(N), axis=0)
    Q[:N, :N] += 2 * w_smooth / h * Dm.T @ Dm + 2 * _REGULARISATION * np.eye(N)
    if w_energy:
        Q[:N, :N] += 2 * w_energy * delta / T * (H.T @ H)
    g = np.zeros(nz)
    g[N] = 1.0
    Qd = ca.DM(Q)
    build_s = time.perf_counter() - t_build

    # Constraint generation: few follower-jerk samples are active at the optimum (the peaks), and
    # the dense active-set QP is cheap with few rows; start from a sparse subset, add the most
    # violated samples until none exceeds the bound s by more than `_ROW_TOL`.
    active = np.zeros(H.shape[0], dtype=bool)
    active[::max(1, int(round(_SEED_SPACING / delta)))] = True
    solve_s, iters, rounds, status = 0.0, 0, 0, ""
    z = None
    while True:
        rounds += 1
        Hk = H[active] * hs[active, None]
        A = np.vstack([np.hstack([Hk, -hs[active, None]]), np.hstack([Hk, hs[active, None]]), fixed])
        lba = np.concatenate([np.full(Hk.shape[0], -inf), np.zeros(Hk.shape[0]), f_lo])
        uba = np.concatenate([np.zeros(Hk.shape[0]), np.full(Hk.shape[0], inf), f_hi])
        Ad = ca.DM(A)
        t0 = time.perf_counter()
        with _quiet_stdout():
            solver = ca.conic("convoy_qp", _QP, {"h": Qd.sparsity(), "a": Ad.sparsity()}, _QP_OPTS)
            sol = solver(h=Qd, g=ca.DM(g), a=Ad, lba=ca.DM(lba), uba=ca.DM(uba), lbx=ca.DM(lbx), ubx=ca.DM(ubx))
        solve_s += time.perf_counter() - t0
        stats = solver.stats()
        status = str(stats.get("return_status", ""))
        iters += int(stats.get("iter_count", 0) or 0)
        if not stats.get("success", False):
            if "nfeasib" in status:
                raise InfeasibleProfileError(
                    f"infeasible: no lead profile covers {D:g} m in {T:g} s (N = {N} mesh steps of {h:g} s) "
                    f"under these limits (qpOASES: {status})")
            raise EvaluationError(f"convoy-optimal QP failed: qpOASES status {status!r}")
        z = np.asarray(sol["x"], dtype=float).ravel()
        excess = np.abs(H @ z[:N]) - z[N] * (1 + _ROW_TOL)
        excess[active] = -inf
        bad = np.flatnonzero(excess > 0)
        if bad.size == 0 or rounds >= _MAX_ROUNDS:
            break
        active[bad[np.argsort(excess[bad])[::-1][:_ROWS_PER_ROUND]]] = True
    J = z[:N]
    # project onto the three end conditions exactly (the solver meets them to its tolerance)
    E = np.vstack([a_n[-1], v_n[-1], x_n[-1]])
    J = J + E.T @ np.linalg.solve(E @ E.T, np.array([0.0, 0.0, D]) - E @ J)
    jt = np.zeros(N * k_step + 1)
    jt[:N * k_step] = np.repeat(J, k_step)
    x, v, a = _exact_kinematics(jt, dt)
    # exact zeros at the stop (the rounding of the cumulative sums is ~1e-13)
    a[-1], v[-1], x[-1] = 0.0, 0.0, D
    v = np.where(np.abs(v) < 1e-9, np.maximum(v, 0.0), v)
    desc = (f"min s + {w_smooth:g} sum (dJ)^2/Dl + {w_energy:g} sum_i int j_i^2 dt/T, |j_i| <= s sampled every "
            f"{delta:g} s to T + {tail:g} s")
    meta = {"status": status, "iterations": iters, "rounds": rounds, "active_samples": int(active.sum()),
            "samples": int(H.shape[0]), "solve_time_s": solve_s,
            "build_time_s": build_s, "objective": desc, "qp_worst_peak_jerk_mps3": float(z[N]),
            "mesh_step_s": h, "mesh_intervals": N, "travel_time_exact_s": T, "distance_m": D,
            **{f"limit_{k}": val for k, val in limits.as_dict().items()}}
    return VelocityProfile(t=np.arange(jt.size) * dt, x=x, v=v, a=a, j=jt, name=name, smoothness=2, meta=meta)


__all__ = ["convoy_kernel", "convoy_optimal_profile", "pulse_profile", "node_matrices", "speed_matrix",
           "toeplitz_rows", "DEFAULT_MESH_STEP"]
