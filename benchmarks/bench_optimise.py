"""Benchmark of `profiles.optimise` (issue 13): the convex solvers against the former IPOPT path, in one run.

Cases (720 m, 15.4 m/s, +-2.5 m/s^2, N = 200 intervals; medians of interleaved runs,
`_timing.paired_times`, so that a shared machine's drift affects both alike):

* 20-point ``jerk`` front, end to end with its measures (no jerk limit, the command's default);
* the post-processing of one front point: the former eager 1 ms profile and its VDV (issue 13's
  first version) against `FrontPoint.from_motions` (profile sampled on first access, travel time
  and VDV from the grid's acceleration alone, a front's points through shared buffers), per
  point, their numbers compared bit for bit;
* 20-point ``peak-jerk`` front;
* jerk-limited minimum time (2 m/s^3), against ruckig too;
* one ``vdv`` point (T = 62 s);
* the whole command ``profiles optimise --distance 720 --vmax 15.4`` as a new process (import
  time included), the former package (extracted from git at `BASELINE_COMMIT`) against the
  current one.

"old" is the former implementation, kept below as it was (section "baseline"): IPOPT on the
multiple-shooting transcription for every front point (warm started along the front), the
free-mesh IPOPT minimum-time solve, and the measures from the 1 ms resampling. "new" is the
library (`profiles.optimal`). Agreement is the largest relative difference of the optima (the
solvers' objective values, exact functions of the piecewise-constant jerk in both), with the new
path's verification residuals. Each row gives wall times and process CPU times (for the
command: the child's user + system time), medians; on a loaded machine read the ratios and the
CPU times first. Run by hand: ``python benchmarks/bench_optimise.py`` (``--quick``: 5-point
fronts and 3 rounds, a smoke run).
"""

from __future__ import annotations

import argparse
import functools
import math
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

from profiles import kinematics, mintime, optimal
from profiles.kinematics import flow
from profiles.errors import InfeasibleProfileError, ProfileError
from profiles.front import FrontPoint
from profiles.limits import ProfileLimits
from profiles.ocp import OCP, OptimisationError, build_ocp
from profiles.profile import VelocityProfile

D, VMAX = 720.0, 15.4
LIM = ProfileLimits(VMAX, 2.5, 2.5)
LIM_J = ProfileLimits(VMAX, 2.5, 2.5, 2.0)
N = 200
DEFAULT_DT = 1e-3
COMFORT_OBJECTIVES = ("jerk", "peak-jerk", "vdv")
DEFAULT_MAX_ITER = 3000


# ============================================================================================ baseline
# The former implementation (profiles/ocp.py and profiles/optimal.py before issue 13), unchanged
# but for its docstrings, so that "old" keeps meaning what users ran.
def _expm(m):
    from scipy.linalg import expm

    return expm(m)


ACCEPTED_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


_HP_OMEGA = 2 * math.pi * 1.0


_HP_ZETA = math.sqrt(2) / 2


_IPOPT_QUIET = {"print_level": 0, "sb": "yes", "print_timing_statistics": "no"}


_INF = math.inf


_RESCALE_ROUNDS = 4


@dataclass(frozen=True, eq=False)
class MeshSolution:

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
        return float(np.sum(self.h))

    @property
    def success(self) -> bool:
        return self.status in ACCEPTED_STATUSES

    def stretched(self, travel_time: float) -> "MeshSolution":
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
            cache[key] = np.stack([_expm(m * hk / 2)[:2], _expm(m * hk)[:2]])
        out[k] = cache[key]
    return out


class ComfortTranscription:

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
    return TimeTranscription(n_intervals, max_iter)


@functools.lru_cache(maxsize=16)
def comfort_transcription(objective: str, n_intervals: int = 200, max_iter: int = 3000) -> ComfortTranscription:
    return ComfortTranscription(objective, n_intervals, max_iter)


TIME_INTERVALS = 40


_START_SLOWDOWNS = (1.2, 1.6, 2.4)


