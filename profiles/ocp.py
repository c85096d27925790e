"""The rest-to-rest optimal-control problem of a lead vehicle, and its transcriptions for IPOPT.

Problem (declared by `build_ocp`, solved by the transcriptions below)
--------------------------------------------------------------------
States position x [m], speed v [m/s], acceleration a [m/s^2]; control jerk j [m/s^3], piecewise
constant over the N intervals of a time mesh t_0 = 0 < t_1 < ... < t_N = T. Rest to rest::

    x(0) = 0, v(0) = a(0) = 0,   x(T) = D, v(T) = a(T) = 0,
    0 <= v <= max_speed,  -max_decel <= a <= max_accel,  |j| <= max_jerk (if given).

Objectives: ``"time"`` (T, free), ``"jerk"`` (integral of j^2 dt), ``"peak-jerk"`` (max |j|, as
an epigraph variable s with -s <= j <= s) and ``"vdv"`` (a smooth surrogate of the vibration dose
value, eq. (4) of Tamilarasan & Guvenc 2017; see `ComfortTranscription`).

Transcription: multiple shooting with the exact flow of the triple integrator over each interval
of length h (jerk u held constant; `profiles.kinematics.flow`, applied to CasADi symbols)::

    x+ = x + v h + a h^2/2 + u h^3/6,   v+ = v + a h + u h^2/2,   a+ = a + u h.

No integration error, so any profile the solver returns is a true motion. The acceleration is
linear inside an interval, so its bounds at the nodes bound it everywhere. The speed is quadratic
inside an interval and can peak between nodes; its Bernstein coefficients on [t_k, t_k + h] are
(v_k, v_k + a_k h / 2, v_{k+1}) and a quadratic lies in the convex hull of its Bernstein
coefficients, so requiring 0 <= v_k + a_k h / 2 <= max_speed as well keeps v within bounds at every
instant. This is exact, not conservative, at the time-optimal solution: where v reaches
max_speed with a -> 0 the middle coefficient equals the end value.

Two transcriptions, each compiled once per (objective, N) and re-solved with new bounds and
parameters (cached by `time_transcription` / `comfort_transcription`):

`TimeTranscription` (minimum time)
    The interval lengths h_k are decision variables. With the mesh held uniform (h_k = h_{k-1},
    imposed through the bounds of a constraint) this is the textbook fixed-N transcription, whose
    optimum T_N lies above the true minimum because the switching times of the bang-bang jerk
    fall between nodes. Released (h_k >= 0 free), the nodes move onto the switching times: the
    time-optimal motion under speed, acceleration and jerk limits has at most seven phases of
    constant jerk (+J, 0, -J, 0, -J, 0, +J), so with N >= 7 it is feasible for the transcription,
    and since the transcription is exact no feasible point beats it: the free-mesh optimum IS the
    continuous minimum time (to IPOPT's tolerance). The uniform solve only provides the starting
    point of the free one.

`ComfortTranscription` (jerk, peak jerk, VDV surrogate)
    The interval lengths are parameters, so the problem for ``"jerk"`` is a convex QP. The mesh
    used by `profiles.optimal` is the time-optimal mesh stretched to the requested travel time T:
    the time-optimal profile slowed down by T_min / T (x(t) -> x(t T_min / T)) then lies on the
    mesh and satisfies every limit, so the problem is feasible for every T >= T_min and the
    stretched profile is a ready warm start.

References
----------
Tamilarasan, S., Guvenc, L., "Impact of Different Desired Velocity Profiles and Controller Gains on
Convoy Driveability of CACC Operated Platoons", SAE 2017-01-0111, eq. (4) (VDV).
J. Andersson et al., "CasADi: a software framework for nonlinear optimization and optimal
control", Math. Prog. Comp. 11 (2019). A. Waechter, L. Biegler, "On the implementation of an
interior-point filter line-search algorithm", Math. Prog. 106 (2006) (IPOPT).
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
from scipy.linalg import expm

from .errors import ProfileError
from .kinematics import flow
from .limits import OBJECTIVES, ProfileLimits

#: Objectives of `build_ocp`.
#: Comfort objectives (minimised at a fixed travel time by `ComfortTranscription`).
COMFORT_OBJECTIVES = ("jerk", "peak-jerk", "vdv")

#: IPOPT return statuses accepted as a solution.
ACCEPTED_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")

#: Band-limiting high-pass of `profiles.comfort` ("band"): two-pole Butterworth at 1 Hz.
_HP_OMEGA = 2 * math.pi * 1.0
_HP_ZETA = math.sqrt(2) / 2

_IPOPT_QUIET = {"print_level": 0, "sb": "yes", "print_timing_statistics": "no"}
_INF = math.inf
#: Most solves of one comfort problem with the objective rescaled (see `ComfortTranscription.solve`).
_RESCALE_ROUNDS = 4


class OptimisationError(RuntimeError):
    """IPOPT did not solve the problem; ``status`` holds its return status (e.g. "Maximum_Iterations_Exceeded")."""

    def __init__(self, message: str, status: str):
        super().__init__(message)
        self.status = status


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
    """A solution of a transcription: node states, interval jerks and the solver's report.

    ``h`` [s] (N), ``x`` [m], ``v`` [m/s], ``a`` [m/s^2] (N + 1 nodes), ``u`` [m/s^3] (N).
    ``status`` is IPOPT's return status, ``iterations`` its iteration count, ``solve_time_s`` the
    wall time of the solve [s]. ``primal``, ``lam_x``, ``lam_g`` are kept for warm starts.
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

    def stretched(self, travel_time: float) -> "MeshSolution":
        """The same motion slowed (or sped) to `travel_time` [s]: x(t) -> x(t T / T')."""
        r = self.travel_time / travel_time
        return MeshSolution(self.h / r, self.x.copy(), self.v * r, self.a * r**2, self.u * r**3,
                            self.status, self.iterations, self.solve_time_s, self.objective_value,
                            {k: v for k, v in self.extra.items() if k in ("z",)})


