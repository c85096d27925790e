"""The VDV surrogate at a fixed travel time: its transcription, solved by a banded interior point
with IPOPT as its fallback (the ``"vdv"`` objective of `profiles.ocp`).

integral of a_hp^4 dt, a_hp the acceleration through the 1 Hz two-pole Butterworth high-pass of
the paper's band limiting (eq. 4's VDV without its low-pass, which the smooth optima do not
excite), integrated by Simpson's rule between nodes and mid-intervals, on the multiple-shooting
form with the filter states as variables (`VdvTranscription`, declared in CasADi). It is convex
at a fixed mesh. The primal-dual interior point of `profiles._vdv_ipm` solves it on its banded
KKT systems, started from the jerk QP's optimum on the same mesh; IPOPT on the same
transcription takes over if it does not converge or its answer fails verification. Either answer
is verified against CasADi's derivatives of the declaration (`profiles.qp.residuals`), else
`profiles.qp.OptimisationError` names the travel time. Why not IPOPT first: see
`VdvTranscription`.
"""

from __future__ import annotations

import functools
import math
import time
from typing import Any

import numpy as np

from .errors import ProfileError
from .kinematics import flow
from .ocp import ACCEPTED_STATUSES, OCP, MeshSolution, _label
from .qp import SOLVED, OptimisationError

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

        lim = ocp.limits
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


__all__ = ["VdvTranscription", "vdv_transcription", "IPOPT_GAP_TOL", "IPM_MAX_ITER", "IPM_DUAL_TOLS", "IPM_GAP_TOL"]
