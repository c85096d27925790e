"""`evaluation.convoy_optimal`: the convoy-aware lead profile.

Checked against things the optimiser did not produce: the kernel against a direct simulation of
a multi-pulse lead (superposition, the linearity the transcription rests on), the node formulas
against the exact integration on the 1 ms grid, the limits on the returned 1 ms profile, and the
dominance claim on the real `platoon.simulate` response and `profiles.comfort` measures (not the
QP's sampled bound).
"""

import numpy as np
import pytest

import platoon
import profiles
from evaluation import convoy_optimal as C
from evaluation.convoy_optimal import follower_map
from evaluation.convoy_optimal import optimum
from evaluation.errors import EvaluationError
from profiles import comfort
from profiles.errors import InfeasibleProfileError
from profiles.limits import ProfileLimits

DT = 1e-3
LIMITS = ProfileLimits(15.4, 2.5, 2.5, 0.5)


@pytest.fixture(scope="module")
def convoy():
    return platoon.load_scenario("fig16").platoon


def test_kernel_superposition(convoy):
    """Three pulses (one of them two steps long) simulated directly == kernel superposed."""
    h, horizon = 0.5, 40.0
    k = int(round(h / DT))
    g = C.convoy_kernel(convoy, DT, h, horizon)
    n = g.shape[1]
    J = {0: 0.3, 3: -0.45, 4: -0.45, 9: 0.2}
    jl = np.zeros(n)
    for m, val in J.items():
        jl[m * k:(m + 1) * k] = val
    x, v, a = follower_map._exact_kinematics(jl, DT)
    lead = profiles.VelocityProfile(t=np.arange(n) * DT, x=x + 3.0, v=v, a=a, j=jl, smoothness=2)
    direct = platoon.simulate(lead, convoy, dt=DT, duration=lead.duration).j
    sup = np.zeros_like(direct)
    for m, val in J.items():
        sup[:, m * k:] += val * g[:, :n - m * k]
    assert np.abs(direct).max() > 0.1
    assert np.abs(direct - sup).max() < 1e-9