_REMESH_ROUNDS = 3


_FALLBACK_DOUBLINGS = 16


def _resample(sol: MeshSolution, name: str, meta: dict, dt: float = DEFAULT_DT) -> VelocityProfile:
    t, x, v, a, j = kinematics.sample_uniform(sol.h, sol.u, dt, sol.x, sol.v, sol.a)
    return VelocityProfile(t=t, x=x, v=v, a=a, j=j, name=name, smoothness=2, meta=meta)


def _on_mesh(sol: MeshSolution, h: np.ndarray) -> MeshSolution:
    nodes = kinematics.node_times(h)
    x, v, a, _ = kinematics.sample(nodes, sol.h, sol.u, sol.x, sol.v, sol.a)
    x[-1], v[-1], a[-1] = sol.x[-1], sol.v[-1], sol.a[-1]
    u = kinematics.sample(nodes[:-1] + h / 2, sol.h, sol.u, sol.x, sol.v, sol.a)[3]
    return MeshSolution(h.copy(), x, v, a, u, sol.status, sol.iterations, sol.solve_time_s, sol.objective_value)


@dataclass(frozen=True, eq=False)
class _TimeOptimal:
    travel_time: float
    breakpoints: np.ndarray  # phase boundaries [s], 0 ... T
    solution: MeshSolution | None  # None for the closed-form ramp
    status: str
    iterations: int
    solve_time_s: float


def _ramp_time(distance: float, lim: ProfileLimits) -> tuple[float, np.ndarray]:
    vmax, acc, dec = lim.max_speed, lim.max_accel, lim.max_decel
    if distance >= vmax**2 / (2 * acc) + vmax**2 / (2 * dec):
        vp = vmax
    else:
        vp = math.sqrt(2 * distance * acc * dec / (acc + dec))
    t1 = vp / acc
    cruise = (distance - vp**2 / (2 * acc) - vp**2 / (2 * dec)) / vp
    T = t1 + max(cruise, 0.0) + vp / dec
    bps = [0.0, t1] + ([t1 + cruise] if cruise > 1e-12 * T else []) + [T]
    return T, np.array(bps)


def _initial_guess(ocp: OCP, n: int) -> MeshSolution:
    from profiles.analytic import cubic

    lim = ocp.limits
    # a grid fine enough for the cubic's 100-sample minimum (it lasts longer than the ramp)
    t_ramp = _ramp_time(ocp.distance, lim)[0]
    dt = max(min(1e-2, t_ramp / 200), t_ramp / 100_000)
    p = cubic(ocp.distance, lim.max_speed, peak_accel=lim.max_accel, peak_decel=lim.max_decel, dt=dt)
    T = p.meta["travel_time_exact_s"]
    if lim.max_jerk is not None:  # slow down until the cubic's jerk is within the limit too
        T *= max(1.0, (float(np.abs(p.j).max()) / lim.max_jerk) ** (1 / 3))
    h = np.full(n, T / n)
    r = p.meta["travel_time_exact_s"] / T
    s = p.at_time(kinematics.node_times(h) * r)
    u = np.diff(s["a"] * r**2) / h
    return MeshSolution(h, s["x"], s["v"] * r, s["a"] * r**2, u, "", 0, 0.0, 0.0)


