"""The convoy-optimal lead at one travel time: a convex QP over the lead's mesh jerks.

The second half of the convoy-aware optimum (`evaluation.convoy_optimal`): given the follower-jerk
map of the convoy (`evaluation.convoy_optimal.follower_map`), `convoy_optimal_profile` states the QP
for N mesh steps, solves it by constraint generation and verifies it on the full problem.

Problem
-------
All matrices are built with numpy from `profiles.kinematics` (exact) and the simulated kernel:
the problem is a QP stated directly in matrices, which is clearer here than declaring it in
CasADi and extracting them again (no CasADi in this module; `benchmarks/bench_convoy_optimal.py`
keeps the former CasADi ``conic``/qpOASES path for comparison). Problem (convex QP)::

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
Only the samples near the followers' jerk peaks are active at the optimum, and few of the lead's
acceleration and speed rows. The QP is solved by constraint generation over one catalogue of
rows (`_Problem`: the lead rows, then each follower sample twice, hs (H J - s) <= 0 and
hs (H J + s) >= 0, one-sided so that only the side that binds enters): start from the follower
samples 4 s apart and every 8th lead row (and, along a front, the rows near their bound at the
previous travel time, carried to the new one by stretching time by T_new / T_old: the warm
start); solve the restricted QP; add the violated rows that are local peaks of the violation (at
most 100), their two neighbours on each side, and the follower rows within 1e-3 x s of the bound
(left out, the restricted optimum drifts onto them along nearly flat directions), and drop the
follower rows more than 10 % of s inside their bound (inactive, they only cost); repeat until no
row is violated (follower rows: by more than `ROW_TOL` of s). Three or four rounds and a fifth of
the rows suffice (the profile's ``meta`` records ``rounds``, ``active_samples``,
``active_lead_rows``). Each restricted QP is solved by PIQP's dense proximal interior point
(Schwan et al. 2023) through `profiles.qp.solve_qp`, which verifies its residuals on the
restricted problem. PIQP was chosen by measurement (issue 13): the former path, a new qpOASES
problem through ``casadi.conic`` every round, took 3-7 s behind fig16; PIQP dense in the same
loop about 0.25 s with the same optimum to 3e-13 (`benchmarks/bench_convoy_optimal.py`). DAQP
(warm-startable, active set) was tried on the full problem and missed the optimum by 1e-7
relative (the Hessian is singular in s and ill-conditioned in J), PIQP sparse was 6x slower
than dense on these dense rows; PIQP takes no warm start, so the warm start here is the rows.

Verification (`verify_kkt`): every returned solution satisfies, on the row-scaled problem (each
row divided by its largest coefficient), primal feasibility of every constraint of the FULL
problem (all follower samples, not only the generated ones) to `PRIMAL_TOL` (follower rows:
`ROW_TOL` relative to s), stationarity of the Lagrangian with the solver's multipliers (zero for
the samples never generated) to `DUAL_TOL`, multipliers of the right sign and complementarity
(multiplier x slack) to `COMPLEMENTARITY_TOL`. Those are the KKT conditions of the full convex
problem, so the point is its optimum; otherwise `profiles.qp.OptimisationError` names the travel
time and the failed condition (a test feeds it a feasible but non-optimal point, which only
complementarity exposes).

Whether the lead's own jerk cap binds: the cap's multipliers at the optimum say whether relaxing
|J_k| <= jmax would lower the objective. ``meta["lead_jerk_cap_active"]`` is True when some
interval sits at the cap with a multiplier above `CAP_MULTIPLIER_TOL`, and ``meta["note"]`` then
says so with the hint that a larger jerk limit may lower the followers' jerk.

The QP's follower jerks are sampled, so they are not the final word: the returned profile is
built exactly on the dt grid, and `convoy_optimal_front` drives each through `platoon.simulate`
and reports the simulated worst follower's peak jerk and VDV beside the QP's predicted peak.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from profiles import VelocityProfile
from profiles.errors import InfeasibleProfileError, ProfileError
from profiles.limits import ProfileLimits
from profiles.qp import INFEASIBLE, OptimisationError, QPResult
from profiles.qp import solve_qp as _solve_qp

from ..errors import EvaluationError
from .follower_map import (DEFAULT_MESH_STEP, DEFAULT_SAMPLES_PER_STEP, DEFAULT_TAIL, JerkMap, _exact_kinematics, _samples,
                       _steps, check_map, jerk_map)

#: Default weight of the jerk-difference penalty [s] (relative to the peak-jerk term).
DEFAULT_W_SMOOTH = 0.05
#: Default weight of the followers' mean-square jerk [s^3/m].
DEFAULT_W_ENERGY = 0.0
#: Tiny ridge on J: keeps the Hessian definite in J (s enters linearly).
_REGULARISATION = 1e-9
#: Spacing of the follower-jerk samples the constraint generation starts from [s].
_SEED_SPACING = 4.0
#: Relative excess over s at which a follower-jerk sample is added (and the verified bound).
ROW_TOL = 1e-6
#: Samples added per round, and the cap on rounds.
_ROWS_PER_ROUND = 100
#: Neighbours on each side added with each violated peak [rows].
_PEAK_NEIGHBOURS = 2
#: Follower rows this close to the bound (relative to s) join the restricted problem with the
#: violated ones (0: only the violated).
_NEAR = 1e-3
#: Follower rows farther than this (relative to s) inside their bound leave the restricted
#: problem between rounds (0: none leave).
_DROP = 0.1
#: Every this many lead rows (a and v bounds) are in the first restricted problem.
_LEAD_SEED = 8
_MAX_ROUNDS = 30
#: Lead jerk bound imposed when the limits have none [m/s^3] (the speed margin needs one).
_FALLBACK_JMAX = 2.0
#: Verification tolerances on the row-scaled problem (module notes, "Solving"): constraint
#: violation, Lagrangian gradient (the objective's gradient in s is 1), multiplier x slack.
PRIMAL_TOL = 1e-7
DUAL_TOL = 1e-6
COMPLEMENTARITY_TOL = 1e-6
#: A jerk-cap multiplier above this (objective per scaled unit) counts as binding.
CAP_MULTIPLIER_TOL = 1e-5



@dataclass
class _Problem:
    """The row-scaled QP of one travel time (module notes): z = [J (N), s].

    Equalities ``Aeq z = beq`` (a_N, v_N, x_N); bounds ``lb <= z <= ub``; and a catalogue of
    inequality rows ``lo <= G z <= hi``, each divided by its largest coefficient: first the
    ``nF`` lead rows (a at the nodes, v at the speed points), then the follower rows
    hs (H J - s) <= 0 and hs (H J + s) >= 0 for every sample (H unscaled, hs the row scaling).
    The constraint generation hands the solver a subset of the catalogue.
    """

    N: int
    P: np.ndarray
    c: np.ndarray
    Aeq: np.ndarray
    beq: np.ndarray
    F: np.ndarray            # the nF lead rows, scaled
    lo: np.ndarray           # bounds of every catalogue row
    hi: np.ndarray
    nF: int
    H: np.ndarray            # follower-jerk map, unscaled
    hs: np.ndarray           # its row scaling
    lb: np.ndarray
    ub: np.ndarray
    jcap: float
    vehicles: int
    samples_per_step: int

    @property
    def size(self) -> int:
        """Rows of the catalogue."""
        return self.nF + 2 * self.H.shape[0]

    def rows(self, active: np.ndarray) -> np.ndarray:
        """The catalogue rows `active` (a mask) as a dense matrix, built on demand: the full
        catalogue is twice the follower samples, most of which never enter."""
        idx = np.flatnonzero(active)
        nH = self.H.shape[0]
        lead = idx[idx < self.nF]
        fol = idx[idx >= self.nF] - self.nF
        side = np.where(fol < nH, -1.0, 1.0)  # -s for H J <= s, +s for H J >= -s
        k = fol % nH
        hk = self.hs[k]
        return np.vstack([self.F[lead], np.hstack([self.H[k] * hk[:, None], (side * hk)[:, None]])])

    def excess(self, z: np.ndarray) -> np.ndarray:
        """Violation of every catalogue row at z: lead rows in their scaled units, follower rows
        as (|H J| - s (1 + ROW_TOL)) relative to s, so that > 0 means "violated"."""
        Gz = self.F @ z
        lead = np.maximum(Gz - self.hi[:self.nF], self.lo[:self.nF] - Gz) - PRIMAL_TOL / 10
        y = self.H @ z[:self.N]
        s = z[self.N]
        scale = max(s, 1e-12)
        return np.concatenate([lead, (y - s * (1 + ROW_TOL)) / scale, (-y - s * (1 + ROW_TOL)) / scale])


def _problem(jm: JerkMap, N: int, D: float, limits: ProfileLimits, tail: float, w_smooth: float,
             w_energy: float, speed_points: int) -> _Problem:
    h = jm.mesh_step
    T = N * h
    H = jm.matrix(N, tail)
    a_n, v_n, x_n, v_sub = jm.kinematics(N, speed_points)
    jcap = limits.max_jerk if limits.max_jerk is not None else _FALLBACK_JMAX
    margin = jcap * (h / speed_points) ** 2 / 8
    col = lambda m: np.zeros((m.shape[0], 1))  # noqa: E731
    # a at nodes 1..N-1 (piecewise linear: exact bounds); v at speed_points points per interval
    # except the last (node N, which carries v_N = 0)
    F = np.vstack([np.hstack([a_n[:-1], col(a_n[:-1])]), np.hstack([v_sub[:-1], col(v_sub[:-1])])])
    lo = np.concatenate([np.full(N - 1, -limits.max_decel), np.zeros(v_sub.shape[0] - 1)])
    hi = np.concatenate([np.full(N - 1, limits.max_accel), np.full(v_sub.shape[0] - 1, limits.max_speed - margin)])
    Aeq = np.vstack([np.append(a_n[-1], 0.0), np.append(v_n[-1], 0.0), np.append(x_n[-1], 0.0)])
    beq = np.array([0.0, 0.0, D])
    # row scaling: x_N's coefficients are ~Dl^3 N^2, H's ~1e-2; rows before the response starts are ~0
    fs = 1.0 / np.abs(F).max(axis=1)
    es = 1.0 / np.abs(Aeq).max(axis=1)
    hrow = np.abs(H).max(axis=1)
    hs = 1.0 / np.maximum(hrow, 1e-3 * hrow.max())
    nH = H.shape[0]
    g_lo = np.concatenate([lo * fs, np.full(nH, -np.inf), np.zeros(nH)])
    g_hi = np.concatenate([hi * fs, np.zeros(nH), np.full(nH, np.inf)])
    nz = N + 1
    lb = np.full(nz, -np.inf)
    ub = np.full(nz, np.inf)
    lb[:N], ub[:N] = -jcap, jcap
    lb[N] = 0.0
    P = np.zeros((nz, nz))
    Dm = np.diff(np.eye(N), axis=0)
    P[:N, :N] += 2 * w_smooth / h * Dm.T @ Dm + 2 * _REGULARISATION * np.eye(N)
    if w_energy:
        P[:N, :N] += 2 * w_energy * jm.delta / T * (H.T @ H)
    c = np.zeros(nz)
    c[N] = 1.0
    return _Problem(N, P, c, Aeq * es[:, None], beq * es, F * fs[:, None], g_lo, g_hi, F.shape[0], H, hs, lb, ub,
                    float(jcap),
                    jm.vehicles, jm.samples_per_step)


def solve_restricted(pb: _Problem, active: np.ndarray, label: str) -> QPResult:
    """The restricted QP (rows `active` of the catalogue) by PIQP's dense interior point through
    `profiles.qp.solve_qp`, which verifies the answer on the restricted problem (its residuals)."""
    A = np.vstack([pb.Aeq, pb.rows(active)])
    lo = np.concatenate([pb.beq, pb.lo[active]])
    hi = np.concatenate([pb.beq, pb.hi[active]])
    return _solve_qp(pb.P, pb.c, A, lo, hi, lb=pb.lb, ub=pb.ub, solver="piqp", label=label)


@dataclass(frozen=True)
class KKTResiduals:
    """Residuals of a solution on the row-scaled full problem (module notes, "Solving")."""

    primal: float             # largest violation of a fixed row, bound or end condition
    follower: float           # largest (|H_i J| - s) / s over every follower sample
    stationarity: float       # inf-norm of the Lagrangian's gradient
    sign: float               # most negative multiplier (as a positive number)
    complementarity: float    # largest multiplier x slack

    def failures(self) -> list[str]:
        out = []
        if not self.primal <= PRIMAL_TOL:
            out.append(f"constraint violation {self.primal:.3g} > {PRIMAL_TOL:g}")
        if not self.follower <= ROW_TOL:
            out.append(f"follower jerk above the bound s by {self.follower:.3g} (relative) > {ROW_TOL:g}")
        if not self.stationarity <= DUAL_TOL:
            out.append(f"stationarity residual {self.stationarity:.3g} > {DUAL_TOL:g}")
        if not self.sign <= DUAL_TOL:
            out.append(f"multiplier of the wrong sign {-self.sign:.3g}")
        if not self.complementarity <= COMPLEMENTARITY_TOL:
            out.append(f"complementarity residual {self.complementarity:.3g} > {COMPLEMENTARITY_TOL:g}")
        return out


def verify_kkt(pb: _Problem, active: np.ndarray, sol: QPResult) -> KKTResiduals:
    """KKT residuals of `sol` (solved with the catalogue rows `active`) for the full problem `pb`.

    Primal feasibility is checked on every row of the catalogue; the multipliers of rows never
    handed to the solver are zero, so the conditions are those of the full problem. Multipliers
    in `profiles.qp`'s convention: the Lagrangian is 1/2 z'Pz + c'z + y'(A z) + w'z, y > 0 where
    the upper side of a row binds, < 0 where the lower does; w likewise for the bounds.
    """
    N = pb.N
    z = sol.x
    J, s = z[:N], z[N]
    neq = pb.Aeq.shape[0]
    y_eq, y_g, w = sol.y[:neq], sol.y[neq:], sol.z
    G, g_lo, g_hi = pb.rows(active), pb.lo[active], pb.hi[active]
    Gz = G @ z
    GF = pb.F @ z
    fixed_viol = max(float(np.max(np.maximum(GF - pb.hi[:pb.nF], pb.lo[:pb.nF] - GF), initial=0.0)),
                     float(np.max(np.abs(pb.Aeq @ z - pb.beq))),
                     float(np.max(np.maximum(z - pb.ub, pb.lb - z))))
    follower = float(np.max(np.abs(pb.H @ J) - s) / max(s, 1e-12))
    grad = pb.P @ z + pb.c + pb.Aeq.T @ y_eq + G.T @ y_g + w
    up, dn = np.maximum(y_g, 0.0), np.maximum(-y_g, 0.0)
    wu, wd = np.maximum(w, 0.0), np.maximum(-w, 0.0)
    # a multiplier pushing on a side that does not exist is of the wrong sign
    sign = float(max(np.max(up[~np.isfinite(g_hi)], initial=0.0), np.max(dn[~np.isfinite(g_lo)], initial=0.0),
                     np.max(wu[~np.isfinite(pb.ub)], initial=0.0), np.max(wd[~np.isfinite(pb.lb)], initial=0.0)))
    comp = max(_slack_products(up, g_hi - Gz), _slack_products(dn, Gz - g_lo),
               _slack_products(wu, pb.ub - z), _slack_products(wd, z - pb.lb))
    return KKTResiduals(fixed_viol, max(follower, 0.0), float(np.max(np.abs(grad))), sign, comp)


def _slack_products(mult: np.ndarray, slack: np.ndarray) -> float:
    finite = np.isfinite(slack)
    return float(np.max(np.abs(mult[finite] * slack[finite]), initial=0.0))


@dataclass
class _Solved:
    """The outcome of the constraint generation at one travel time."""

    z: np.ndarray             # [J (N) m/s^3, s m/s^3]
    sol: QPResult             # the last restricted solve (verified by profiles.qp)
    active: np.ndarray        # catalogue rows in it
    rounds: int
    iterations: int
    solve_time_s: float       # [s]
    residuals: KKTResiduals   # on the full problem


def _seed(pb: _Problem, delta: float) -> np.ndarray:
    """The catalogue rows the constraint generation starts from: follower samples `_SEED_SPACING`
    apart (both sides) and every `_LEAD_SEED`-th lead row."""
    active = np.zeros(pb.size, dtype=bool)
    active[:pb.nF:_LEAD_SEED] = True
    fol = active[pb.nF:].reshape(2, -1)  # a view: [H J <= s, H J >= -s] per sample
    fol[:, ::max(1, int(round(_SEED_SPACING / delta)))] = True
    return active


def _peaks(excess: np.ndarray, bounds: Sequence[int]) -> np.ndarray:
    """Indices of the violated rows that are local maxima of the violation within their group
    (a group: the lead rows, or one side of one vehicle's samples), most violated first, ties by
    index (reproducible). Neighbouring samples of one peak are nearly parallel rows: adding the
    peak alone adds what the others would."""
    e = excess
    left = np.concatenate(([-np.inf], e[:-1]))
    right = np.concatenate((e[1:], [-np.inf]))
    starts = np.asarray(bounds[:-1])
    ends = np.asarray(bounds[1:]) - 1
    left[starts] = -np.inf
    right[ends] = -np.inf
    idx = np.flatnonzero((e > 0) & (e >= left) & (e >= right))
    return idx[np.lexsort((idx, -e[idx]))]


def _solve_time(pb: _Problem, D: float, warm: np.ndarray | None, delta: float) -> _Solved:
    """Constraint generation (module notes) for one travel time; the residuals of the full problem
    are computed, the caller judges them."""
    h = delta * pb.samples_per_step
    label = f"convoy-optimal lead, travel time {pb.N * h:g} s"
    active = _seed(pb, delta)
    if warm is not None:
        active |= warm
    nH = pb.H.shape[0]
    per = nH // pb.vehicles
    bounds = [0, pb.nF, *(pb.nF + per * np.arange(1, 2 * pb.vehicles + 1))]
    t0 = time.perf_counter()
    rounds = iters = 0
    while True:
        rounds += 1
        try:
            sol = solve_restricted(pb, active, label)
        except OptimisationError as exc:
            if exc.status == INFEASIBLE:
                raise InfeasibleProfileError(f"infeasible: no lead profile covers {D:g} m in {pb.N * h:g} s (N = "
                                             f"{pb.N} mesh steps of {h:g} s) under these limits") from None
            raise
        iters += sol.iterations
        excess = pb.excess(sol.x)
        excess[active] = -np.inf
        new = _peaks(excess, bounds)[:_ROWS_PER_ROUND]
        if new.size == 0 or rounds >= _MAX_ROUNDS:
            break
        for d in range(-_PEAK_NEIGHBOURS, _PEAK_NEIGHBOURS + 1):  # a peak moves a little as rows are added
            nb = new + d
            active[nb[(nb >= 0) & (nb < active.size)]] = True
        # follower rows within _NEAR of the bound join too: the restricted optimum moves along
        # nearly flat directions, and left out they would be the next round's violations
        active[pb.nF:] |= excess[pb.nF:] > -_NEAR
        if _DROP:  # follower rows far inside their bound leave: they only cost the next solve
            full = pb.excess(sol.x)
            far = np.zeros_like(active)
            far[pb.nF:] = full[pb.nF:] < -_DROP
            active &= ~far
    return _Solved(sol.x, sol, active, rounds, iters, time.perf_counter() - t0, verify_kkt(pb, active, sol))


def _cap_binding(pb: _Problem, sol: QPResult) -> tuple[bool, int]:
    """Whether the lead's jerk cap binds: intervals at |J_k| = jmax whose bound multiplier
    exceeds `CAP_MULTIPLIER_TOL` (relaxing the cap there would lower the objective)."""
    N = pb.N
    J = sol.x[:N]
    mult = np.abs(sol.z[:N])
    at_cap = (np.abs(J) >= pb.jcap * (1 - 1e-6)) & (mult > CAP_MULTIPLIER_TOL)
    return bool(at_cap.any()), int(at_cap.sum())


def cap_note(active: bool, jcap: float, given: bool = True) -> str:
    """The one-line statement about the lead's jerk cap at the optimum (module notes)."""
    if active:
        where = "" if given else ", a fallback: the limits have no jerk limit"
        return (f"the lead's jerk cap ({jcap:g} m/s^3{where}) binds at the optimum; a larger --jmax "
                f"may lower the followers' jerk")
    return f"the lead's jerk cap ({jcap:g} m/s^3) does not bind at the optimum"


def _check_options(distance: Any, limits: Any, dt: float, mesh_step: float, samples_per_step: Any,
                   speed_points: Any, w_smooth: Any, w_energy: Any, tail: Any) -> tuple[float, int, int]:
    if not isinstance(limits, ProfileLimits):
        raise EvaluationError(f"limits: must be a ProfileLimits, got {type(limits).__name__}")
    try:
        D = float(distance)
    except (TypeError, ValueError):
        raise ProfileError(f"distance: must be a number, got {distance!r}") from None
    if not math.isfinite(D) or D <= 0:
        raise ProfileError(f"distance: must be a finite number > 0 m, got {D:g}")
    k_step = _steps(mesh_step, dt)
    q = _samples(samples_per_step, k_step)
    if isinstance(speed_points, bool) or not (isinstance(speed_points, int) and speed_points >= 1):
        raise EvaluationError(f"speed_points: must be an integer >= 1, got {speed_points!r}")
    for key, w in (("w_smooth", w_smooth), ("w_energy", w_energy), ("tail", tail)):
        if isinstance(w, bool) or not (isinstance(w, (int, float)) and math.isfinite(w) and w >= 0):
            raise EvaluationError(f"{key}: must be a finite number >= 0, got {w!r}")
    return D, k_step, q


def _mesh_intervals(travel_time: Any, h: float) -> int:
    try:
        T_target = float(travel_time)
    except (TypeError, ValueError):
        raise ProfileError(f"travel_time: must be a number, got {travel_time!r}") from None
    if not math.isfinite(T_target) or T_target <= 0:
        raise ProfileError(f"travel_time: must be a finite number > 0 s, got {T_target:g}")
    N = int(math.floor(T_target / h + 1e-9))
    if N < 4:
        raise InfeasibleProfileError(f"infeasible: travel time {T_target:g} s is under 4 mesh steps of {h:g} s")
    return N


def _profile(jm: JerkMap, pb: _Problem, solved: _Solved, D: float, limits: ProfileLimits, k_step: int,
             tail: float, w_smooth: float, w_energy: float, name: str, build_s: float) -> VelocityProfile:
    N, h, dt = pb.N, jm.mesh_step, jm.dt
    J = solved.z[:N]
    # project onto the three end conditions exactly (the solver meets them to its tolerance)
    a_n, v_n, x_n, _ = jm.kinematics(N, 1)
    E = np.vstack([a_n[-1], v_n[-1], x_n[-1]])
    J = J + E.T @ np.linalg.solve(E @ E.T, np.array([0.0, 0.0, D]) - E @ J)
    jt = np.zeros(N * k_step + 1)
    jt[:N * k_step] = np.repeat(J, k_step)
    x, v, a = _exact_kinematics(jt, dt)
    # exact zeros at the stop (the rounding of the cumulative sums is ~1e-13)
    a[-1], v[-1], x[-1] = 0.0, 0.0, D
    v = np.where(np.abs(v) < 1e-9, np.maximum(v, 0.0), v)
    cap_active, cap_n = _cap_binding(pb, solved.sol)
    res = solved.residuals
    desc = (f"min s + {w_smooth:g} sum (dJ)^2/Dl + {w_energy:g} sum_i int j_i^2 dt/T, |j_i| <= s sampled every "
            f"{jm.delta:g} s to T + {tail:g} s")
    meta = {"status": solved.sol.status, "solver": "piqp (dense)", "iterations": solved.iterations,
            "rounds": solved.rounds, "active_samples": int(solved.active[pb.nF:].sum()),
            "active_lead_rows": int(solved.active[:pb.nF].sum()), "samples": int(pb.H.shape[0]),
            "solve_time_s": solved.solve_time_s, "build_time_s": build_s, "objective": desc,
            "qp_worst_peak_jerk_mps3": float(solved.z[N]), "mesh_step_s": h, "mesh_intervals": N,
            "travel_time_exact_s": N * h, "distance_m": D,
            "lead_jerk_cap_mps3": pb.jcap, "lead_jerk_cap_active": cap_active, "lead_jerk_cap_intervals": cap_n,
            "note": cap_note(cap_active, pb.jcap, limits.max_jerk is not None),
            "kkt_primal": res.primal, "kkt_follower": res.follower, "kkt_stationarity": res.stationarity,
            "kkt_complementarity": res.complementarity,
            **{f"limit_{k}": val for k, val in limits.as_dict().items()}}
    return VelocityProfile(t=np.arange(jt.size) * dt, x=x, v=v, a=a, j=jt, name=name, smoothness=2, meta=meta)


def _solve_verified(jm: JerkMap, N: int, D: float, limits: ProfileLimits, tail: float, w_smooth: float,
                    w_energy: float, speed_points: int, warm: np.ndarray | None) -> tuple[_Problem, _Solved]:
    pb = _problem(jm, N, D, limits, tail, w_smooth, w_energy, speed_points)
    solved = _solve_time(pb, D, warm, jm.delta)
    T = N * jm.mesh_step
    fails = solved.residuals.failures()
    if solved.rounds >= _MAX_ROUNDS and solved.residuals.follower > ROW_TOL:
        fails.insert(0, f"constraint generation stopped after {_MAX_ROUNDS} rounds")
    if fails:
        raise OptimisationError(f"convoy-optimal lead, travel time {T:g} s ({D:g} m, N = {N}): the QP's point "
                                "fails verification on the full problem: " + "; ".join(fails), "verification failed")
    return pb, solved


def convoy_optimal_profile(distance: float, limits: ProfileLimits, platoon: Any, travel_time: float, *,
                           dt: float = 1e-3, mesh_step: float = DEFAULT_MESH_STEP,
                           samples_per_step: int = DEFAULT_SAMPLES_PER_STEP, tail: float = DEFAULT_TAIL,
                           w_smooth: float = DEFAULT_W_SMOOTH, w_energy: float = DEFAULT_W_ENERGY,
                           speed_points: int = 2, name: str = "convoy-optimal",
                           jmap: JerkMap | None = None) -> VelocityProfile:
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
    jmap : JerkMap, optional
        A map of this platoon already built (`jerk_map`) with the same dt, mesh_step,
        samples_per_step, covering travel_time + tail; default: built here.

    Returns
    -------
    VelocityProfile
        Uniform dt grid from 0 to N Dl, integrated exactly from the piecewise-constant jerk
        (smoothness 2), at rest at x = distance at the end. ``meta``: ``status``, ``iterations``,
        ``rounds``, ``solve_time_s`` [s] (QP only), ``build_time_s`` [s] (map and matrices),
        ``objective``, ``qp_worst_peak_jerk_mps3`` (the sampled bound s), ``lead_jerk_cap_mps3``,
        ``lead_jerk_cap_active``, ``lead_jerk_cap_intervals``, ``note``, the verified residuals
        ``kkt_*``, ``mesh_step_s``, ``travel_time_exact_s``, and the limits.

    Raises
    ------
    InfeasibleProfileError
        When no profile reaches `distance` in N Dl under the limits (travel time too short).
    profiles.qp.OptimisationError
        When the solution fails its verification (names the travel time and the condition).
    EvaluationError
        Invalid options or a saturating convoy.
    """
    t_build = time.perf_counter()
    D, k_step, q = _check_options(distance, limits, dt, mesh_step, samples_per_step, speed_points, w_smooth,
                                  w_energy, tail)
    h = k_step * dt
    N = _mesh_intervals(travel_time, h)
    if jmap is None:
        jmap = jerk_map(platoon, N * h, dt=dt, mesh_step=h, samples_per_step=q, tail=tail)
    check_map(jmap, dt, h, q)
    pb, solved = _solve_verified(jmap, N, D, limits, float(tail), w_smooth, w_energy, speed_points, None)
    build_s = time.perf_counter() - t_build - solved.solve_time_s
    return _profile(jmap, pb, solved, D, limits, k_step, float(tail), w_smooth, w_energy, name, build_s)


__all__ = ["convoy_optimal_profile", "verify_kkt", "KKTResiduals", "cap_note", "DEFAULT_W_SMOOTH", "DEFAULT_W_ENERGY",
           "ROW_TOL", "PRIMAL_TOL", "DUAL_TOL", "COMPLEMENTARITY_TOL", "CAP_MULTIPLIER_TOL"]
