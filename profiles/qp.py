"""Dense convex QPs and LPs: dedicated solvers behind one interface, every answer verified.

Problem (dense numpy, ``n`` variables, ``m`` rows)::

    minimise    1/2 x' P x + q' x
    subject to  l <= A x <= u           (rows with l_i = u_i are equalities)
                lb <= x <= ub           (optional simple bounds)

Infinite entries of l, u, lb, ub mean no bound. The LP is the case P = 0 (`LPModel`).

Solvers, chosen by measurement on the toolkit's problems (`benchmarks/bench_optimise.py` and
issue 13's probes): ``"daqp"`` (DAQP, a dual active-set method for dense QPs, Arnstroem,
Bemporad & Axehill 2022; exact to rounding at its optimum, and warm started from a previous
solution's duals, i.e. its working set) and ``"piqp"`` (PIQP's dense proximal interior point,
Schwan et al. 2023; robust on degenerate or large problems). LPs: HiGHS dual simplex
(Huangfu & Hall 2018), one persistent model whose bounds and cost are changed between solves
(`LPModel`).

Verification (`residuals`, `check`)
-----------------------------------
No solver's own "solved" flag is trusted. With the multipliers y (rows) and z (bounds) in the
sign convention of the Lagrangian 1/2 x'Px + q'x + y'Ax + z'x (y_i > 0 where the upper bound u_i
is active, y_i < 0 where the lower bound l_i is), a point is accepted as optimal when

* primal: the violation of each bound of l <= Ax <= u and lb <= x <= ub, relative to 1 + that
  bound's magnitude, <= `PRIMAL_TOL`;
* dual (stationarity): ||P x + q + A'y + z||_inf <= `DUAL_TOL` x (1 + the largest of ||Px||,
  ||q||, ||A'y||, ||z||), with no multiplier pushing on an infinite bound (the wrong sign);
* gap: sum over rows and bounds of y+_i (u_i - a_i x) + y-_i (a_i x - l_i), which for a
  stationary pair equals primal minus dual objective (KKT complementarity), <= `GAP_TOL` x
  (1 + |objective|).

The three together bound the objective's distance to the true optimum by the gap (weak duality)
and the point's infeasibility by the primal tolerance. Anything else raises `OptimisationError`
naming the caller's label (e.g. "travel time 61.2345 s") and which residual failed.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

#: Largest accepted violation of any bound, relative to 1 + that bound's magnitude.
PRIMAL_TOL = 1e-8
#: Largest accepted stationarity residual ||Px + q + A'y + z||_inf, relative to 1 + the largest
#: of ||Px||, ||q||, ||A'y||, ||z|| (also bounds a multiplier of the wrong sign).
DUAL_TOL = 1e-8
#: Largest accepted complementarity (= duality) gap, relative to 1 + |objective|.
GAP_TOL = 1e-8

#: Status of an accepted solution (the word the toolkit has always reported, from IPOPT's vocabulary).
SOLVED = "Solve_Succeeded"
#: Status when a solver stopped at its iteration cap.
MAX_ITER = "Maximum_Iterations_Exceeded"
#: Status when a solver proved the problem infeasible.
INFEASIBLE = "infeasible"
#: Solvers of `solve_qp`.
QP_SOLVERS = ("daqp", "piqp")

_INF = math.inf


class OptimisationError(RuntimeError):
    """A solver failed or returned a point that fails verification.

    ``status`` is the solver's status (e.g. "Maximum_Iterations_Exceeded", "infeasible",
    "verification failed"); the message names the point (the caller's label) and what failed.
    """

    def __init__(self, message: str, status: str):
        super().__init__(message)
        self.status = status


@dataclass(frozen=True)
class Residuals:
    """Verification residuals of a primal-dual pair (module notes), each relative to its scale.

    ``primal`` [-]: constraint violation; ``dual`` [-]: stationarity (incl. wrong-sign multipliers);
    ``gap`` [-]: complementarity / duality gap; ``objective``: 1/2 x'Px + q'x (units of the problem).
    """

    primal: float
    dual: float
    gap: float
    objective: float

    def failures(self, gap_tol: float = GAP_TOL) -> list[str]:
        """Which residuals exceed `PRIMAL_TOL`, `DUAL_TOL`, `GAP_TOL` (or ``gap_tol``); empty when accepted."""
        out = []
        for name, val, tol in (("primal violation", self.primal, PRIMAL_TOL), ("dual residual", self.dual, DUAL_TOL),
                               ("duality gap", self.gap, gap_tol)):
            if not val <= tol:  # NaN fails too
                out.append(f"{name} {val:.2e} > {tol:.0e}")
        return out


@dataclass(frozen=True, eq=False)
class QPResult:
    """A verified solution.

    ``x`` (n) the primal point; ``y`` (m) the row multipliers and ``z`` (n) the bound
    multipliers, signed as in the module notes; ``status`` `SOLVED`; ``iterations`` the solver's
    count; ``solve_time_s`` [s] wall time of the solver call; ``residuals`` its `Residuals`;
    ``solver`` which solver ran; ``basis`` the simplex basis it ended on (`LPModel`'s answers:
    a later solve can start from it), else None.
    """

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    status: str
    iterations: int
    solve_time_s: float
    residuals: Residuals
    solver: str
    basis: Any = None

    @property
    def objective(self) -> float:
        """1/2 x'Px + q'x at x."""
        return self.residuals.objective


def _bounds(n: int, lb: Any, ub: Any) -> tuple[np.ndarray, np.ndarray]:
    lb = np.full(n, -_INF) if lb is None else np.asarray(lb, dtype=float)
    ub = np.full(n, _INF) if ub is None else np.asarray(ub, dtype=float)
    return lb, ub


def _side_terms(val: np.ndarray, lo: np.ndarray, hi: np.ndarray, mult: np.ndarray) -> tuple[float, float, float]:
    """(relative violation, wrong-sign multiplier, complementarity) of lo <= val <= hi with multiplier mult."""
    with np.errstate(invalid="ignore"):  # inf - inf where a side is unbounded: no violation
        below = np.where(np.isfinite(lo), (lo - val) / (1.0 + np.abs(lo)), 0.0)
        above = np.where(np.isfinite(hi), (val - hi) / (1.0 + np.abs(hi)), 0.0)
    viol = float(np.max(np.maximum(below, above), initial=0.0))
    up, down = np.maximum(mult, 0.0), np.maximum(-mult, 0.0)
    fin_hi, fin_lo = np.isfinite(hi), np.isfinite(lo)
    wrong = float(max(np.max(up[~fin_hi], initial=0.0), np.max(down[~fin_lo], initial=0.0)))
    comp = float(np.sum(up[fin_hi] * np.abs(hi[fin_hi] - val[fin_hi])) + np.sum(down[fin_lo] * np.abs(val[fin_lo] - lo[fin_lo])))
    return viol, wrong, comp


class SparseRows:
    """A matrix kept as its nonzeros (rows, cols, vals), with the two products `residuals` needs.

    For a large sparse LP the dense products would cost more than the solve itself.
    """

    def __init__(self, A: np.ndarray):
        A = np.atleast_2d(np.asarray(A, dtype=float))
        self.shape = A.shape
        self.rows, self.cols = np.nonzero(A)  # row-major order
        self.vals = A[self.rows, self.cols]

    @classmethod
    def from_triplets(cls, shape: tuple[int, int], rows: Any, cols: Any, vals: Any) -> "SparseRows":
        """The matrix of the given nonzeros (e.g. a CasADi sparse matrix's triplets), never dense."""
        out = object.__new__(cls)
        out.shape = (int(shape[0]), int(shape[1]))
        out.rows, out.cols = np.asarray(rows, dtype=np.intp), np.asarray(cols, dtype=np.intp)
        out.vals = np.asarray(vals, dtype=float)
        return out

    def dot(self, x: np.ndarray) -> np.ndarray:
        """A x."""
        return np.bincount(self.rows, self.vals * x[self.cols], minlength=self.shape[0])

    def tdot(self, y: np.ndarray) -> np.ndarray:
        """A' y."""
        return np.bincount(self.cols, self.vals * y[self.rows], minlength=self.shape[1])


def residuals(P: np.ndarray | None, q: np.ndarray, A: np.ndarray | SparseRows, l: np.ndarray, u: np.ndarray,
              x: np.ndarray, y: np.ndarray, z: np.ndarray | None = None, lb: Any = None, ub: Any = None) -> Residuals:
    """The verification residuals of the module notes for the pair (x; y, z); P None for an LP.

    `A` dense, or a `SparseRows` for a large sparse one.
    """
    q, x, y = (np.asarray(a, dtype=float) for a in (q, x, y))
    l, u = np.asarray(l, dtype=float), np.asarray(u, dtype=float)
    n = x.size
    lb, ub = _bounds(n, lb, ub)
    z = np.zeros(n) if z is None else np.asarray(z, dtype=float)
    Px = np.zeros(n) if P is None else np.asarray(P, dtype=float) @ x
    if isinstance(A, SparseRows):
        Ax, Aty = A.dot(x), A.tdot(y)
    else:
        A = np.asarray(A, dtype=float)
        Ax, Aty = A @ x, A.T @ y
    v1, w1, c1 = _side_terms(Ax, l, u, y)
    v2, w2, c2 = _side_terms(x, lb, ub, z)
    stat = Px + q + Aty + z
    dscale = 1.0 + max(float(np.max(np.abs(a), initial=0.0)) for a in (Px, q, Aty, z))
    obj = float(0.5 * x @ Px + q @ x)
    return Residuals(primal=max(v1, v2),
                     dual=max(float(np.max(np.abs(stat), initial=0.0)), w1, w2) / dscale,
                     gap=(c1 + c2) / (1.0 + abs(obj)), objective=obj)


def check(res: Residuals, label: str, solver: str, gap_tol: float = GAP_TOL) -> None:
    """OptimisationError naming `label` when `res` fails any tolerance of the module notes.

    ``gap_tol`` replaces `GAP_TOL` for an interior-point answer, whose complementarity is the
    barrier parameter times the number of bounds when it stops (the caller states its own).
    """
    bad = res.failures(gap_tol)
    if bad:
        raise OptimisationError(f"{label}: {solver} returned a point that fails verification: {'; '.join(bad)}",
                                "verification failed")


def _daqp(P, q, A, l, u, lb, ub, warm, max_iter):
    import daqp

    n, m = q.size, l.size
    sense = np.zeros(n + m, dtype=np.int32)
    sense[n:][l == u] = 5  # equality rows (DAQP keeps them in the working set)
    dual = None
    if warm is not None:  # the previous solution's multipliers give DAQP its starting working set
        dual = np.concatenate([warm.z, warm.y])
    t0 = time.perf_counter()
    x, _, flag, info = daqp.solve(np.ascontiguousarray(P), q, np.ascontiguousarray(A), np.concatenate([ub, u]),
                                  np.concatenate([lb, l]), sense, primal_tol=1e-10, iter_limit=max_iter,
                                  dual_start=dual)
    wall = time.perf_counter() - t0
    lam = np.asarray(info["lam"], dtype=float)
    status = {1: SOLVED, 2: SOLVED, -1: INFEASIBLE, -4: MAX_ITER}.get(flag, f"daqp exitflag {flag}")
    return np.asarray(x, dtype=float), lam[n:], lam[:n], status, int(info["iterations"]), wall


def _piqp(P, q, A, l, u, lb, ub, warm, max_iter):
    import piqp

    eq = l == u
    ineq = ~eq
    s = piqp.DenseSolver()
    s.settings.verbose = False
    s.settings.max_iter = int(max_iter)
    s.settings.eps_abs, s.settings.eps_rel = 1e-10, 1e-11
    s.settings.eps_duality_gap_abs, s.settings.eps_duality_gap_rel = 1e-10, 1e-11
    F = lambda a: np.asfortranarray(a)  # PIQP wants column-major matrices
    t0 = time.perf_counter()
    s.setup(F(P), q, F(A[eq]) if eq.any() else None, u[eq] if eq.any() else None,
            F(A[ineq]) if ineq.any() else None, l[ineq] if ineq.any() else None, u[ineq] if ineq.any() else None,
            lb, ub)
    st = s.solve()
    wall = time.perf_counter() - t0
    r = s.result
    y = np.zeros(l.size)
    if eq.any():
        y[eq] = np.asarray(r.y)  # PIQP: P x + c + A_eq'y + G'(z_u - z_l) + (z_bu - z_bl) = 0
    if ineq.any():
        y[ineq] = np.asarray(r.z_u) - np.asarray(r.z_l)
    z = np.asarray(r.z_bu) - np.asarray(r.z_bl)
    status = {piqp.PIQP_SOLVED: SOLVED, piqp.PIQP_MAX_ITER_REACHED: MAX_ITER,
              piqp.PIQP_PRIMAL_INFEASIBLE: INFEASIBLE}.get(st, str(st))
    return np.asarray(r.x, dtype=float), y, z, status, int(r.info.iter), wall


_SOLVE = {"daqp": _daqp, "piqp": _piqp}


class QPModel:
    """A dense QP min 1/2 x'Px + q'x s.t. l <= A x <= u, lb <= x <= ub whose P, q, A and equality
    rows are fixed, built once in DAQP (``daqp.Model``) and re-solved with changed bounds.

    A hot start (`solve` with ``cold=False``) changes only the bounds of the workspace, which keeps
    the previous solve's working set *and its factorisation*: along a front, where the working set
    changes by a few constraints from one travel time to the next, this saves DAQP's setup (the
    Cholesky factor of P and the rows' transformation, O(m n^2)), which cost ~1.4 ms of the
    ~1.6 ms of a warm-started `solve_qp` on the 200-interval jerk QP (measured). Every answer is
    verified as in the module notes. After a failure the workspace is set up afresh on the next
    solve.

    Parameters
    ----------
    P : array (n, n)
        Positive definite Hessian.
    q : array (n)
        Linear cost.
    A : array (m, n)
        Constraint rows.
    equality : bool array (m)
        Which rows are equalities (l = u), fixed for the model's life.
    """

    def __init__(self, P: np.ndarray, q: np.ndarray, A: np.ndarray, equality: np.ndarray):
        self.P = np.ascontiguousarray(P, dtype=float)
        self.q = np.ascontiguousarray(q, dtype=float).ravel()
        self.A = np.ascontiguousarray(np.atleast_2d(A), dtype=float)
        n = self.q.size
        self._sense = np.zeros(n + self.A.shape[0], dtype=np.int32)
        self.equality = np.asarray(equality, dtype=bool).copy()
        self._sense[n:][self.equality] = 5  # DAQP keeps equalities in the working set
        self._model: Any = None
        self._lock = threading.Lock()
        #: The last verified answer the workspace holds (a hot start continues from it).
        self.last: QPResult | None = None

    def _run(self) -> tuple[Any, Any, int, dict]:
        """DAQP's solve of the workspace as it stands (a seam for the tests that feed wrong answers)."""
        return self._model.solve()

    def solve(self, l: np.ndarray, u: np.ndarray, lb: Any = None, ub: Any = None, *, cold: bool = False,
              label: str = "QP", max_iter: int = 10_000) -> QPResult:
        """Solve with these bounds, hot started from the workspace's last solve unless ``cold``.

        Returns a verified `QPResult`; raises `OptimisationError` as `solve_qp` does.
        """
        with self._lock:  # one workspace: a solve is its bounds, its run and its answer, together
            return self._solve(l, u, lb, ub, cold, label, max_iter)

    def solve_after(self, prev: QPResult | None, l: np.ndarray, u: np.ndarray, lb: Any = None, ub: Any = None, *,
                    label: str = "QP", max_iter: int = 10_000) -> QPResult | None:
        """Solve from `prev`: hot started when `prev` is the workspace's last answer, cold when it
        is None; None, nothing solved, when it is another answer (the caller then warm-starts a
        solver of its own from it). Whether `prev` is the last answer is decided under the same
        lock as the solve, so that two threads sharing the workspace cannot both take it for
        theirs.
        """
        with self._lock:
            if prev is not None and prev is not self.last:
                return None
            return self._solve(l, u, lb, ub, prev is None, label, max_iter)

    def _solve(self, l: Any, u: Any, lb: Any, ub: Any, cold: bool, label: str, max_iter: int) -> QPResult:
        import daqp

        n = self.q.size
        l, u = (np.asarray(a, dtype=float).ravel() for a in (l, u))
        lb, ub = _bounds(n, lb, ub)
        bu, bl = np.concatenate([ub, u]), np.concatenate([lb, l])
        t0 = time.perf_counter()
        if cold or self._model is None:
            self.last, self._model = None, daqp.Model()
            self._model.setup(self.P, self.q, self.A, bu, bl, self._sense)
        else:
            self.last = None
            self._model.update(bupper=bu, blower=bl)
        self._model.settings = {"primal_tol": 1e-10, "iter_limit": int(max_iter)}
        x, _, flag, info = self._run()
        wall = time.perf_counter() - t0
        status = {1: SOLVED, 2: SOLVED, -1: INFEASIBLE, -4: MAX_ITER}.get(flag, f"daqp exitflag {flag}")
        iters = int(info["iterations"])
        if status != SOLVED:
            self._model = None  # its working set is no start for anything: set up afresh next time
            raise OptimisationError(f"{label}: daqp failed: {status} after {iters} iterations", status)
        x, lam = np.array(x, dtype=float), np.array(info["lam"], dtype=float)
        res = residuals(self.P, self.q, self.A, l, u, x, lam[n:], lam[:n], lb, ub)
        try:
            check(res, label, "daqp")
        except OptimisationError:
            self._model = None
            raise
        self.last = QPResult(x, lam[n:], lam[:n], SOLVED, iters, wall, res, "daqp")
        return self.last


def solve_qp(P: np.ndarray, q: np.ndarray, A: np.ndarray, l: np.ndarray, u: np.ndarray, *, lb: Any = None,
             ub: Any = None, warm: QPResult | None = None, solver: str = "daqp", label: str = "QP",
             max_iter: int = 10_000) -> QPResult:
    """Solve the QP of the module notes and verify the answer.

    Parameters
    ----------
    P : array (n, n)
        Symmetric positive (semi)definite Hessian (DAQP needs it definite, or regularises).
    q : array (n)
        Linear cost.
    A : array (m, n)
        Constraint rows; ``l``, ``u`` (m) their bounds (equal for an equality; +-inf for none).
    lb, ub : array (n), optional
        Simple bounds on x (default none).
    warm : QPResult, optional
        A previous solution of a problem with the same shapes: DAQP starts from its working set
        (PIQP ignores it).
    solver : {"daqp", "piqp"}
    label : str
        Names the point in error messages (e.g. "travel time 61.2345 s").
    max_iter : int
        The solver's iteration cap.

    Returns
    -------
    QPResult
        Verified (module notes): ``residuals`` below `PRIMAL_TOL`, `DUAL_TOL`, `GAP_TOL`.

    Raises
    ------
    OptimisationError
        When the solver reports failure (``status`` its status: `MAX_ITER` at the iteration cap,
        `INFEASIBLE` for a proven infeasible problem) or its point fails verification (``status`` "verification failed").
    """
    if solver not in _SOLVE:
        raise ValueError(f"solver: must be one of {', '.join(QP_SOLVERS)}, got {solver!r}")
    P, A = np.asarray(P, dtype=float), np.atleast_2d(np.asarray(A, dtype=float))
    q, l, u = (np.asarray(a, dtype=float).ravel() for a in (q, l, u))
    lb, ub = _bounds(q.size, lb, ub)
    x, y, z, status, iters, wall = _SOLVE[solver](P, q, A, l, u, lb, ub, warm, max_iter)
    if status != SOLVED:
        raise OptimisationError(f"{label}: {solver} failed: {status} after {iters} iterations", status)
    res = residuals(P, q, A, l, u, x, y, z, lb, ub)
    check(res, label, solver)
    return QPResult(x, y, z, status, iters, wall, res, solver)


def _quiet(make: Any) -> Any:
    """make() with the process's stdout (file descriptor 1) sent to /dev/null.

    HiGHS's C++ constructor prints a banner to stdout once per process, whatever its options;
    it would corrupt a command's JSON output.
    """
    import os
    import sys

    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 1)
            return make()
    finally:
        os.dup2(saved, 1)
        os.close(saved)


class LPModel:
    """An LP min c'x s.t. l <= A x <= u, lb <= x <= ub, built once in HiGHS and re-solved.

    Between solves only the cost and bounds change (`solve`'s arguments); HiGHS's dual simplex
    then starts from the previous basis, which is the warm start. Every answer is verified as in
    the module notes (P = 0). One HiGHS instance: a solve (bounds, run, answer) holds the
    model's lock, so threads may share it.
    """

    def __init__(self, A: np.ndarray, n_vars: int | None = None):
        import highspy

        A = np.atleast_2d(np.asarray(A, dtype=float))
        self.A = SparseRows(A)
        m, n = A.shape
        self.n = n if n_vars is None else n_vars
        h = self._h = _quiet(highspy.Highs)
        h.setOptionValue("output_flag", False)
        h.setOptionValue("log_to_console", False)
        h.setOptionValue("solver", "simplex")
        h.setOptionValue("simplex_strategy", 1)  # dual simplex: bounds change, the basis stays dual feasible
        h.setOptionValue("presolve", "off")  # presolve would discard the basis between solves
        h.setOptionValue("primal_feasibility_tolerance", 1e-10)
        h.setOptionValue("dual_feasibility_tolerance", 1e-10)
        inf = highspy.kHighsInf
        h.addVars(n, np.full(n, -inf), np.full(n, inf))
        r, c, vals = self.A.rows, self.A.cols, self.A.vals  # row-major: HiGHS's row-wise format
        starts = np.searchsorted(r, np.arange(m)).astype(np.int32)
        h.addRows(m, np.full(m, -inf), np.full(m, inf), r.size, starts, c.astype(np.int32), vals)
        self._inf = inf
        self._lock = threading.Lock()
        #: The last verified answer; HiGHS holds its basis (a hot start continues from it).
        self.last: QPResult | None = None

    def solve(self, c: np.ndarray, l: np.ndarray, u: np.ndarray, lb: Any = None, ub: Any = None, *,
              label: str = "LP", max_iter: int = 100_000, cold: bool = False) -> QPResult:
        """Minimise c'x under the given bounds; a verified `QPResult` (``y`` row, ``z`` bound duals).

        ``cold``: forget the previous basis first; else start from the last answer's (`last`;
        cold if there is none). Where the LP has several optimal vertices the one returned depends
        on the starting basis, so a sequence of solves that starts cold gives the same answers
        whatever the model solved before.
        """
        return self.solve_after(None if cold else self.last, c, l, u, lb, ub, label=label, max_iter=max_iter)

    def solve_after(self, prev: QPResult | None, c: np.ndarray, l: np.ndarray, u: np.ndarray, lb: Any = None,
                    ub: Any = None, *, label: str = "LP", max_iter: int = 100_000) -> QPResult:
        """`solve` started from `prev`'s basis (cold when `prev` is None): HiGHS keeps the basis
        when `prev` is its last answer and is given `prev.basis` otherwise (another thread's
        solve came between). So a sequence of solves starts each from its own previous vertex
        however other threads use the model meanwhile: the same answers, to the rounding of a
        factorisation built afresh (2e-10 in the peak-jerk LP's scaled jerk, measured).
        """
        import highspy

        with self._lock:
            if prev is None or prev.basis is None:
                self._h.clearSolver()
            elif prev is not self.last and self._h.setBasis(prev.basis) != highspy.HighsStatus.kOk:
                self._h.clearSolver()  # a basis HiGHS refuses: cold, rather than whatever it holds
            return self._solve(c, l, u, lb, ub, label, max_iter)

    def _solve(self, c: Any, l: Any, u: Any, lb: Any, ub: Any, label: str, max_iter: int) -> QPResult:
        import highspy

        h, n, m = self._h, self.A.shape[1], self.A.shape[0]
        self.last = None
        c, l, u = (np.asarray(a, dtype=float).ravel() for a in (c, l, u))
        lb, ub = _bounds(n, lb, ub)
        clip = lambda a: np.clip(a, -self._inf, self._inf)  # HiGHS's infinity
        idx_n, idx_m = np.arange(n, dtype=np.int32), np.arange(m, dtype=np.int32)
        h.changeColsCost(n, idx_n, c)
        h.changeColsBounds(n, idx_n, clip(lb), clip(ub))
        h.changeRowsBounds(m, idx_m, clip(l), clip(u))
        h.setOptionValue("simplex_iteration_limit", int(max_iter))
        t0 = time.perf_counter()
        h.run()
        wall = time.perf_counter() - t0
        ms = h.getModelStatus()
        iters = int(h.getInfo().simplex_iteration_count)
        if ms != highspy.HighsModelStatus.kOptimal:
            status = {highspy.HighsModelStatus.kIterationLimit: MAX_ITER,
                      highspy.HighsModelStatus.kInfeasible: INFEASIBLE}.get(ms) or h.modelStatusToString(ms)
            raise OptimisationError(f"{label}: HiGHS failed: {status} after {iters} iterations", status)
        sol = h.getSolution()
        x = np.asarray(sol.col_value, dtype=float)
        # HiGHS's duals are the gradients of the objective in the bounds: minus ours
        y, z = -np.asarray(sol.row_dual, dtype=float), -np.asarray(sol.col_dual, dtype=float)
        res = residuals(None, c, self.A, l, u, x, y, z, lb, ub)
        check(res, label, "HiGHS")
        self.last = QPResult(x, y, z, SOLVED, iters, wall, res, "highs", h.getBasis())
        return self.last


__all__ = ["solve_qp", "QPModel", "LPModel", "QPResult", "Residuals", "residuals", "SparseRows", "check", "OptimisationError",
           "PRIMAL_TOL", "DUAL_TOL", "GAP_TOL", "SOLVED", "MAX_ITER", "INFEASIBLE", "QP_SOLVERS"]
