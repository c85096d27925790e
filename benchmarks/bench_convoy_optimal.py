"""Benchmark of `evaluation.convoy_optimal` (issue 13: convoy-optimal lead behind fig16 <= 300 ms,
a 12-point convoy-aware front behind fig16, verified, <= 5 s).

Times, in one run and interleaved (`_timing.paired_times`), on the paper's trip (720 m, 15.4 m/s,
+-2.5 m/s^2, lead |j| <= 0.5 m/s^3, mesh step 0.5 s, follower jerk sampled every 0.25 s to
T + 20 s):

* old: the former implementation, kept here since the library's is gone: the same QP solved by
  constraint generation, each round a new dense qpOASES problem through ``casadi.conic``
  (`old_profile`, a copy of the former solve path);
* new: `convoy_optimal_profile` (the follower-jerk map built once per call, PIQP dense through
  `profiles.qp.solve_qp`, every answer verified on the full problem);

for one lead behind fig16 and behind fig09 at the smooth profile's travel time (60.18 s), and
for the 12-point convoy-aware front behind fig16 (`convoy_optimal_front`: the map built once, the
QP warm started along the travel times, each lead verified by a full 1 ms simulation with the
worst follower's peak jerk and VDV; the old way: a cold old solve per point, the same simulation
and measures). Prints wall-clock medians (the targets are on them), ratios, the CPU time of each
path (`time.process_time`: what a shared machine's waits for a core do not inflate) and the
agreement of the optimum (the QP's objective and its peak bound s, relative).

Run by hand: ``python benchmarks/bench_convoy_optimal.py`` (about 3 minutes); ``--quick``: one
round, the old front left out (about 40 s).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import math
import os
import statistics
import sys
import time

import numpy as np
from _timing import paired_times  # noqa: E402  (benchmarks/ is sys.path[0] when run as a script)

import platoon
import profiles
from evaluation import convoy_optimal as C
from evaluation.convoy_optimal import follower_map
from evaluation.pareto import CONVOY_JMAX, convoy_front_times
from profiles import comfort
from profiles.limits import ProfileLimits

D, DT = 720.0, 1e-3
LIM = ProfileLimits(15.4, 2.5, 2.5, CONVOY_JMAX)
FRONT_POINTS = 12


# ---------------------------------------------------------------------------------------------
# The former implementation (evaluation.convoy_optimal before issue 13), solve path only


@contextlib.contextmanager
def _quiet_stdout():
    """qpOASES prints its licence banner on first use whatever ``printLevel`` says."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as null, contextlib.redirect_stdout(io.StringIO()):
            os.dup2(null.fileno(), 1)
            yield
    finally:
        try:
            import ctypes

            ctypes.CDLL(None).fflush(None)
        except (OSError, AttributeError):
            pass
        os.dup2(saved, 1)
        os.close(saved)