def _stats(solver: ca.Function, t0: float) -> tuple[str, int, float]:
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


class TimeTranscription:
    """Minimum-time transcription with N interval lengths as variables (module notes).

    Variables, in order: x (N+1), v (N+1), a (N+1), u (N), h (N). Constraints: the exact flow
    (3N), the Bernstein speed bound (N) and the mesh-uniformity rows h_k - h_{k-1} (N - 1), whose
    bounds are [0, 0] for a uniform mesh and (-inf, inf) for a free one.
    """

    def __init__(self, n_intervals: int = 40, max_iter: int = 3000):
        if n_intervals < 7:
            raise ProfileError(f"n_intervals: the time-optimal motion has up to 7 phases; need >= 7, got {n_intervals}")
        n = self.n = int(n_intervals)
        X, V, A = (ca.SX.sym(s, n + 1) for s in "xva")
        U, H = ca.SX.sym("u", n), ca.SX.sym("h", n)
        xn, vn, an = flow(X[:-1], V[:-1], A[:-1], U, H)
        g = [X[1:] - xn, V[1:] - vn, A[1:] - an, V[:-1] + A[:-1] * H / 2, H[1:] - H[:-1]]
        nlp = {"x": ca.vertcat(X, V, A, U, H), "f": ca.sum1(H), "g": ca.vertcat(*g)}
        self._solvers = {w: ca.nlpsol(f"mintime{n}_{w}", "ipopt", nlp, _ipopt_options(w, max_iter))
                         for w in (False, True)}
        self._sizes = [n + 1, n + 1, n + 1, n, n]

    def solve(self, ocp: OCP, guess: MeshSolution, free_mesh: bool, warm: dict | None = None) -> MeshSolution:
        """Minimise T from `guess` (any motion on N intervals); ``free_mesh`` releases the h_k."""
        n = self.n
        lo, hi = _state_bounds(ocp, n)
        lbx = np.concatenate([*lo, np.zeros(n)])
        ubx = np.concatenate([*hi, np.full(n, _INF)])
        lbg = np.concatenate([np.zeros(3 * n), np.zeros(n), np.full(n - 1, -_INF if free_mesh else 0.0)])
        ubg = np.concatenate([np.zeros(3 * n), np.full(n, ocp.limits.max_speed), np.full(n - 1, _INF if free_mesh else 0.0)])
        x0 = np.concatenate([guess.x, guess.v, guess.a, guess.u, guess.h])
        args = {"x0": x0, "lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}
        solver = self._solvers[warm is not None]
        if warm is not None:
            args.update(lam_x0=warm["lam_x"], lam_g0=warm["lam_g"])
        t0 = time.perf_counter()
        res = solver(**args)
        status, iters, wall = _stats(solver, t0)
        w = np.asarray(res["x"]).ravel()
        x, v, a, u, h = np.split(w, np.cumsum(self._sizes)[:-1])
        return MeshSolution(h, x, v, a, u, status, iters, wall, float(res["f"]),
                            {"lam_x": np.asarray(res["lam_x"]).ravel(), "lam_g": np.asarray(res["lam_g"]).ravel()})


def _filter_maps(h: np.ndarray) -> np.ndarray:
    """Exact discrete maps of the 1 Hz high-pass driven by a(t) = a_k + u_k tau, per interval.

    The filter z' = F z + e2 a (controllable form of s^2 / (s^2 + 2 zeta w s + w^2), output
    a - w^2 z1 - 2 zeta w z2) is augmented with a' = u, u' = 0, and the 4x4 matrix exponential
    gives z(tau) = P_zz z_k + P_za a_k + P_zu u_k. Returns shape (N, 2, 2, 4): for each interval
    the rows of z at tau = h/2 and tau = h ([P_zz | P_za | P_zu]).
    """
    w, zeta = _HP_OMEGA, _HP_ZETA
    m = np.zeros((4, 4))
    m[0, 1] = 1.0
    m[1, 0], m[1, 1], m[1, 2] = -w * w, -2 * zeta * w, 1.0
    m[2, 3] = 1.0
    out = np.empty((h.size, 2, 2, 4))
    cache: dict[float, np.ndarray] = {}
    for k, hk in enumerate(h):
        key = round(float(hk), 15)
        if key not in cache:
            cache[key] = np.stack([expm(m * hk / 2)[:2], expm(m * hk)[:2]])
        out[k] = cache[key]
    return out


class ComfortTranscription:
    """Fixed-mesh transcription minimising a comfort objective at a given travel time.

    Parameters of the compiled NLP: the interval lengths h [s] (N), an objective scale (1) and,
    for ``"vdv"``, the filter maps of `_filter_maps` (16 N).

    ``"jerk"``: sum of u_k^2 h_k, the exact integral of j^2 dt.
    ``"peak-jerk"``: epigraph variable s with -s <= u_k <= s; objective s plus a tie-break of
    1e-6 times the scaled integral of j^2 that picks, among the many profiles of equal peak
    jerk, the one with the least jerk energy.
    ``"vdv"``: integral of a_hp^4 dt, where a_hp is the acceleration through the 1 Hz two-pole
    Butterworth high-pass of the paper's 1-32 Hz band limiting (`profiles.comfort`, "band"),
    integrated exactly between nodes (filter states are variables, propagated by the matrix
    exponential) and sampled at nodes and mid-intervals (Simpson's rule). The 32 Hz low-pass is
    left out: its effect below 1 Hz is < 0.1 %, and on intervals of ~0.3 s it cannot be resolved
    anyway. The VDV that `profiles.optimal` reports is `profiles.comfort.vdv` of the 1 ms
    resampled acceleration, never this surrogate.
    """

    def __init__(self, objective: str, n_intervals: int = 200, max_iter: int = 3000):
        if objective not in COMFORT_OBJECTIVES:
            raise ProfileError(f"objective: comfort objective must be one of {', '.join(COMFORT_OBJECTIVES)}, got {objective!r}")
        n = self.n = int(n_intervals)
        self.objective = objective
        X, V, A = (ca.SX.sym(s, n + 1) for s in "xva")
        U = ca.SX.sym("u", n)
        H, scale = ca.SX.sym("h", n), ca.SX.sym("scale")
        xn, vn, an = flow(X[:-1], V[:-1], A[:-1], U, H)
        g = [X[1:] - xn, V[1:] - vn, A[1:] - an, V[:-1] + A[:-1] * H / 2]
        variables, params = [X, V, A, U], [H, scale]
        energy = ca.sum1(U**2 * H)
        if objective == "jerk":
            f = scale * energy
        elif objective == "peak-jerk":
            s = ca.SX.sym("s")
            variables.append(s)
            g += [U - s, U + s]
            self._escale = ca.SX.sym("escale")
            params.append(self._escale)
            f = scale * s + 1e-6 * self._escale * energy
        else:
            Z1, Z2 = ca.SX.sym("z1", n + 1), ca.SX.sym("z2", n + 1)
            P = ca.SX.sym("P", n, 16)
            variables += [Z1, Z2]
            params.append(ca.vec(P))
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
        nlp = {"x": ca.vertcat(*variables), "p": ca.vertcat(*params), "f": f, "g": ca.vertcat(*g)}
        self._solvers = {wm: ca.nlpsol(f"comfort_{objective.replace('-', '_')}{n}_{wm}", "ipopt", nlp,
                                       _ipopt_options(wm, max_iter, linear=True, quadratic=objective != "vdv"))
                         for wm in (False, True)}
        self._measure = ca.Function("measure", [nlp["x"], nlp["p"]], [f])
        self._sizes = [n + 1, n + 1, n + 1, n] + ([1] if objective == "peak-jerk" else []) \
            + ([n + 1, n + 1] if objective == "vdv" else [])
        self._s_index = 4 * n + 3  # the epigraph variable of "peak-jerk"

    def _params(self, h: np.ndarray, scale: float, escale: float = 1.0) -> np.ndarray:
        parts = [h, [scale]]
        if self.objective == "peak-jerk":
            parts.append([escale])
        if self.objective == "vdv":
            maps = _filter_maps(h)  # (N, tau, row, col) -> columns r0 + 4 i + c with r0 = 8 tau + 4 row
            parts.append(maps.reshape(self.n, 16).ravel(order="F"))
        return np.concatenate([np.asarray(p, dtype=float).ravel() for p in parts])

    def _primal(self, guess: MeshSolution) -> np.ndarray:
        parts = [guess.x, guess.v, guess.a, guess.u]
        if self.objective == "peak-jerk":
            parts.append([float(np.max(np.abs(guess.u)))])
        if self.objective == "vdv":
            z = guess.extra.get("z")
            parts += list(z) if z is not None else [np.zeros(self.n + 1), np.zeros(self.n + 1)]
        return np.concatenate([np.asarray(p, dtype=float).ravel() for p in parts])

    def solve(self, ocp: OCP, h: np.ndarray, guess: MeshSolution, warm: dict | None = None) -> MeshSolution:
        """Minimise the objective on the mesh ``h`` [s] (N lengths) from ``guess`` (a motion on that mesh)."""
        n = self.n
        h = np.asarray(h, dtype=float)
        if h.shape != (n,):
            raise ProfileError(f"mesh: expected {n} interval lengths, got {h.shape}")
        lo, hi = _state_bounds(ocp, n)
        if self.objective == "peak-jerk":
            lo.append(np.zeros(1))
            hi.append(np.full(1, _INF))
        if self.objective == "vdv":
            zl, zu = np.full(n + 1, -_INF), np.full(n + 1, _INF)
            zl[0] = zu[0] = 0.0  # the filter starts from rest with the vehicle
            lo += [zl, zl]
            hi += [zu, zu]
        lbx, ubx = np.concatenate(lo), np.concatenate(hi)
        lbg = [np.zeros(3 * n), np.zeros(n)]
        ubg = [np.zeros(3 * n), np.full(n, ocp.limits.max_speed)]
        if self.objective == "peak-jerk":
            lbg += [np.full(n, -_INF), np.zeros(n)]
            ubg += [np.zeros(n), np.full(n, _INF)]
        if self.objective == "vdv":
            lbg += [np.zeros(2 * n)]
            ubg += [np.zeros(2 * n)]
        bounds = {"lbx": lbx, "ubx": ubx, "lbg": np.concatenate(lbg), "ubg": np.concatenate(ubg)}
        x0 = self._primal(guess)
        lam = None if warm is None else (warm["lam_x"], warm["lam_g"])
        iters, wall = 0, 0.0
        # The objective is scaled to ~1 at the starting point, so that IPOPT's tolerances mean the
        # same for a 10 s and a 100 s trip. A start far from the optimum (the objective falls by
        # decades: the VDV surrogate scales as T^-7) would leave the scaled optimum tiny and stop
        # IPOPT early, so the solve is repeated from its result, rescaled, until the objective
        # stops falling by more than a factor 2 (a log objective would do this in one solve but
        # makes the Hessian dense).
        for _ in range(_RESCALE_ROUNDS):
            raw = float(self._measure(x0, self._params(h, 1.0, 1.0)))
            if self.objective == "peak-jerk":
                e = float(np.sum(x0[3 * (n + 1):3 * (n + 1) + n] ** 2 * h))
                scale, escale = 1.0 / max(x0[self._s_index], 1e-12), 1.0 / max(e, 1e-12)
            else:
                scale, escale = 1.0 / max(raw, 1e-300), 1.0
            args = {"x0": x0, "p": self._params(h, scale, escale), **bounds}
            solver = self._solvers[lam is not None]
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
        parts = np.split(x0, np.cumsum(self._sizes)[:-1])
        x, v, a, u = parts[:4]
        extra = {"lam_x": lam[0], "lam_g": lam[1], "scale": scale}
        if self.objective == "vdv":
            extra["z"] = (parts[4], parts[5])
        return MeshSolution(h.copy(), x, v, a, u, status, iters, wall, float(res["f"]) / scale, extra)


@functools.lru_cache(maxsize=8)
def time_transcription(n_intervals: int = 40, max_iter: int = 3000) -> TimeTranscription:
    """The compiled minimum-time transcription on N intervals (built once per N and iteration cap)."""
    return TimeTranscription(n_intervals, max_iter)


@functools.lru_cache(maxsize=16)
def comfort_transcription(objective: str, n_intervals: int = 200, max_iter: int = 3000) -> ComfortTranscription:
    """The compiled comfort transcription for an objective on N intervals (built once per triple)."""
    return ComfortTranscription(objective, n_intervals, max_iter)


__all__ = ["OCP", "build_ocp", "OBJECTIVES", "COMFORT_OBJECTIVES", "MeshSolution", "TimeTranscription",
           "ComfortTranscription", "time_transcription", "comfort_transcription", "OptimisationError",
           "ACCEPTED_STATUSES"]
