"""The rest-to-rest optimal-control problem of a lead vehicle, declared in CasADi, solved as what it is.

Problem
-------
States position x [m], speed v [m/s], acceleration a [m/s^2]; control jerk j [m/s^3], piecewise
constant over the N intervals of a time mesh t_0 = 0 < t_1 < ... < t_N = T. Rest to rest::

    x(0) = 0, v(0) = a(0) = 0,   x(T) = D, v(T) = a(T) = 0,
    0 <= v <= max_speed,  -max_decel <= a <= max_accel,  |j| <= max_jerk (if given).

The flow of the triple integrator over an interval of length h is exact (`profiles.kinematics.flow`,
applied to CasADi symbols)::

    x+ = x + v h + a h^2/2 + u h^3/6,   v+ = v + a h + u h^2/2,   a+ = a + u h,

so any solution is a true motion. The acceleration is linear inside an interval, so its bounds
at the nodes bound it everywhere; the speed is quadratic, with Bernstein coefficients (v_k,
v_k + a_k h / 2, v_{k+1}) on [t_k, t_k + h], and a quadratic lies in the convex hull of its
Bernstein coefficients, so 0 <= v_k + a_k h / 2 <= max_speed keeps v within bounds at every
instant (exact, not conservative, where v reaches max_speed with a -> 0).

Convexity at a fixed travel time (issue 13)
-------------------------------------------
On a fixed mesh the states are linear in the jerks, so at a fixed T the integral of j^2 is a QP,
the peak |j| an LP and the VDV surrogate a convex program. In T-normalised variables (time
s = t / T, position xi = x / D, jerk w = u T^3 / D, mesh fractions f = h / T) the constraint
matrix does not depend on T at all; only the bounds do::

    xi(1) = 1, xi'(1) = xi''(1) = 0,   0 <= xi' <= max_speed T / D,
    -max_decel T^2 / D <= xi'' <= max_accel T^2 / D,   |w| <= max_jerk T^3 / D,

and integral j^2 dt = D^2 / T^5 sum f_k w_k^2. So each problem is declared once per mesh
(`ConvexMesh`: CasADi SX symbols for the multiple-shooting form, whose sparse Jacobians and
Hessian are evaluated once; the states are then eliminated, `S` mapping w to the node states)
and re-solved along a front by changing bounds, warm started:

``"jerk"`` (`JerkQP`)
    min sum f_k w_k^2 subject to the condensed rows: a dense QP solved by DAQP
    (`profiles.qp.solve_qp`, in the well-scaled variables d_k = w_k f_k); along a front one DAQP
    workspace is kept (`profiles.qp.QPModel`) and only its bounds change, so each point starts
    from the previous one's working set and factorisation; PIQP if DAQP fails.
``"peak-jerk"`` (`PeakJerkLP`)
    min s subject to -s <= w_k <= s and the rows: an LP, one HiGHS model (dual simplex, in a
    sparse form with the node speeds, accelerations and jerks as variables, the limits as their
    bounds) re-solved with changed bounds from the previous basis (`profiles.qp.LPModel`). Where
    several profiles share the least peak |j| the simplex returns a vertex; a second stage
    picking the least integral of j^2 among them (as the former IPOPT objective's 1e-6
    tie-break did) changed that integral by < 1e-7 relative on the paper's trip (measured along
    a 20-point front) and doubled the cost, so it is not done.
``"vdv"`` (`VdvTranscription`)
    integral of a_hp^4 dt, a_hp the acceleration through the 1 Hz two-pole Butterworth
    high-pass of the paper's band limiting, integrated by Simpson's rule between nodes and
    mid-intervals, on the multiple-shooting form (filter states as variables): a primal-dual
    interior point on its banded KKT systems (`profiles._vdv_ipm`, Riccati recursion over the
    stages), started from the jerk QP's optimum on the same mesh; IPOPT on the same
    transcription if it does not converge or its answer fails verification. Either answer is
    verified against CasADi's derivatives of the declaration (why not IPOPT first: see the class).

The mesh used by `profiles.optimal` is the time-optimal mesh (`profiles.mintime`) stretched to
T: the time-optimal motion slowed by T_min / T then lies on it and satisfies every limit, so the
problem is feasible for every T >= T_min.

Every returned solution is verified (`profiles.qp`: primal violation, stationarity and duality
gap below stated tolerances), else `OptimisationError` naming the travel time.

References
----------
Tamilarasan, S., Guvenc, L., "Impact of Different Desired Velocity Profiles and Controller Gains on
Convoy Driveability of CACC Operated Platoons", SAE 2017-01-0111, eq. (4) (VDV).
J. Andersson et al., "CasADi: a software framework for nonlinear optimization and optimal
control", Math. Prog. Comp. 11 (2019). D. Arnstroem, A. Bemporad, D. Axehill, "A dual
active-set solver for embedded quadratic programming using recursive LDL' updates", IEEE TAC 67
(2022) (DAQP). Q. Huangfu, J. Hall, "Parallelizing the dual revised simplex method", Math. Prog.
Comp. 10 (2018) (HiGHS).
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import ProfileError
from .kinematics import flow
from .limits import OBJECTIVES, ProfileLimits
from .qp import MAX_ITER, SOLVED, LPModel, OptimisationError, QPModel, QPResult, solve_qp

#: Comfort objectives (minimised at a fixed travel time).
COMFORT_OBJECTIVES = ("jerk", "peak-jerk", "vdv")

#: Statuses accepted as a solution (`profiles.qp.SOLVED`; IPOPT's "Solve_Succeeded" for the VDV).
ACCEPTED_STATUSES = (SOLVED, "Solved_To_Acceptable_Level")

#: Band-limiting high-pass of `profiles.comfort` ("band"): two-pole Butterworth at 1 Hz.
_HP_OMEGA = 2 * math.pi * 1.0
_HP_ZETA = math.sqrt(2) / 2

#: Largest accepted complementarity gap of IPOPT's VDV answer, relative to 1 + |grad f . x| (= 1 +
#: 4 f for this quartic) of the objective scaled to ~1 (`profiles.qp.residuals`), so the
#: surrogate is within a few 1e-6 of its optimum. An interior point stops with a gap of about its
#: barrier parameter times the number of bounds: IPOPT (tol 1e-9) left 5e-9 to 1.2e-8 on the
#: paper's trip at N = 200, and the gap grows with N.
IPOPT_GAP_TOL = 1e-6

_INF = math.inf
_IPOPT_QUIET = {"print_level": 0, "sb": "yes", "print_timing_statistics": "no"}
#: Most solves of the VDV problem with the objective rescaled (see `VdvTranscription.solve`).
_RESCALE_ROUNDS = 4
#: Iteration cap of the VDV problem's banded interior point (`profiles._vdv_ipm`); it took 12-35 on
#: the paper's trip (T = 54.5-80 s, with and without a jerk limit), IPOPT is tried past it.
IPM_MAX_ITER = 100
#: Dual tolerances of the interior point's stopping test (`profiles._vdv_ipm.VdvProblem.solve`), tried
#: in turn while its answer fails verification: its test is in scaled variables, the check in
#: physical ones, so a converged answer can still miss the check's 1e-8 (measured once in 64
#: random trips: 2.3e-8 at 362 m, 69.2 s); 100 times tighter it passes, then IPOPT.
IPM_DUAL_TOLS = (1e-9, 1e-11)
#: Largest accepted complementarity gap of the interior point's VDV answer (as `IPOPT_GAP_TOL`):
#: it stops at a gap of 1e-10 of the scaled surrogate (`profiles._vdv_ipm.GAP_REL_TOL`), so the
#: test of `profiles.qp` applies unchanged.
IPM_GAP_TOL = 1e-8


@dataclass(frozen=True)
class OCP:
    """A rest-to-rest optimal-control problem, independent of how it is transcribed.

    Parameters
    ----------
    distance : float [m]
        Distance between the two stops, > 0.
    limits : ProfileLimits
        Speed [m/s], acceleration [m/s^2], deceleration [m/s^2] and optional jerk [m/s^3] limits.
    objective : str
        One of `OBJECTIVES`.
    """

    distance: float
    limits: ProfileLimits
    objective: str = "jerk"


def build_ocp(distance: float, limits: ProfileLimits, objective: str = "jerk") -> OCP:
    """Declare the problem of the module notes (validated); see `OCP` for the parameters."""
    from .ranges import check

    d = check("distance", distance)
    if not isinstance(limits, ProfileLimits):
        raise ProfileError(f"limits: must be a ProfileLimits, got {type(limits).__name__}")
    if objective not in OBJECTIVES:
        raise ProfileError(f"objective: must be one of {', '.join(OBJECTIVES)}, got {objective!r}")
    return OCP(d, limits, objective)


@dataclass(frozen=True, eq=False)
class MeshSolution:
    """A motion on a mesh: node states, interval jerks and the solver's report.

    ``h`` [s] (N), ``x`` [m], ``v`` [m/s], ``a`` [m/s^2] (N + 1 nodes), ``u`` [m/s^3] (N).
    ``status`` is the solver's status (`ACCEPTED_STATUSES` when solved), ``iterations`` its
    iteration count, ``solve_time_s`` the wall time of the solve [s], ``objective_value`` the
    optimum in physical units. ``extra`` keeps what a warm start needs (``"qp"``: the
    `profiles.qp.QPResult` in normalised variables).
    """

    h: np.ndarray
    x: np.ndarray
    v: np.ndarray
    a: np.ndarray
    u: np.ndarray
    status: str
    iterations: int
    solve_time_s: float
    objective_value: float
    extra: dict = field(default_factory=dict)

    @property
    def travel_time(self) -> float:
        """Sum of the interval lengths [s]."""
        return float(np.sum(self.h))

    @property
    def success(self) -> bool:
        return self.status in ACCEPTED_STATUSES


@functools.lru_cache(maxsize=8)
def _declaration(n: int):
    """The CasADi declaration on N intervals, as a function of the mesh fractions f (module notes).

    Variables: the node states x, v, a at nodes 1..N (node 0 is the start at rest) and the jerks
    u, all T-normalised. Returns a `casadi.Function` f -> (d dyn / d states, d dyn / d u,
    d path / d states, d end / d states, d^2 energy / d u^2), sparse; every expression is linear
    (quadratic for the energy), so these matrices are the whole problem.
    """
    import casadi as ca

    Xs, Vs, As = (ca.SX.sym(s, n) for s in "xva")
    U, F = ca.SX.sym("u", n), ca.SX.sym("f", n)
    X, V, A = (ca.vertcat(ca.SX.zeros(1), s) for s in (Xs, Vs, As))
    xn, vn, an = flow(X[:-1], V[:-1], A[:-1], U, F)
    states = ca.vertcat(Xs, Vs, As)
    dyn = ca.vertcat(Xs - xn, Vs - vn, As - an)
    path = ca.vertcat(Vs[:-1], V[:-1] + A[:-1] * F / 2, As[:-1])  # node speeds, Bernstein mid, node accels
    end = ca.vertcat(Xs[-1], Vs[-1], As[-1])
    energy = ca.sum1(U**2 * F)
    return ca.Function(f"mesh{n}", [F], [ca.jacobian(dyn, states), ca.jacobian(dyn, U), ca.jacobian(path, states),
                                          ca.jacobian(end, states), ca.hessian(energy, U)[0]])


def _dense(m: Any) -> np.ndarray:
    """A sparse casadi.DM as a dense numpy array (DM.full() is ~100x slower on 600 x 600)."""
    rows, cols = m.sparsity().get_triplet()
    out = np.zeros(m.shape)
    out[np.asarray(rows, dtype=int), np.asarray(cols, dtype=int)] = np.asarray(m.nonzeros())
    return out


def _condense(d_s: np.ndarray, d_u: np.ndarray) -> np.ndarray:
    """S with states = S u from the dynamics rows d_s states + d_u u = 0 (states ordered x, v, a).

    The rows of node k + 1 read state_{k+1} - Phi_k state_k - Gamma_k u_k = 0: block forward
    substitution over the nodes, O(N^2), reading Phi_k and Gamma_k off the declared Jacobians
    (dense: a sparse solver would cost scipy.sparse's second of import time in the command line).
    """
    n = d_u.shape[1]
    out = np.zeros((3, n, n))  # (component, node 1..N, jerk)
    prev = np.zeros((3, n))
    for k in range(n):
        rows = np.array([k, n + k, 2 * n + k])
        cur = -d_u[rows, k][:, None] * (np.arange(n) == k)[None, :]
        if k:
            cur = cur - d_s[np.ix_(rows, rows - 1)] @ prev
        out[:, k] = cur
        prev = cur
    return out.reshape(3 * n, n)


class ConvexMesh:
    """The condensed rest-to-rest constraints on one mesh, in T-normalised variables (module notes).

    Parameters
    ----------
    fractions : array (N)
        Interval lengths as fractions of the travel time (sum 1).

    Attributes
    ----------
    S : array (3N, N)
        Node states (xi, xi', xi'' at nodes 1..N, in that order) as a linear map of the jerks w.
    A : array (3 + 3N - 2, N)
        Rows: the end conditions (3), node speeds (N - 1), Bernstein mid-interval speeds (N),
        node accelerations (N - 1).
    P : array (N, N)
        Hessian of sum f_k w_k^2 (= 2 diag f).
    """

    def __init__(self, fractions: np.ndarray):
        f = np.asarray(fractions, dtype=float)
        n = self.n = f.size
        self.fractions = f
        d_s, d_u, p_s, e_s, hess = (_dense(m) for m in _declaration(n)(f))
        self.S = _condense(d_s, d_u)
        self.sparse_rows = (d_s, d_u, p_s, e_s)  # the uncondensed (multiple-shooting) rows, for the LP
        self.A = np.vstack([e_s @ self.S, p_s @ self.S])
        self.P = hess
        self._rows = (n - 1, n, n - 1)

    def bounds(self, ocp: OCP, T: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(l, u) of the rows of `A` and the jerk bound |w| <= (third) at travel time T [s]."""
        lim, D = ocp.limits, ocp.distance
        vn = lim.max_speed * T / D
        nv, nm, na = self._rows
        lo = np.concatenate([[1.0, 0.0, 0.0], np.zeros(nv + nm), np.full(na, -lim.max_decel * T * T / D)])
        hi = np.concatenate([[1.0, 0.0, 0.0], np.full(nv + nm, vn), np.full(na, lim.max_accel * T * T / D)])
        jn = _INF if lim.max_jerk is None else lim.max_jerk * T**3 / D
        return lo, hi, np.full(self.n, jn)

    def solution(self, ocp: OCP, T: float, w: np.ndarray, status: str, iterations: int, wall: float,
                 objective: float, extra: dict) -> MeshSolution:
        """The physical motion of normalised jerks w at travel time T [s] (end state set exactly)."""
        n, D = self.n, ocp.distance
        s = self.S @ w
        x = np.concatenate(([0.0], D * s[:n]))
        v = np.concatenate(([0.0], D / T * s[n:2 * n]))
        a = np.concatenate(([0.0], D / T**2 * s[2 * n:]))
        x[-1], v[-1], a[-1] = D, 0.0, 0.0  # the end conditions hold to rounding: state them exactly
        return MeshSolution(self.fractions * T, x, v, a, D / T**3 * w, status, iterations, wall, objective, extra)


def _label(T: float) -> str:
    return f"travel time {T:.4f} s"


class JerkQP:
    """Minimum integral of j^2 at a travel time T on a `ConvexMesh`: a dense QP for DAQP (module notes).

    The variables handed to the solver are the changes of normalised acceleration over each
    interval, d_k = w_k f_k, rather than the jerks w_k: on a mesh with intervals of very different
    lengths (a 2.6 ms jerk phase beside 6 s ones, as on the stand-in mesh of a motion without a
    jerk limit) the jerks differ by 1e5 in size and DAQP then reported a feasible problem
    infeasible; the d_k are all of the size of the acceleration range. Energy: sum d_k^2 / f_k.
    When DAQP fails, PIQP (interior point, `RETRY_ITER` iterations at most) is tried before the
    failure is reported (measured: it solved that stand-in mesh in 32 iterations).
    """

    #: Iteration cap of the PIQP retry.
    RETRY_ITER = 500

    def __init__(self, mesh: ConvexMesh):
        self.mesh = mesh
        f = mesh.fractions
        self._A = mesh.A / f[None, :]
        self._P = np.diag(2.0 / f)
        self._model: QPModel | None = None

    def solve(self, ocp: OCP, T: float, warm: QPResult | None = None, max_iter: int = 10_000) -> MeshSolution:
        """Solve at T [s]: cold without ``warm``; from ``warm``'s working set otherwise.

        When ``warm`` is the last answer of this problem's DAQP workspace (`profiles.qp.QPModel`:
        the previous point of a front), only the bounds change and DAQP continues from its
        working set and factorisation (a hot start); any other ``warm`` gives DAQP its multipliers
        (`profiles.qp.solve_qp`). Either way the first solve of a front is cold, so the same input
        gives the same output whatever was solved before.
        """
        m = self.mesh
        f = m.fractions
        lo, hi, jn = m.bounds(ocp, T)
        args = (self._P, np.zeros(m.n), self._A, lo, hi)
        eq = lo == hi
        if self._model is None or not np.array_equal(self._model.equality, eq):
            self._model = QPModel(self._P, np.zeros(m.n), self._A, eq)
        try:
            if warm is None or warm is self._model.last:
                r = self._model.solve(lo, hi, -jn * f, jn * f, cold=warm is None, label=_label(T), max_iter=max_iter)
            else:
                r = solve_qp(*args, lb=-jn * f, ub=jn * f, warm=warm, solver="daqp", label=_label(T),
                             max_iter=max_iter)
        except OptimisationError as exc:
            if exc.status == MAX_ITER:  # the caller's cap: respected, not retried
                raise
            try:
                r = solve_qp(*args, lb=-jn * f, ub=jn * f, solver="piqp", label=_label(T),
                             max_iter=min(max_iter, self.RETRY_ITER))
            except OptimisationError:
                raise exc from None
        value = ocp.distance**2 / T**5 * r.objective  # 1/2 d' P d = sum f w^2
        return m.solution(ocp, T, r.x / f, r.status, r.iterations, r.solve_time_s, value, {"qp": r})


class PeakJerkLP:
    """Minimum peak |j| at a travel time T on a `ConvexMesh`: an LP for HiGHS (module notes).

    HiGHS is a sparse simplex, so the LP keeps the dynamics as rows (the dense condensed rows
    made each solve ~5x slower, measured) but in the smallest such form, in the T-normalised
    variables of the module notes: the node speeds and accelerations v_1..v_N, a_1..a_N (start at
    rest, so node 0 has no variables), the jerks w_0..w_{N-1} and the peak s, with

    * dynamics rows a_{k+1} = a_k + f_k w_k and v_{k+1} = v_k + f_k a_k + f_k^2 w_k / 2;
    * one row for the position, sum_k f_k v_k + f_k^2 a_k / 2 + f_k^3 w_k / 6 = 1 (the
      position's own dynamics summed: it enters nowhere else);
    * the node speed and acceleration limits (and v_N = a_N = 0) as bounds of the variables;
    * Bernstein mid-interval speeds v_k + f_k a_k / 2 in [0, max_speed T / D] (k >= 1; the
      first is identically 0), and -s <= w_k <= s.

    601 variables and 1000 rows for N = 200, against 801 and 1601 for the multiple-shooting form
    with every bound a row: the cold first solve took 30 % fewer simplex iterations and each
    warm re-solve less time (measured, `benchmarks/bench_optimise.py`). The answer's jerks are
    mapped back through `ConvexMesh.solution` (states from the exact condensed map).
    """

    def __init__(self, mesh: ConvexMesh):
        n = self.n = mesh.n
        self.mesh = mesh
        f = mesh.fractions
        iv, ia, iw, js = np.arange(n), n + np.arange(n), 2 * n + np.arange(n), 3 * n  # v_{k+1}, a_{k+1}, w_k, s
        rows, cols, vals = [], [], []

        def put(r, c, v):
            rows.append(np.broadcast_to(r, np.shape(c)).ravel())
            cols.append(np.asarray(c).ravel())
            vals.append(np.broadcast_to(v, np.shape(c)).astype(float).ravel())

        k = np.arange(n)
        # a_{k+1} - a_k - f_k w_k = 0 (rows 0..N-1); a_0 = 0 has no variable
        put(k, ia[k], 1.0)
        put(k[1:], ia[k[1:] - 1], -1.0)
        put(k, iw[k], -f)
        # v_{k+1} - v_k - f_k a_k - f_k^2 / 2 w_k = 0 (rows N..2N-1)
        put(n + k, iv[k], 1.0)
        put(n + k[1:], iv[k[1:] - 1], -1.0)
        put(n + k[1:], ia[k[1:] - 1], -f[1:])
        put(n + k, iw[k], -f**2 / 2)
        # position: sum f_k v_k + f_k^2 / 2 a_k + f_k^3 / 6 w_k = 1 (row 2N)
        put(2 * n, iv[k[1:] - 1], f[1:])
        put(2 * n, ia[k[1:] - 1], f[1:] ** 2 / 2)
        put(2 * n, iw[k], f**3 / 6)
        # Bernstein speeds of intervals 1..N-1 (rows 2N+1..3N-1)
        kb = k[1:]
        put(2 * n + kb, iv[kb - 1], 1.0)
        put(2 * n + kb, ia[kb - 1], f[kb] / 2)
        # w_k - s <= 0 (rows 3N..4N-1), w_k + s >= 0 (rows 4N..5N-1)
        put(3 * n + k, iw[k], 1.0)
        put(3 * n + k, np.full(n, js), -1.0)
        put(4 * n + k, iw[k], 1.0)
        put(4 * n + k, np.full(n, js), 1.0)
        r, c, v = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
        A = np.zeros((5 * n, 3 * n + 1))
        np.add.at(A, (r, c), v)
        self._lp = LPModel(A)
        self._c = np.zeros(3 * n + 1)
        self._c[js] = 1.0

    def bounds(self, ocp: OCP, T: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(l, u) of the LP's rows and (lb, ub) of its variables at travel time T [s] (class notes)."""
        n, lim, D = self.n, ocp.limits, ocp.distance
        vn, an, dn = lim.max_speed * T / D, lim.max_accel * T * T / D, lim.max_decel * T * T / D
        jn = _INF if lim.max_jerk is None else lim.max_jerk * T**3 / D
        l = np.concatenate([np.zeros(2 * n), [1.0], np.zeros(n - 1), np.full(n, -_INF), np.zeros(n)])
        u = np.concatenate([np.zeros(2 * n), [1.0], np.full(n - 1, vn), np.zeros(n), np.full(n, _INF)])
        lb = np.concatenate([np.zeros(n), np.full(n, -dn), np.full(n, -jn), [0.0]])
        ub = np.concatenate([np.full(n, vn), np.full(n, an), np.full(n, jn), [_INF]])
        lb[n - 1] = ub[n - 1] = lb[2 * n - 1] = ub[2 * n - 1] = 0.0  # v_N = a_N = 0
        return l, u, lb, ub

    def solve(self, ocp: OCP, T: float, max_iter: int = 100_000, warm: bool = True) -> MeshSolution:
        """Least peak |j| at T [s]; HiGHS starts from the previous solve's basis (``warm``) or cold."""
        m, n = self.mesh, self.n
        l, u, lb, ub = self.bounds(ocp, T)
        lp = self._lp.solve(self._c, l, u, lb, ub, label=_label(T), max_iter=max_iter, cold=not warm)
        value = ocp.distance / T**3 * lp.x[-1]
        return m.solution(ocp, T, lp.x[2 * n:3 * n], lp.status, lp.iterations, lp.solve_time_s, value, {"lp": lp})


def _expm_stack(a: np.ndarray) -> np.ndarray:
    """exp of each matrix of a stack (K, m, m) of small matrices, by scaling and squaring.

    Each matrix is scaled by a power of two to an infinity norm <= 1/4, its exponential summed
    as the Taylor polynomial of degree 16 (Horner form; the remainder is below 0.25^17 / 17!
    ~ 5e-25 relative) and squared back (Higham, "Functions of Matrices", SIAM 2008, sec. 10.3).
    Written out rather than `scipy.linalg.expm` because that call cost 6-12 ms apiece on the
    shared benchmark machine (its BLAS threads woken for a 4 x 4 product; 0.1 ms with one
    thread), against ~0.1 ms here for a whole mesh's matrices in one batch.
    """
    a = np.asarray(a, dtype=float)
    norm = np.abs(a).sum(axis=2).max(axis=1)
    with np.errstate(divide="ignore"):
        s = np.maximum(0, np.ceil(np.log2(np.maximum(norm, 1e-300) / 0.25))).astype(int)
    x = a * np.ldexp(1.0, -s)[:, None, None]  # exact: a power of two
    eye = np.broadcast_to(np.eye(a.shape[1]), a.shape)
    e = eye.copy()
    for k in range(16, 0, -1):
        e = eye + (x @ e) / k
    for r in range(int(s.max(initial=0))):
        more = s > r
        e[more] = e[more] @ e[more]
    return e


def _filter_maps(h: np.ndarray) -> np.ndarray:
    """Exact discrete maps of the 1 Hz high-pass driven by a(t) = a_k + u_k tau, per interval.

    The filter z' = F z + e2 a (controllable form of s^2 / (s^2 + 2 zeta w s + w^2), output
    a - w^2 z1 - 2 zeta w z2) is augmented with a' = u, u' = 0, and the 4x4 matrix exponential
    (`_expm_stack`) gives z(tau) = P_zz z_k + P_za a_k + P_zu u_k. Returns shape (N, 2, 2, 4):
    for each interval the rows of z at tau = h/2 and tau = h ([P_zz | P_za | P_zu]).
    """
    w, zeta = _HP_OMEGA, _HP_ZETA
    m = np.zeros((4, 4))
    m[0, 1] = 1.0
    m[1, 0], m[1, 1], m[1, 2] = -w * w, -2 * zeta * w, 1.0
    m[2, 3] = 1.0
    h = np.asarray(h, dtype=float)
    # one exponential per distinct length (a mesh has a few), as 15 decimals of a second tell them apart
    keys, first, inverse = np.unique(np.round(h, 15), return_index=True, return_inverse=True)
    hs = h[first]
    e = _expm_stack(np.concatenate([m[None] * (hs / 2)[:, None, None], m[None] * hs[:, None, None]]))
    u = keys.size
    return np.stack([e[:u, :2], e[u:, :2]], axis=1)[inverse.ravel()]


def _stats(solver: Any, t0: float) -> tuple[str, int, float]:
    st = solver.stats()
    return str(st.get("return_status", "unknown")), int(st.get("iter_count", -1)), time.perf_counter() - t0


def _ipopt_options(warm: bool, max_iter: int, linear: bool = False, quadratic: bool = False) -> dict:
    ipopt = {**_IPOPT_QUIET, "tol": 1e-9, "constr_viol_tol": 1e-9, "max_iter": max_iter,
             "mu_strategy": "adaptive"}
    if linear:  # constraints linear in the variables: evaluate their Jacobian once
        ipopt.update({"jac_c_constant": "yes", "jac_d_constant": "yes"})
    if quadratic:  # and a quadratic objective: the Hessian too
        ipopt["hessian_constant"] = "yes"
    if warm:
        ipopt.update({"warm_start_init_point": "yes", "warm_start_bound_push": 1e-9,
                      "warm_start_bound_frac": 1e-9, "warm_start_slack_bound_push": 1e-9,
                      "warm_start_slack_bound_frac": 1e-9, "warm_start_mult_bound_push": 1e-9,
                      "mu_init": 1e-5})
    return {"ipopt": ipopt, "print_time": False, "error_on_fail": False}


def _state_bounds(ocp: OCP, n: int) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Bounds of x, v, a (N + 1 nodes) and u (N) for the rest-to-rest problem."""
    lim = ocp.limits
    lx, ux = np.full(n + 1, -_INF), np.full(n + 1, _INF)
    lx[0] = ux[0] = 0.0
    lx[-1] = ux[-1] = ocp.distance
    lv, uv = np.zeros(n + 1), np.full(n + 1, lim.max_speed)
    uv[0] = uv[-1] = 0.0
    la, ua = np.full(n + 1, -lim.max_decel), np.full(n + 1, lim.max_accel)
    la[0] = ua[0] = la[-1] = ua[-1] = 0.0
    jmax = _INF if lim.max_jerk is None else lim.max_jerk
    lu, uu = np.full(n, -jmax), np.full(n, jmax)
    return [lx, lv, la, lu], [ux, uv, ua, uu]


class VdvTranscription:
    """Fixed-mesh transcription minimising the VDV surrogate at a given travel time, for IPOPT.

    Parameters of the compiled NLP: the interval lengths h [s] (N), an objective scale (1) and
    the filter maps of `_filter_maps` (16 N). Variables: x, v, a (N + 1), u (N) and the filter
    states z1, z2 (N + 1).

    Objective: the integral of a_hp^4 dt, where a_hp is the acceleration through the 1 Hz
    two-pole Butterworth high-pass of the paper's 1-32 Hz band limiting (`profiles.comfort`,
    "band"), integrated exactly between nodes (filter states are variables, propagated by the
    matrix exponential) and sampled at nodes and mid-intervals (Simpson's rule). The 32 Hz
    low-pass is left out: its effect below 1 Hz is < 0.1 %, and on intervals of ~0.3 s it cannot
    be resolved anyway. The VDV that `profiles.optimal` reports is `profiles.comfort.vdv` of the
    1 ms resampled acceleration, never this surrogate.

    Why IPOPT still (measured on 2026-12-16, same mesh and start, the jerk QP's optimum): the
    problem is convex, but neither alternative tried held the same optimum faster and reliably.
    A conic form for Clarabel (power cones t >= a_hp^4) reached it (to 2.5e-8) about 3x faster,
    but only with the cone variables scaled to the answer; otherwise it stopped with
    "insufficient progress" or an "almost solved" point 76x off (caught by verification).
    Newton's method on the condensed quartic, each step a QP, reached it (1e-8 lower) in 14 steps,
    but took 1.3-3.8x IPOPT's time with PIQP for the steps, and DAQP declared those flat-bottomed
    QPs infeasible or cycled.

    Measured again on the condensed form (2026-12-16, the paper's trip at T = 56, 62 and 80 s,
    with and without a jerk limit; the prototype is not kept): a_hp at the Simpson points is an
    exact linear map M of the N jerks (the filter maps of `_filter_maps` composed over the
    intervals; it reproduced this transcription's surrogate to 1e-13), so the problem is
    min sum c (M u)^4 under the jerk QP's condensed rows, with gradient 4 M' c (Mu)^3 and Hessian
    12 M' diag(c (Mu)^2) M in closed form. Newton's method from the jerk QP's optimum with a QP a
    step (DAQP warm started from the previous working set, a proximal term of 1e-10 of the mean
    diagonal, Armijo backtracking) reached IPOPT's optimum (7e-9 lower, KKT residuals verified:
    dual 2e-9) in 16 steps, but took 0.75-1.0 s, no less than IPOPT: the start is 600x above the
    optimum in surrogate, and DAQP costs 13-29 ms a step with a dense Hessian (1.3 ms with a
    diagonal one). Solving each step in q = L'p (H = LL', so DAQP sees an identity Hessian) made
    the rows ill-conditioned (the Hessian's condition number is ~1e26 where a_hp vanishes, at
    rest and cruising): DAQP declared 4 of 5 steps' QPs infeasible. A primal active-set step in
    numpy (one dense KKT solve per working-set change) started from the jerk optimum's
    degenerate working set and needed 160-211 changes (dropping every negative multiplier at
    once) or did not settle (one at a time). The cost that remains in IPOPT's solve is its
    iterations (97-164 over the rescaling rounds); the filter maps are computed once per solve.

    Hence the interior point of `profiles._vdv_ipm` (measured 2026-12-16, same start): 12-35
    iterations where IPOPT took 97-164, each a Riccati recursion over the 200 stages (~0.2 ms
    compiled) and a few dozen numpy operations, where IPOPT spent ~9 ms an iteration; its optimum
    7e-9 below IPOPT's at T = 62 s (IPOPT stops at a looser gap), its residuals checked by the same
    test as IPOPT's (`_verify`) with the gap tolerance of the QPs.
    """

    def __init__(self, objective: str = "vdv", n_intervals: int = 200, max_iter: int = 3000):
        import casadi as ca

        if objective != "vdv":
            raise ProfileError(f"objective: VdvTranscription minimises vdv, got {objective!r}")
        n = self.n = int(n_intervals)
        self.objective = objective
        self.max_iter = int(max_iter)
        X, V, A = (ca.SX.sym(s, n + 1) for s in "xva")
        U = ca.SX.sym("u", n)
        H, scale = ca.SX.sym("h", n), ca.SX.sym("scale")
        xn, vn, an = flow(X[:-1], V[:-1], A[:-1], U, H)
        g = [X[1:] - xn, V[1:] - vn, A[1:] - an, V[:-1] + A[:-1] * H / 2]
        Z1, Z2 = ca.SX.sym("z1", n + 1), ca.SX.sym("z2", n + 1)
        P = ca.SX.sym("P", n, 16)
        variables = [X, V, A, U, Z1, Z2]
        params = [H, scale, ca.vec(P)]
        w, zeta = _HP_OMEGA, _HP_ZETA

        def out(z1, z2, acc):
            return acc - w * w * z1 - 2 * zeta * w * z2

        def prop(r0, z1, z2, acc, u):  # row r0 of the flattened (2 taus x 2 rows x 4 cols)
            return [P[:, r0 + 4 * i] * z1 + P[:, r0 + 4 * i + 1] * z2 + P[:, r0 + 4 * i + 2] * acc
                    + P[:, r0 + 4 * i + 3] * u for i in range(2)]

        z1k, z2k, ak = Z1[:-1], Z2[:-1], A[:-1]
        zm1, zm2 = prop(0, z1k, z2k, ak, U)
        ze1, ze2 = prop(8, z1k, z2k, ak, U)
        g += [Z1[1:] - ze1, Z2[1:] - ze2]
        y0, ym, y1 = out(z1k, z2k, ak), out(zm1, zm2, ak + U * H / 2), out(Z1[1:], Z2[1:], A[1:])
        f = scale * ca.sum1(H / 6 * (y0**4 + 4 * ym**4 + y1**4))
        self._nlp = {"x": ca.vertcat(*variables), "p": ca.vertcat(*params), "f": f, "g": ca.vertcat(*g)}
        self._solvers: dict[bool, Any] = {}  # IPOPT, compiled on first need (the fallback)
        self._measure = ca.Function("measure", [self._nlp["x"], self._nlp["p"]], [f])
        # for verification: the objective's gradient and the (constant) Jacobian of the linear rows
        self._kkt = ca.Function("kkt", [self._nlp["x"], self._nlp["p"]],
                                [ca.gradient(f, self._nlp["x"]), ca.jacobian(self._nlp["g"], self._nlp["x"])])
        self._sizes = [n + 1, n + 1, n + 1, n, n + 1, n + 1]

    def _ipopt(self, warm: bool) -> Any:
        """IPOPT on the transcription (warm-start options or not), compiled once."""
        if warm not in self._solvers:
            import casadi as ca

            self._solvers[warm] = ca.nlpsol(f"vdv{self.n}_{warm}", "ipopt", self._nlp,
                                            _ipopt_options(warm, self.max_iter, linear=True))
        return self._solvers[warm]

    def _params(self, h: np.ndarray, scale: float, maps: np.ndarray | None = None) -> np.ndarray:
        """The NLP's parameters; ``maps`` `_filter_maps` of h when already computed (one solve's rounds share them)."""
        if maps is None:
            maps = _filter_maps(h)  # (N, tau, row, col) -> columns r0 + 4 i + c with r0 = 8 tau + 4 row
        return np.concatenate([h, [scale], maps.reshape(self.n, 16).ravel(order="F")])

    def _bounds(self, ocp: OCP) -> dict:
        n = self.n
        lo, hi = _state_bounds(ocp, n)
        zl, zu = np.full(n + 1, -_INF), np.full(n + 1, _INF)
        zl[0] = zu[0] = 0.0  # the filter starts from rest with the vehicle
        lo += [zl, zl]
        hi += [zu, zu]
        return {"lbx": np.concatenate(lo), "ubx": np.concatenate(hi),
                "lbg": np.concatenate([np.zeros(3 * n), np.zeros(n), np.zeros(2 * n)]),
                "ubg": np.concatenate([np.zeros(3 * n), np.full(n, ocp.limits.max_speed), np.zeros(2 * n)])}

    def _verify(self, x0: np.ndarray, p: np.ndarray, bounds: dict, lam_g: np.ndarray, lam_x: np.ndarray,
                label: str, solver: str, gap_tol: float) -> Any:
        """`profiles.qp.residuals` of the pair against CasADi's gradient and Jacobian of the declared problem."""
        from .qp import SparseRows, check, residuals

        grad, jac = self._kkt(x0, p)
        rows, cols = jac.sparsity().get_triplet()
        J = SparseRows.from_triplets(jac.shape, rows, cols, np.asarray(jac.nonzeros()))
        kkt = residuals(None, np.asarray(grad).ravel(), J, bounds["lbg"], bounds["ubg"], x0, lam_g, lam_x,
                        bounds["lbx"], bounds["ubx"])
        check(kkt, label, solver, gap_tol=gap_tol)
        return kkt

    def _start(self, guess: MeshSolution, maps: np.ndarray) -> np.ndarray:
        """Stage variables (N + 1, 6) of the guess (x, v, a, z1, z2, u), its filter states propagated
        through the exact maps when it has none."""
        n = self.n
        w0 = np.zeros((n + 1, 6))
        w0[:, 0], w0[:, 1], w0[:, 2] = guess.x, guess.v, guess.a
        w0[:n, 5] = guess.u
        z = guess.extra.get("z")
        if z is not None:
            w0[:, 3], w0[:, 4] = z
            return w0
        full = maps[:, 1].reshape(n, 8).tolist()  # z at the end of each interval: rows [P_zz | P_za | P_zu]
        a, u = guess.a.tolist(), guess.u.tolist()
        z1 = z2 = 0.0
        out = [(0.0, 0.0)]
        for k in range(n):  # a recursion of scalars: numpy's per-call cost would be most of it
            p = full[k]
            z1, z2 = (p[0] * z1 + p[1] * z2 + p[2] * a[k] + p[3] * u[k],
                      p[4] * z1 + p[5] * z2 + p[6] * a[k] + p[7] * u[k])
            out.append((z1, z2))
        w0[:, 3:5] = out
        return w0

    def _solve_ipm(self, ocp: OCP, h: np.ndarray, guess: MeshSolution, maps: np.ndarray,
                   bounds: dict) -> MeshSolution | None:
        """The banded interior point (`profiles._vdv_ipm`), verified; None when it does not converge
        or its answer fails verification (IPOPT is tried then)."""
        from ._vdv_ipm import VdvProblem

        n, lim = self.n, ocp.limits
        t0 = time.perf_counter()
        w0 = self._start(guess, maps)
        prob = VdvProblem(h, maps, ocp.distance, lim.max_speed, lim.max_accel, lim.max_decel, lim.max_jerk,
                          _HP_OMEGA, _HP_ZETA)
        raw = prob.objective(w0 / prob.sc[None, :])
        scale = 1.0 / max(raw, 1e-300)
        iterations = 0
        for dual_tol in IPM_DUAL_TOLS:
            r = prob.solve(w0, scale, max_iter=IPM_MAX_ITER, dual_tol=dual_tol)
            iterations += r.iterations
            if not r.converged:
                return None
            sol = self._ipm_solution(h, r, scale, maps, bounds, iterations, time.perf_counter() - t0)
            if sol is not None:
                return sol
        return None

    def _ipm_solution(self, h: np.ndarray, r: Any, scale: float, maps: np.ndarray, bounds: dict,
                      iterations: int, wall: float) -> MeshSolution | None:
        """The interior point's answer `r` in the transcription's layout, verified; None if it fails."""
        n = self.n
        w = r.w
        x0 = np.concatenate([w[:, 0], w[:, 1], w[:, 2], w[:n, 5], w[:, 3], w[:, 4]])
        ld, mult = r.lam_dyn, r.mult
        lam_g = np.concatenate([ld[:, 0], ld[:, 1], ld[:, 2], mult[:n, 2], ld[:, 3], ld[:, 4]])
        lx, lv, la = np.zeros(n + 1), mult[:, 0].copy(), mult[:, 1].copy()
        lx[0], lv[0], la[0] = r.lam_init[:3]
        lx[-1], lv[-1], la[-1] = r.lam_end
        lz1, lz2 = np.zeros(n + 1), np.zeros(n + 1)
        lz1[0], lz2[0] = r.lam_init[3:]
        lam_x = np.concatenate([lx, lv, la, mult[:n, 3], lz1, lz2])
        try:
            kkt = self._verify(x0, self._params(h, scale, maps), bounds, lam_g, lam_x, _label(float(np.sum(h))),
                               "interior point", IPM_GAP_TOL)
        except OptimisationError:
            return None
        extra = {"lam_x": lam_x, "lam_g": lam_g, "scale": scale, "residuals": kkt, "z": (w[:, 3], w[:, 4]),
                 "solver": "ipm"}
        return MeshSolution(h.copy(), w[:, 0], w[:, 1], w[:, 2], w[:n, 5], SOLVED, iterations, wall,
                            r.objective / scale, extra)

    def solve(self, ocp: OCP, h: np.ndarray, guess: MeshSolution, warm: dict | None = None) -> MeshSolution:
        """Minimise the surrogate on the mesh ``h`` [s] (N lengths) from ``guess`` (a motion on that mesh).

        The banded interior point of `profiles._vdv_ipm` first; IPOPT (from ``guess``, with ``warm``'s
        multipliers) only if it does not converge or its answer fails verification. Either answer
        is verified against CasADi's derivatives of this declaration (`profiles.qp.residuals`).
        """
        n = self.n
        h = np.asarray(h, dtype=float)
        if h.shape != (n,):
            raise ProfileError(f"mesh: expected {n} interval lengths, got {h.shape}")
        bounds = self._bounds(ocp)
        maps = _filter_maps(h)  # the matrix exponentials once per solve
        sol = self._solve_ipm(ocp, h, guess, maps, bounds)
        if sol is not None:
            return sol
        return self._solve_ipopt(ocp, h, guess, warm, maps, bounds)

    def _solve_ipopt(self, ocp: OCP, h: np.ndarray, guess: MeshSolution, warm: dict | None, maps: np.ndarray,
                     bounds: dict) -> MeshSolution:
        """IPOPT on the multiple-shooting form (the fallback; see the class notes for its rescaling)."""
        n = self.n
        z = guess.extra.get("z")
        x0 = np.concatenate([guess.x, guess.v, guess.a, guess.u,
                             *(z if z is not None else (np.zeros(n + 1), np.zeros(n + 1)))])
        lam = None if warm is None else (warm["lam_x"], warm["lam_g"])
        iters, wall = 0, 0.0
        # The objective is scaled to ~1 at the starting point, so that IPOPT's tolerances mean the
        # same for a 10 s and a 100 s trip. A start far from the optimum (the objective falls by
        # decades: the VDV surrogate scales as T^-7) would leave the scaled optimum tiny and stop
        # IPOPT early, so the solve is repeated from its result, rescaled, until the objective
        # stops falling by more than a factor 2 (a log objective would do this in one solve but
        # makes the Hessian dense).
        for _ in range(_RESCALE_ROUNDS):
            raw = float(self._measure(x0, self._params(h, 1.0, maps)))
            scale = 1.0 / max(raw, 1e-300)
            args = {"x0": x0, "p": self._params(h, scale, maps), **bounds}
            solver = self._ipopt(lam is not None)
            if lam is not None:
                args.update(lam_x0=lam[0], lam_g0=lam[1])
            t0 = time.perf_counter()
            res = solver(**args)
            status, it, dt = _stats(solver, t0)
            iters, wall = iters + it, wall + dt
            x0 = np.asarray(res["x"]).ravel()
            lam = (np.asarray(res["lam_x"]).ravel(), np.asarray(res["lam_g"]).ravel())
            if status not in ACCEPTED_STATUSES or float(res["f"]) > 0.5:
                break
        extra = {"lam_x": lam[0], "lam_g": lam[1], "scale": scale, "solver": "ipopt"}
        if status in ACCEPTED_STATUSES:  # IPOPT's word is not trusted either (profiles.qp notes)
            extra["residuals"] = self._verify(x0, args["p"], bounds, lam[1], lam[0], _label(float(np.sum(h))),
                                              "IPOPT", IPOPT_GAP_TOL)
        x, v, a, u, z1, z2 = np.split(x0, np.cumsum(self._sizes)[:-1])
        extra["z"] = (z1, z2)
        return MeshSolution(h.copy(), x, v, a, u, status, iters, wall, float(res["f"]) / scale, extra)


@functools.lru_cache(maxsize=16)
def vdv_transcription(n_intervals: int = 200, max_iter: int = 3000) -> VdvTranscription:
    """The compiled VDV transcription on N intervals (built once per pair)."""
    return VdvTranscription("vdv", n_intervals, max_iter)


__all__ = ["OCP", "build_ocp", "OBJECTIVES", "COMFORT_OBJECTIVES", "MeshSolution", "ConvexMesh", "JerkQP",
           "PeakJerkLP", "VdvTranscription", "vdv_transcription", "OptimisationError", "ACCEPTED_STATUSES"]