def old_profile(convoy, travel_time: float, lim: ProfileLimits = LIM, h: float = 0.5, q: int = 2, tail: float = 20.0,
                w_smooth: float = 0.05, speed_points: int = 2) -> tuple[np.ndarray, float]:
    """The former `convoy_optimal_profile`'s solve: returns the mesh jerks J [m/s^3] and s [m/s^3]."""
    import casadi as ca

    k_step = int(round(h / DT))
    N = int(math.floor(travel_time / h + 1e-9))
    T = N * h
    horizon = T + tail
    kernel = C.convoy_kernel(convoy, DT, h, horizon)
    rows = int(round(horizon / (h / q))) + 1
    H = C.toeplitz_rows(kernel, N, k_step, k_step // q, rows)
    delta = h / q
    a_n, v_n, x_n = C.node_matrices(N, h)
    jcap = lim.max_jerk
    v_sub = C.speed_matrix(N, h, speed_points)
    margin = jcap * (h / speed_points) ** 2 / 8
    nz = N + 1
    inf = np.inf
    zcol = lambda m: np.zeros((m.shape[0], 1))  # noqa: E731
    fixed = np.vstack([np.hstack([a_n, zcol(a_n)]), np.hstack([v_sub, zcol(v_sub)]), np.hstack([x_n[-1:], [[0.0]]])])
    f_lo = np.concatenate([np.full(N, -lim.max_decel), np.zeros(v_sub.shape[0]), [D]])
    f_hi = np.concatenate([np.full(N, lim.max_accel), np.full(v_sub.shape[0], lim.max_speed - margin), [D]])
    f_lo[N - 1] = f_hi[N - 1] = 0.0
    f_lo[N + v_sub.shape[0] - 1] = f_hi[N + v_sub.shape[0] - 1] = 0.0
    fs = 1.0 / np.abs(fixed).max(axis=1)
    fixed, f_lo, f_hi = fixed * fs[:, None], f_lo * fs, f_hi * fs
    hrow = np.abs(H).max(axis=1)
    hs = 1.0 / np.maximum(hrow, 1e-3 * hrow.max())
    lbx, ubx = np.full(nz, -inf), np.full(nz, inf)
    lbx[:N], ubx[:N] = -jcap, jcap
    lbx[N] = 0.0
    Q = np.zeros((nz, nz))
    Dm = np.diff(np.eye(N), axis=0)
    Q[:N, :N] += 2 * w_smooth / h * Dm.T @ Dm + 2 * 1e-9 * np.eye(N)
    g = np.zeros(nz)
    g[N] = 1.0
    Qd = ca.DM(Q)
    active = np.zeros(H.shape[0], dtype=bool)
    active[::max(1, int(round(1.0 / delta)))] = True
    rounds = 0
    while True:
        rounds += 1
        Hk = H[active] * hs[active, None]
        A = np.vstack([np.hstack([Hk, -hs[active, None]]), np.hstack([Hk, hs[active, None]]), fixed])
        lba = np.concatenate([np.full(Hk.shape[0], -inf), np.zeros(Hk.shape[0]), f_lo])
        uba = np.concatenate([np.zeros(Hk.shape[0]), np.full(Hk.shape[0], inf), f_hi])
        Ad = ca.DM(A)
        with _quiet_stdout():
            solver = ca.conic("convoy_qp", "qpoases", {"h": Qd.sparsity(), "a": Ad.sparsity()},
                              {"error_on_fail": False, "printLevel": "none", "nWSR": 100000})
            sol = solver(h=Qd, g=ca.DM(g), a=Ad, lba=ca.DM(lba), uba=ca.DM(uba), lbx=ca.DM(lbx), ubx=ca.DM(ubx))
        if not solver.stats().get("success", False):
            raise RuntimeError(f"old path: qpOASES failed: {solver.stats().get('return_status')}")
        z = np.asarray(sol["x"], dtype=float).ravel()
        excess = np.abs(H @ z[:N]) - z[N] * (1 + 1e-6)
        excess[active] = -inf
        bad = np.flatnonzero(excess > 0)
        if bad.size == 0 or rounds >= 30:
            break
        active[bad[np.argsort(excess[bad])[::-1][:200]]] = True
    return z[:N], float(z[N])


def old_lead(J: np.ndarray, h: float = 0.5) -> profiles.VelocityProfile:
    """The old path's profile on the 1 ms grid (end conditions projected, as it did)."""
    N = J.size
    k = int(round(h / DT))
    a_n, v_n, x_n = C.node_matrices(N, h)
    E = np.vstack([a_n[-1], v_n[-1], x_n[-1]])
    J = J + E.T @ np.linalg.solve(E @ E.T, np.array([0.0, 0.0, D]) - E @ J)
    jt = np.zeros(N * k + 1)
    jt[:N * k] = np.repeat(J, k)
    x, v, a = follower_map._exact_kinematics(jt, DT)
    a[-1], v[-1], x[-1] = 0.0, 0.0, D
    v = np.where(np.abs(v) < 1e-9, np.maximum(v, 0.0), v)
    return profiles.VelocityProfile(t=np.arange(jt.size) * DT, x=x, v=v, a=a, j=jt, smoothness=2)


def old_front(convoy, times) -> list[tuple[float, float, float]]:
    """The old way to a verified front: a cold old solve per point, then the same simulation and measures."""
    out = []
    for T in times:
        try:
            J, s = old_profile(convoy, T)
        except RuntimeError:  # too short on the mesh: the new front leaves it out too
            continue
        r = platoon.simulate(old_lead(J), convoy, dt=DT)
        out.append((s, max(comfort.peak_jerk(r.a[i], DT) for i in range(convoy.n)),
                    max(comfort.vdv(r.a[i], DT) for i in range(convoy.n))))
    return out


# ---------------------------------------------------------------------------------------------


def objective(J: np.ndarray, s: float, h: float = 0.5, w_smooth: float = 0.05) -> float:
    """The QP's objective s + w_smooth sum (dJ)^2 / Dl (without the 1e-9 ridge)."""
    return s + w_smooth * float(np.sum(np.diff(J) ** 2)) / h


def new_jerks(p: profiles.VelocityProfile) -> np.ndarray:
    k = int(round(p.meta["mesh_step_s"] / DT))
    return p.j[:p.meta["mesh_intervals"] * k:k]


def new_front(convoy, times):
    return C.convoy_optimal_front(D, LIM, convoy, times, dt=DT)


def median(ts: list[float]) -> float:
    return statistics.median(ts)


def with_cpu(fn, cpu: list[float]):
    """fn, recording its CPU time [s] (time.process_time, all threads) into `cpu`: on a shared
    machine the waits for a core inflate the wall time, not this."""
    def run():
        c0 = time.process_time()
        fn()
        cpu.append(time.process_time() - c0)
    return run


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one round, the old front left out")
    args = ap.parse_args()
    repeat = 1 if args.quick else 3
    t_smooth = profiles.cubic().travel_time
    convoys = {base: platoon.load_scenario(base).platoon for base in ("fig16", "fig09")}
    # warm up imports and compiled code on both paths (not timed)
    C.convoy_optimal_profile(200.0, LIM, convoys["fig16"], 30.0)
    with _quiet_stdout():
        try:
            old_profile(convoys["fig16"], 30.0, LIM)
        except RuntimeError:
            pass
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} at the start (timings are wall "
          "clock: on a loaded machine both columns stretch, the ratio less)")
    print(f"convoy-optimal lead, {D:g} m, {LIM.max_speed:g} m/s, +-{LIM.max_accel:g} m/s^2, |j| <= "
          f"{LIM.max_jerk:g} m/s^3, at T = {t_smooth:.2f} s (the smooth profile's); medians of {repeat} "
          f"interleaved rounds")
    print(f"{'case':<38} {'old [s]':>9} {'new [s]':>9} {'ratio':>7}  {'CPU old, new [s]':>16}  "
          f"{'s old, new [m/s^3]':>24}  {'rel. diff s':>11}  {'rel. diff objective':>19}  target (wall)")
    for base, convoy in convoys.items():
        res = {}
        cpu = {"old": [], "new": []}
        times = paired_times({"old": with_cpu(lambda res=res, convoy=convoy: res.__setitem__(
                                  "old", old_profile(convoy, t_smooth)), cpu["old"]),
                              "new": with_cpu(lambda res=res, convoy=convoy: res.__setitem__(
                                  "new", C.convoy_optimal_profile(D, LIM, convoy, t_smooth)), cpu["new"])},
                             repeat=repeat)
        J_old, s_old = res["old"]
        p_new = res["new"]
        s_new = p_new.meta["qp_worst_peak_jerk_mps3"]
        J_new = new_jerks(p_new)
        o_old, o_new = objective(J_old, s_old), objective(J_new, s_new)
        t_old, t_new = median(times["old"]), median(times["new"])
        target = "<= 0.3 s " + ("met" if t_new <= 0.3 else "NOT met") if base == "fig16" else ""
        print(f"{'one lead behind ' + base:<38} {t_old:9.3f} {t_new:9.3f} {t_old / t_new:7.1f}  "
              f"{median(cpu['old']):7.3f}, {median(cpu['new']):6.3f}  {s_old:.10f}, {s_new:.10f}  {abs(s_new - s_old) / s_old:11.1e}  "
              f"{abs(o_new - o_old) / abs(o_old):19.1e}  {target}")
    convoy = convoys["fig16"]
    times_f = convoy_front_times(D, LIM, FRONT_POINTS, C.DEFAULT_MESH_STEP)
    cpu_f: list[float] = []
    new_t = paired_times({"new": with_cpu(lambda: new_front(convoy, times_f), cpu_f)}, repeat=repeat)["new"]
    front = new_front(convoy, times_f)
    if args.quick:
        old_t, olds, old_cpu = None, None, float("nan")
    else:
        t0, c0 = time.perf_counter(), time.process_time()
        olds = old_front(convoy, times_f)
        old_t, old_cpu = time.perf_counter() - t0, time.process_time() - c0
    t_new = median(new_t)
    agree = ""
    if olds is not None and len(olds) == len(front):
        ds = max(abs(p.qp_worst_peak_jerk_mps3 - o[0]) / o[0] for p, o in zip(front, olds))
        dj = max(abs(p.worst_peak_jerk_mps3 - o[1]) / o[1] for p, o in zip(front, olds))
        agree = f"s {ds:.1e}, simulated peak {dj:.1e}"
    print(f"{f'{len(front)}-point front behind fig16, verified':<38} "
          f"{old_t if old_t is not None else float('nan'):9.3f} {t_new:9.3f} "
          f"{(old_t / t_new) if old_t is not None else float('nan'):7.1f}  {old_cpu:7.3f}, {median(cpu_f):6.3f}  "
          f"{agree:>24}  {'':>11}  {'':>19}  <= 5 s {'met' if t_new <= 5.0 else 'NOT met'}"
          + ("  (old front not run: --quick)" if old_t is None else "  (old: one run)"))
    print(f"load average {os.getloadavg()[0]:.1f} at the end")
    print()
    print("convoy-aware front behind fig16 (new): T [s], worst follower peak jerk QP / simulated [m/s^3], "
          "worst VDV [m/s^1.75], lead's jerk cap binds")
    for p in front:
        print(f"  {p.travel_time_s:6.2f}  {p.qp_worst_peak_jerk_mps3:.4f} / {p.worst_peak_jerk_mps3:.4f}  "
              f"{p.worst_vdv_mps175:.5f}  {'yes' if p.lead_jerk_cap_active else 'no'}")


if __name__ == "__main__":
    main()