@functools.lru_cache(maxsize=64)
def _time_optimal(distance: float, limits: ProfileLimits) -> _TimeOptimal:
    if limits.max_jerk is None:
        T, bps = _ramp_time(distance, limits)
        return _TimeOptimal(T, bps, None, "analytic", 0, 0.0)
    ocp = build_ocp(distance, limits, "time")
    tt = time_transcription(TIME_INTERVALS)
    guess = _initial_guess(ocp, TIME_INTERVALS)
    iters, wall = 0, 0.0
    # The cubic guess touches the acceleration limits; slowed down it lies strictly inside them,
    # which IPOPT's restoration phase needs on some short, asymmetric trips (seen: 12 m with
    # 1.79 / 0.47 m/s^2). Slower starts are tried only if a faster one fails.
    for slow in _START_SLOWDOWNS:
        uniform = tt.solve(ocp, guess.stretched(slow * guess.travel_time), free_mesh=False)
        iters, wall = iters + uniform.iterations, wall + uniform.solve_time_s
        if uniform.success:
            break
    else:
        raise OptimisationError(f"minimum time: IPOPT failed on the uniform mesh: {uniform.status}", uniform.status)
    for start in (uniform, uniform.stretched(1.05 * uniform.travel_time)):
        free = tt.solve(ocp, start, free_mesh=True)
        iters, wall = iters + free.iterations, wall + free.solve_time_s
        if free.success:
            break
    else:
        raise OptimisationError(f"minimum time: IPOPT failed on the free mesh: {free.status}", free.status)
    # The free-mesh problem is not convex: when a phase shorter than the uniform step meets too
    # few intervals, IPOPT can stop with two phases merged into one interval of intermediate jerk
    # (seen: 561 m at 4.9 m/s, 3.7e-4 above ruckig). Re-meshing -- the same motion with the
    # intervals shared equally among its runs of constant jerk -- and solving again removes it;
    # repeated until the time stops falling.
    for _ in range(_REMESH_ROUNDS):
        again = tt.solve(ocp, _remesh(free, TIME_INTERVALS), free_mesh=True)
        iters, wall = iters + again.iterations, wall + again.solve_time_s
        if not again.success or again.travel_time >= free.travel_time * (1 - 1e-9):
            break
        free = again
    T = free.travel_time
    nodes = kinematics.node_times(free.h)
    # Phase boundaries: the free mesh's nodes, less those of (numerically) empty intervals.
    keep = np.concatenate(([True], free.h > 1e-7 * T))
    bps = nodes[keep]
    bps[-1] = T
    return _TimeOptimal(T, bps, free, free.status, iters, wall)