def test_node_formulas_match_exact_integration():
    rng = np.random.default_rng(1)
    h, N = 0.5, 30
    k = int(round(h / DT))
    J = rng.uniform(-1, 1, N)
    jl = np.zeros(N * k + 1)
    jl[:-1] = np.repeat(J, k)
    x, v, a = follower_map._exact_kinematics(jl, DT)
    a_n, v_n, x_n = C.node_matrices(N, h)
    nodes = np.arange(1, N + 1) * k
    assert np.allclose(a_n @ J, a[nodes], atol=1e-12)
    assert np.allclose(v_n @ J, v[nodes], atol=1e-10)
    assert np.allclose(x_n @ J, x[nodes], atol=1e-9)
    vs = C.speed_matrix(N, h, 5)
    assert np.allclose(vs @ J, v[np.arange(1, 5 * N + 1) * k // 5], atol=1e-10)


@pytest.fixture(scope="module")
def solved(convoy):
    smooth = profiles.cubic()
    prof = C.convoy_optimal_profile(720.0, LIMITS, convoy, smooth.travel_time, dt=DT)

    def measures(p):
        r = platoon.simulate(p, convoy, dt=DT)
        return ([comfort.peak_jerk(r.a[i], DT) for i in range(convoy.n)],
                [comfort.vdv(r.a[i], DT) for i in range(convoy.n)], r)

    return smooth, prof, measures(smooth), measures(prof)


def test_profile_meets_its_limits(solved):
    smooth, prof, _, _ = solved
    assert prof.dt == pytest.approx(DT)
    assert prof.smoothness == 2
    assert prof.x[-1] == pytest.approx(720.0, abs=1e-6) and prof.v[-1] == 0.0 and prof.a[-1] == 0.0
    assert prof.travel_time is not None and prof.travel_time <= smooth.travel_time
    assert prof.v.min() >= -1e-6 and prof.v.max() <= LIMITS.max_speed + 1e-6
    assert np.abs(prof.a).max() <= 2.5 + 1e-6
    assert np.abs(comfort.jerk(prof.a, DT)).max() <= 0.5 + 1e-6
    # the stored jerk is the exact derivative of the stored acceleration on the grid
    assert np.allclose(np.diff(prof.a) / DT, prof.j[:-1], atol=1e-6)
    for key in ("status", "iterations", "solve_time_s", "objective"):
        assert key in prof.meta


def test_dominates_smooth_behind_the_new_gains(solved):
    """The issue's claim, on the real simulated convoy (fig16: 5 vehicles, h = 0.6 s, new gains)."""
    smooth, prof, (pj_s, vdv_s, _), (pj_c, vdv_c, r) = solved
    assert max(pj_s) == pytest.approx(0.5889, abs=5e-4)      # smooth's worst-vehicle peak jerk
    assert max(vdv_s) == pytest.approx(0.01360, abs=5e-5)    # and VDV (vehicle 1)
    assert prof.travel_time <= smooth.travel_time
    # measured: 0.497 m/s^3 (vs 0.589) and 0.0127 m/s^1.75 (vs 0.0136) at T = 60.0 s (vs 60.18)
    assert max(pj_c) < max(pj_s)
    assert max(vdv_c) < max(vdv_s)
    assert not r.collided.any()
    # the QP's sampled bound is a lower bound of the true peak, and close to it
    assert prof.meta["qp_worst_peak_jerk_mps3"] <= max(pj_c) + 1e-9
    assert max(pj_c) < 1.05 * prof.meta["qp_worst_peak_jerk_mps3"]


def test_qp_bound_against_an_independent_lp(solved, convoy):
    """scipy's HiGHS LP on the same sampled minimax problem (no smoothing term) gives s* <= s_qp:
    the QP's solution is feasible for the LP, and the smoothing term costs it only a few per cent."""
    from scipy.optimize import linprog

    smooth, prof, _, _ = solved
    h, q, tail = C.DEFAULT_MESH_STEP, C.DEFAULT_SAMPLES_PER_STEP, C.DEFAULT_TAIL
    N = prof.meta["mesh_intervals"]
    T = N * h
    k = int(round(h / DT))
    H = C.toeplitz_rows(C.convoy_kernel(convoy, DT, h, T + tail), N, k, k // q, int(round((T + tail) / (h / q))) + 1)
    a_n, _, x_n = C.node_matrices(N, h)
    vs = C.speed_matrix(N, h, 2)
    margin = 0.5 * (h / 2) ** 2 / 8
    col = lambda m: np.zeros((m.shape[0], 1))  # noqa: E731
    one = np.ones((H.shape[0], 1))
    A_ub = np.vstack([np.hstack([H, -one]), np.hstack([-H, -one]), np.hstack([a_n, col(a_n)]),
                      np.hstack([-a_n, col(a_n)]), np.hstack([vs, col(vs)]), np.hstack([-vs, col(vs)])])
    b_ub = np.concatenate([np.zeros(2 * H.shape[0]), np.full(2 * N, 2.5), np.full(vs.shape[0], 15.4 - margin),
                           np.zeros(vs.shape[0])])
    A_eq = np.vstack([np.append(a_n[-1], 0), np.append(vs[-1], 0), np.append(x_n[-1], 0)])
    c = np.zeros(N + 1)
    c[-1] = 1.0
    res = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=[0, 0, 720.0], bounds=[(-0.5, 0.5)] * N + [(0, None)],
                  method="highs")
    assert res.status == 0
    s_qp = prof.meta["qp_worst_peak_jerk_mps3"]
    # measured: s* = 0.4698, s_qp = 0.4905 m/s^3
    assert res.fun <= s_qp + 1e-6
    assert s_qp < 1.06 * res.fun


def test_too_short_is_infeasible(convoy):
    with pytest.raises(InfeasibleProfileError, match="infeasible"):
        C.convoy_optimal_profile(720.0, LIMITS, convoy, 40.0)


def test_bad_mesh_step(convoy):
    with pytest.raises(EvaluationError, match="mesh_step"):
        C.convoy_optimal_profile(720.0, LIMITS, convoy, 60.0, mesh_step=0.0005)
    with pytest.raises(EvaluationError, match="samples_per_step"):
        C.convoy_optimal_profile(720.0, LIMITS, convoy, 60.0, samples_per_step=3)


def test_solver_output_kept_off_stdout():
    """`evaluation pareto --json` needs a clean stdout: no solver may print (qpOASES, the former
    solver, printed a licence banner whatever its options)."""
    import subprocess
    import sys

    code = ("import platoon; from evaluation import convoy_optimal as C; from profiles.limits import ProfileLimits\n"
            "P = platoon.load_scenario('fig16').platoon\n"
            "try: C.convoy_optimal_profile(720.0, ProfileLimits(15.4, 2.5, 2.5, 0.5), P, 40.0)\n"
            "except ValueError: print('ok')\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out == "ok\n"


# ---------------------------------------------------------------------------------------------
# The QP machinery: verification, the jerk cap, the warm-started front


@pytest.fixture(scope="module")
def jmap(convoy):
    return C.jerk_map(convoy, 62.0)


def test_a_perturbed_solver_answer_is_refused(convoy, jmap, monkeypatch):
    """PIQP made to return a point off its optimum (every jerk 1e-3 m/s^3 higher): profiles.qp's
    residuals refuse it, and the error names the travel time."""
    from profiles import qp
    from profiles.qp import OptimisationError

    real = qp._SOLVE["piqp"]

    def perturbed(*args, **kw):
        x, *rest = real(*args, **kw)
        x = x.copy()
        x[:-1] += 1e-3
        return (x, *rest)

    monkeypatch.setitem(qp._SOLVE, "piqp", perturbed)
    with pytest.raises(OptimisationError, match="travel time 60 s"):
        C.convoy_optimal_profile(720.0, LIMITS, convoy, 60.0, jmap=jmap)


def test_a_feasible_but_wrong_answer_is_refused_on_the_full_problem(convoy, jmap, monkeypatch):
    """A restricted solve that slipped through with the peak bound s 10 % too high: still primal
    feasible (every |H J| <= s) and stationary, so a feasibility check alone would pass it, but
    the followers' multipliers now push on slack rows (complementarity). The module's own check on
    the full problem refuses it, naming the travel time."""
    import dataclasses

    from profiles.qp import OptimisationError

    real = optimum._solve_qp

    def wrong(*args, **kw):
        res = real(*args, **kw)
        x = res.x.copy()
        x[-1] *= 1.1
        return dataclasses.replace(res, x=x)

    monkeypatch.setattr(optimum, "_solve_qp", wrong)
    with pytest.raises(OptimisationError, match="travel time 60 s.*complementarity"):
        C.convoy_optimal_profile(720.0, LIMITS, convoy, 60.0, jmap=jmap)


def test_the_verified_residuals_are_reported(solved):
    _, prof, _, _ = solved
    m = prof.meta
    assert m["kkt_primal"] <= C.PRIMAL_TOL and m["kkt_follower"] <= C.ROW_TOL
    assert m["kkt_stationarity"] <= C.DUAL_TOL and m["kkt_complementarity"] <= C.COMPLEMENTARITY_TOL


def test_whether_the_jerk_cap_binds_agrees_with_relaxing_it(convoy, jmap):
    """'Binds' must mean what it says: relaxing a binding cap lowers the optimum, relaxing a cap
    that does not bind changes nothing (measured at T = 60 s behind fig16: 0.5 binds, 0.7 not)."""
    def qp(jc):
        p = C.convoy_optimal_profile(720.0, ProfileLimits(15.4, 2.5, 2.5, jc), convoy, 60.0, jmap=jmap)
        return p.meta

    tight, looser, free, freer = qp(0.5), qp(0.55), qp(0.7), qp(0.8)
    assert tight["lead_jerk_cap_active"] and tight["lead_jerk_cap_intervals"] >= 1
    assert "binds" in tight["note"] and "--jmax" in tight["note"] and "0.5 m/s^3" in tight["note"]
    assert looser["qp_worst_peak_jerk_mps3"] < tight["qp_worst_peak_jerk_mps3"] - 1e-3  # measured 0.4851 vs 0.4905
    assert not free["lead_jerk_cap_active"] and "does not bind" in free["note"]
    # relaxing a cap that does not bind cannot help (measured 0.4771 at 0.8 against 0.4769 at 0.7:
    # slightly worse, as the speed margin jmax delta^2 / 8 grows with the cap)
    assert freer["qp_worst_peak_jerk_mps3"] >= free["qp_worst_peak_jerk_mps3"] - 1e-7


def test_front_matches_single_solves_and_the_simulation(convoy, jmap):
    """The warm-started front gives the optimum of a cold single solve (the warm start changes the
    path, not the answer); the simulated worst follower's peak jerk is at least the QP's sampled
    one and close to it; the same call gives the same bits."""
    times = [60.0, 61.0]
    front = C.convoy_optimal_front(720.0, LIMITS, convoy, times)
    again = C.convoy_optimal_front(720.0, LIMITS, convoy, times)
    assert [p.travel_time_s for p in front] == times
    for p, q in zip(front, again):
        assert np.array_equal(p.profile.j, q.profile.j) and p.worst_vdv_mps175 == q.worst_vdv_mps175
    for p in front:
        cold = C.convoy_optimal_profile(720.0, LIMITS, convoy, p.travel_time_s, jmap=jmap)
        assert p.qp_worst_peak_jerk_mps3 == pytest.approx(cold.meta["qp_worst_peak_jerk_mps3"], rel=1e-7)
        assert p.qp_worst_peak_jerk_mps3 <= p.worst_peak_jerk_mps3 + 1e-9
        assert p.worst_peak_jerk_mps3 < 1.05 * p.qp_worst_peak_jerk_mps3
        r = p.response
        assert p.worst_peak_jerk_mps3 == max(comfort.peak_jerk(r.a[i], DT) for i in range(convoy.n))
        assert p.lead_jerk_cap_active == p.profile.meta["lead_jerk_cap_active"]
        assert {"travel_time_s", "qp_worst_peak_jerk_mps3", "worst_peak_jerk_mps3", "worst_vdv_mps175",
                "lead_jerk_cap_active"} <= set(p.as_dict())
    assert front[1].worst_peak_jerk_mps3 < front[0].worst_peak_jerk_mps3  # more time, less jerk


def test_front_leaves_out_infeasible_times_or_raises(convoy):
    front = C.convoy_optimal_front(720.0, LIMITS, convoy, [40.0, 60.0])
    assert [p.travel_time_s for p in front] == [60.0]
    with pytest.raises(InfeasibleProfileError, match="infeasible"):
        C.convoy_optimal_front(720.0, LIMITS, convoy, [40.0], skip_infeasible=False)
    with pytest.raises(EvaluationError, match="times"):
        C.convoy_optimal_front(720.0, LIMITS, convoy, [])


def test_a_map_for_another_grid_is_refused(convoy, jmap):
    with pytest.raises(EvaluationError, match="jmap"):
        C.convoy_optimal_profile(720.0, LIMITS, convoy, 60.0, mesh_step=0.25, jmap=jmap)
    with pytest.raises(EvaluationError, match="horizon"):
        C.convoy_optimal_profile(720.0, LIMITS, convoy, 70.0, jmap=jmap)
