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
``"vdv"`` (`profiles.vdv_ocp.VdvTranscription`)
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

_INF = math.inf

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
        model = self._model  # a local reference: another thread may install another model meanwhile
        if model is None or not np.array_equal(model.equality, eq):
            model = self._model = QPModel(self._P, np.zeros(m.n), self._A, eq)
        try:
            r = model.solve_after(warm, lo, hi, -jn * f, jn * f, label=_label(T), max_iter=max_iter)
            if r is None:  # `warm` is not the workspace's last answer: DAQP started from its multipliers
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

    def solve(self, ocp: OCP, T: float, max_iter: int = 100_000, warm: QPResult | None = None) -> MeshSolution:
        """Least peak |j| at T [s]; HiGHS starts from the basis of ``warm`` (an earlier answer of
        this problem, ``extra["lp"]``: the previous point of a front) or, without it, cold."""
        m, n = self.mesh, self.n
        l, u, lb, ub = self.bounds(ocp, T)
        lp = self._lp.solve_after(warm, self._c, l, u, lb, ub, label=_label(T), max_iter=max_iter)
        value = ocp.distance / T**3 * lp.x[-1]
        return m.solution(ocp, T, lp.x[2 * n:3 * n], lp.status, lp.iterations, lp.solve_time_s, value, {"lp": lp})


__all__ = ["OCP", "build_ocp", "OBJECTIVES", "COMFORT_OBJECTIVES", "MeshSolution", "ConvexMesh", "JerkQP",
           "PeakJerkLP", "OptimisationError", "ACCEPTED_STATUSES"]