def _remesh(sol: MeshSolution, n: int) -> MeshSolution:
    T = sol.travel_time
    live = sol.h > 1e-9 * T
    h, u = sol.h[live], sol.u[live]
    scale = max(float(np.abs(u).max()), 1e-12)
    starts = np.concatenate(([True], np.abs(np.diff(u)) > 1e-6 * scale))
    edges = np.concatenate((np.flatnonzero(starts), [h.size]))
    lengths = np.array([h[i:j].sum() for i, j in zip(edges[:-1], edges[1:])])
    if lengths.size > n:
        return sol
    counts = np.full(lengths.size, n // lengths.size)
    counts[np.argsort(-lengths)[: n - counts.sum()]] += 1
    return _on_mesh(sol, np.repeat(lengths / counts, counts))


def _mesh(bps: np.ndarray, n: int) -> np.ndarray:
    lengths = np.diff(bps)
    if lengths.size > n:
        raise ProfileError(f"n_intervals: need at least {lengths.size} intervals for this motion, got {n}")
    total = lengths.sum()
    counts = np.maximum(1, np.floor(n * lengths / total).astype(int))
    while counts.sum() > n:
        counts[np.argmin(np.where(counts > 1, lengths / counts, np.inf))] -= 1
    while counts.sum() < n:
        counts[np.argmax(lengths / counts)] += 1
    return np.repeat(lengths / counts, counts) / total


def _time_point(distance: float, limits: ProfileLimits, dt: float) -> tuple[FrontPoint, _TimeOptimal]:
    opt = _time_optimal(distance, limits)
    meta = {"kind": "optimal", "objective": "time", "status": opt.status, "iterations": opt.iterations,
            "solve_time_s": opt.solve_time_s, "travel_time_exact_s": opt.travel_time, "limits": limits.as_dict(),
            "distance_m": distance}
    name = f"optimal-time-{opt.travel_time:.3f}s"
    if opt.solution is None:
        from profiles.analytic import ramp

        p = ramp(distance, limits.max_speed, accel=limits.max_accel, decel=limits.max_decel, dt=dt)
        prof = VelocityProfile(t=p.t, x=p.x, v=p.v, a=p.a, j=p.j, name=name, smoothness=1, meta={**p.meta, **meta})
    else:
        prof = _resample(opt.solution, name, meta, dt)
    return FrontPoint.from_profile(prof, "min-time"), opt


def _comfort_attempt(ocp: OCP, opt: _TimeOptimal, T: float, n: int, prev: MeshSolution | None,
                     warm: bool, max_iter: int) -> MeshSolution:
    h = _mesh(opt.breakpoints, n) * T
    same_mesh = prev is not None and np.allclose(prev.h / prev.travel_time, h / T, rtol=1e-12, atol=0.0)
    if same_mesh:
        g = prev.stretched(T)
        guess = MeshSolution(h, g.x, g.v, g.a, g.u, "", 0, 0.0, 0.0, g.extra)
    elif opt.solution is not None:
        guess = _on_mesh(opt.solution.stretched(T), h)
    elif prev is not None:
        guess = _on_mesh(prev.stretched(T), h)
    else:
        guess = _on_mesh(_initial_guess(ocp, n).stretched(T), h)
    tr = comfort_transcription(ocp.objective, n, max_iter)
    w = {"lam_x": prev.extra["lam_x"], "lam_g": prev.extra["lam_g"]} if (warm and same_mesh) else None
    return tr.solve(ocp, h, guess, warm=w)


def _finite_jerk_time_optimal(distance: float, limits: ProfileLimits, T: float) -> _TimeOptimal:
    from profiles.ranges import JERK

    t_ramp, _ = _ramp_time(distance, limits)
    jerk = 1.5 * (limits.max_accel + limits.max_decel) / (2 * max(T - t_ramp, 1e-12 * T))
    for _ in range(_FALLBACK_DOUBLINGS):
        jerk = min(jerk, JERK.high)  # the stand-in limit stays in the range a user may give
        opt = _time_optimal(distance, ProfileLimits(limits.max_speed, limits.max_accel, limits.max_decel, jerk))
        if opt.travel_time <= T * (1 - 1e-7):
            return opt
        if jerk >= JERK.high:
            break
        jerk *= 2
    raise InfeasibleProfileError(
        f"infeasible: {T:.4f} s is within {T - t_ramp:.3g} s of the minimum travel time {t_ramp:.4f} s, which only "
        f"infinite jerk attains; a finite-jerk profile (|j| <= {jerk:g} m/s^3) needs at least "
        f"{opt.travel_time * (1 + 1e-6):.4f} s (or ask for the minimum itself)")


def _comfort_solve(ocp: OCP, opt: _TimeOptimal, T: float, n: int, prev: MeshSolution | None,
                   warm: bool, max_iter: int = DEFAULT_MAX_ITER) -> MeshSolution:
    """One comfort solve at travel time T [s] on the stretched time-optimal mesh."""
    sol = _comfort_attempt(ocp, opt, T, n, prev, warm, max_iter)
    if not sol.success and ocp.limits.max_jerk is None and sol.status == "Infeasible_Problem_Detected":
        sol = _comfort_attempt(ocp, _finite_jerk_time_optimal(ocp.distance, ocp.limits, T), T, n, None, False,
                               max_iter)
    if not sol.success:
        raise OptimisationError(f"optimise: IPOPT failed at travel time {T:.4f} s: {sol.status}", sol.status)
    return sol


def _comfort_profile(ocp: OCP, sol: MeshSolution, n: int, dt: float, extra_meta: dict | None = None) -> VelocityProfile:
    T = sol.travel_time
    meta = {"kind": "optimal", "objective": ocp.objective, "status": sol.status, "iterations": sol.iterations,
            "solve_time_s": sol.solve_time_s, "travel_time_exact_s": T, "objective_value": sol.objective_value,
            "n_intervals": n, "limits": ocp.limits.as_dict(), "distance_m": ocp.distance, **(extra_meta or {})}
    return _resample(sol, f"optimal-{ocp.objective}-{T:.3f}s", meta, dt)


def old_front(objective: str, points: int, limits: ProfileLimits = LIM, n: int = N) -> list[tuple[float, float]]:
    """The former `optimise` loop: (travel time [s], IPOPT optimum) of each point, measures included.

    The optimum: integral j^2 [m^2/s^5] (``jerk``), peak |j| [m/s^3] (``peak-jerk``).
    """
    ocp = build_ocp(D, limits, objective)
    first, opt = _time_point(D, limits, DEFAULT_DT)
    T0 = opt.travel_time
    jl = limits.max_jerk is not None
    times = np.linspace(T0, 1.5 * T0, points) if jl else T0 + 0.5 * T0 * np.arange(1, points + 1) / points
    out, prev = [], None
    for k, T in enumerate(times):
        if jl and k == 0:
            continue
        sol = _comfort_solve(ocp, opt, float(T), n, prev, True)
        FrontPoint.from_profile(_comfort_profile(ocp, sol, n, DEFAULT_DT), f"opt-{k + 1:02d}")
        # the optimum without the 1e-6 integral-j^2 tie-break that the old peak-jerk objective carried
        value = float(np.abs(sol.u).max()) if objective == "peak-jerk" else sol.objective_value
        out.append((float(T), value))
        prev = sol
    return out


def old_minimum_time(limits: ProfileLimits) -> float:
    _time_optimal.cache_clear()
    return _time_optimal(D, limits).travel_time


def old_vdv_point(T: float) -> float:
    ocp = build_ocp(D, LIM, "vdv")
    sol = _comfort_solve(ocp, _time_optimal(D, LIM), T, N, None, False)
    FrontPoint.from_profile(_comfort_profile(ocp, sol, N, DEFAULT_DT))
    return sol.objective_value


# ============================================================================================ new
def new_front(objective: str, points: int, limits: ProfileLimits = LIM) -> list[tuple[float, float]]:
    f = optimal.optimise(D, limits, objective, points, n_intervals=N)
    return [(p.meta["travel_time_exact_s"], p.meta["objective_value"]) for p in f.points  # meta: no sampling
            if "objective_value" in p.meta]


def old_post(motion) -> tuple[float, float]:
    """The first issue-13 post-processing of a point: the 1 ms profile built at once, its travel time and VDV."""
    from profiles import comfort

    prof = motion.profile()
    return float(prof.travel_time), comfort.vdv(prof.a, prof.duration / (prof.n_samples - 1))


def new_post(motions) -> list[tuple[float, float]]:
    """`FrontPoint.from_motions` (what `optimise` calls once its solves are done): the same numbers
    from the grid's acceleration alone, through buffers shared by the points, the profiles left lazy."""
    return [(p.travel_time_s, p.vdv_mps175) for p in FrontPoint.from_motions(motions, [""] * len(motions))]


def new_vdv_point(T: float) -> float:
    return optimal.solve_profile(D, LIM, "vdv", T, n_intervals=N).meta["objective_value"]


def ruckig_time(limits: ProfileLimits) -> float:
    from ruckig import InputParameter, Result, Ruckig, Trajectory

    inp = InputParameter(1)
    inp.current_position, inp.current_velocity, inp.current_acceleration = [0.0], [0.0], [0.0]
    inp.target_position, inp.target_velocity, inp.target_acceleration = [D], [0.0], [0.0]
    inp.max_velocity, inp.max_acceleration = [limits.max_speed], [limits.max_accel]
    inp.min_acceleration, inp.max_jerk = [-limits.max_decel], [limits.max_jerk]
    traj = Trajectory(1)
    assert Ruckig(1).calculate(inp, traj) in (Result.Working, Result.Finished)
    return traj.duration


def agreement(old: list[tuple[float, float]], new: list[tuple[float, float]]) -> str:
    """Largest relative difference of the optima at equal travel times, and the largest excess of
    new over old (negative: the new optimum is lower, i.e. better, at every point)."""
    assert len(old) == len(new), (len(old), len(new))
    for (to, _), (tn, _) in zip(old, new):
        assert abs(to / tn - 1) < 1e-12, (to, tn)
    rel = [n / o - 1 for (_, o), (_, n) in zip(old, new)]
    return f"{max(abs(r) for r in rel):.1e} relative (new - old at most {max(rel):+.1e})"


#: The commit before issue 13's optimiser: its `profiles` package is the former command.
BASELINE_COMMIT = "a40d72c"


def _baseline_package(tmp: Path) -> Path | None:
    """The former `profiles` package extracted from git into tmp (None outside the repository)."""
    from _timing import extract_revision  # benchmarks/ is sys.path[0] when run as a script

    try:
        return extract_revision(BASELINE_COMMIT, tmp, ("profiles",))
    except (OSError, subprocess.CalledProcessError):
        return None


def command_times(repeat: int) -> dict[str, list[float]]:
    """Wall times [s] of the whole command as a new process (import time included), the former
    package (from git, `BASELINE_COMMIT`) and the current one alternating."""
    import os
    import tempfile

    argv = ["-m", "profiles", "optimise", "--distance", "720", "--vmax", "15.4"]
    with tempfile.TemporaryDirectory() as tmp:
        # the former package in a folder of its own: extracted into the working directory, it would
        # shadow the current one in the "new" runs too (`-m` puts the working directory first on sys.path)
        (Path(tmp) / "old").mkdir()
        old_pkg = _baseline_package(Path(tmp) / "old")
        envs = {"new": dict(os.environ)}
        if old_pkg is not None:
            envs["old"] = {**os.environ, "PYTHONPATH": str(old_pkg)}  # shadows the installed package
        fns = {name: (lambda e=env: subprocess.run([sys.executable, *argv], check=True, capture_output=True, env=e,
                                                   cwd=tmp))
               for name, env in envs.items()}
        return paired_times(fns, repeat, children=True)


def paired_times(fns: dict, repeat: int = 7, children: bool = False) -> dict[str, tuple[list[float], list[float]]]:
    """Wall and CPU times [s] of `repeat` rounds, each calling every fn once in turn (`_timing.paired_times`,
    with CPU time too): `time.process_time`, or with ``children`` the user + system time of the
    subprocesses each call waited for. Per fn: (sorted wall times, sorted CPU times)."""
    import resource

    def cpu() -> float:
        if children:
            r = resource.getrusage(resource.RUSAGE_CHILDREN)
            return r.ru_utime + r.ru_stime
        return time.process_time()

    out: dict[str, tuple[list[float], list[float]]] = {name: ([], []) for name in fns}
    for _ in range(repeat):
        for name, fn in fns.items():
            c0, t0 = cpu(), time.perf_counter()
            fn()
            out[name][0].append(time.perf_counter() - t0)
            out[name][1].append(cpu() - c0)
    return {name: (sorted(w), sorted(c)) for name, (w, c) in out.items()}


def row(what: str, t: dict, target: str, agree: str) -> None:
    """One line: old and new median wall [ms] and ratio, then the same for CPU time, target, agreement."""
    med = statistics.median
    cells = []
    for k in (0, 1):  # wall, CPU
        new = med(t["new"][k])
        old = med(t["old"][k]) if "old" in t else None
        cells += ["" if old is None else f"{1e3 * old:.1f}", f"{1e3 * new:.2f}", "" if old is None else f"{old / new:.1f}x"]
    print(f"  {what:<38} {cells[0]:>9} {cells[1]:>9} {cells[2]:>7}  {cells[3]:>9} {cells[4]:>9} {cells[5]:>7}  "
          f"{target:<8} {agree}")


def main() -> None:
    parser = argparse.ArgumentParser(description="Time profiles.optimise (convex) against the former IPOPT path.")
    parser.add_argument("--quick", action="store_true", help="5-point fronts, 3 rounds (a smoke run)")
    args = parser.parse_args()
    points, rounds = (5, 3) if args.quick else (20, 5)
    med = statistics.median

    # warm up both (compiles the IPOPT transcriptions, builds the QP/LP matrices once per mesh)
    for obj in ("jerk", "peak-jerk"):
        old_front(obj, points)
        new_front(obj, points)
    print(f"profiles.optimise benchmark: {D:g} m, vmax {VMAX:g} m/s, +-2.5 m/s^2, N = {N}, {points}-point fronts, "
          f"medians of {rounds} interleaved rounds [ms]")
    print(f"  {'case':<38} {'old wall':>9} {'new wall':>9} {'ratio':>7}  {'old CPU':>9} {'new CPU':>9} {'ratio':>7}  "
          f"{'target':<8} agreement of the optima")

    res = {}
    for obj in ("jerk", "peak-jerk"):
        t = paired_times({"old": lambda o=obj: res.__setitem__(("old", o), old_front(o, points)),
                          "new": lambda o=obj: res.__setitem__(("new", o), new_front(o, points))}, rounds)
        agree = agreement(res[("old", obj)], res[("new", obj)])
        target = "100 ms" if obj == "jerk" else "300 ms"
        row(f"{points}-point {obj} front, end to end", t, target, agree)
    # per-point cost of the new path: solve and measures apart
    f = optimal.optimise(D, LIM, "jerk", points, n_intervals=N)
    solve = med(p.solve_time_s for p in f.points)
    print(f"    new jerk front: median solver time {1e3 * solve:.2f} ms a point (DAQP, hot started); the rest is the "
          "measures (next row), the verification and the mesh's matrices, built once")

    motions = [p.motion for p in f.points]
    t = paired_times({"old": lambda: res.__setitem__("post_old", [old_post(m) for m in motions]),
                      "new": lambda: res.__setitem__("post_new", new_post(motions))}, rounds)
    t = {k: ([w / len(motions) for w in ws], [c / len(motions) for c in cs]) for k, (ws, cs) in t.items()}
    same = all(o[0] == n[0] and o[1] == n[1] for o, n in zip(res["post_old"], res["post_new"]))
    row("post-processing of one point", t, "2 ms",
        "travel time and VDV " + ("identical, bit for bit" if same else "DIFFER"))

    t = paired_times({"old": lambda: res.__setitem__("tmin_old", old_minimum_time(LIM_J)),
                      "new": lambda: res.__setitem__("tmin_new", mintime.minimum_time(D, LIM_J)),
                      "ruckig": lambda: res.__setitem__("tmin_r", ruckig_time(LIM_J))}, rounds)
    rk = res["tmin_r"]
    row("jerk-limited minimum time", t, "1 ms",
        f"old {abs(res['tmin_old'] / rk - 1):.1e}, new {abs(res['tmin_new'] / rk - 1):.1e} from ruckig "
        f"({1e3 * med(t['ruckig'][0]):.3f} ms)")

    T = 62.0
    t = paired_times({"old": lambda: res.__setitem__("vdv_old", old_vdv_point(T)),
                      "new": lambda: res.__setitem__("vdv_new", new_vdv_point(T))}, max(3, rounds - 2))
    row(f"one vdv point (T = {T:g} s)", t, "100 ms",
        f"{abs(res['vdv_new'] / res['vdv_old'] - 1):.1e} relative (surrogate; new - old {res['vdv_new'] / res['vdv_old'] - 1:+.1e}: "
        f"new is the banded interior point, old IPOPT)")

    cmd = command_times(3 if args.quick else 5)
    row("profiles optimise --distance 720 --vmax 15.4", cmd, "1500 ms",
        "whole process; old: the package at " + (BASELINE_COMMIT if "old" in cmd else "(not in a git checkout)"))


if __name__ == "__main__":
    main()
