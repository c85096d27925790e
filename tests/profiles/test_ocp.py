"""Tests of profiles.ocp and profiles.limits: the problem declaration and its convex forms.

Oracles: the exact node states of `profiles.kinematics` (for the condensed map), the T-scaling of
the problem (a motion slowed by r has r^-5 the integral of j^2), a fine sampling of the returned
motion (for the speed bound between nodes), and hand-made wrong answers that verification must
reject.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from profiles import qp
from profiles.errors import ProfileError
from profiles.kinematics import node_states, node_times
from profiles.limits import ProfileLimits
from profiles.ocp import ConvexMesh, JerkQP, OptimisationError, PeakJerkLP, build_ocp


@pytest.mark.parametrize("field, value", [("max_speed", 0.0), ("max_accel", -1.0), ("max_decel", math.nan),
                                          ("max_jerk", 0.0), ("max_speed", math.inf), ("max_accel", "fast")])
def test_limits_reject_non_positive_and_nan_naming_the_field(field, value):
    kw = {"max_speed": 15.4, "max_accel": 2.5, "max_decel": 2.5, "max_jerk": 2.0, field: value}
    with pytest.raises(ProfileError, match=rf"^{field}: must be a finite number in [\[(]"):
        ProfileLimits(**kw)


def test_limits_are_frozen_and_hashable():
    lim = ProfileLimits(15.4, 2.5, 2.0)
    assert lim.max_jerk is None
    with pytest.raises(AttributeError):
        lim.max_speed = 10.0  # type: ignore[misc]
    assert hash(lim) == hash(ProfileLimits(15.4, 2.5, 2.0))
    assert ProfileLimits.comfortable(15.4).max_accel == 2.5
    assert lim.as_dict() == {"max_speed_mps": 15.4, "max_accel_mps2": 2.5, "max_decel_mps2": 2.0, "max_jerk_mps3": None}


def test_build_ocp_validates():
    lim = ProfileLimits(15.4, 2.5, 2.5)
    assert build_ocp(720, lim, "vdv").objective == "vdv"
    with pytest.raises(ProfileError, match="objective"):
        build_ocp(720, lim, "fuel")
    with pytest.raises(ProfileError, match="distance"):
        build_ocp(0.0, lim)
    with pytest.raises(ProfileError, match="limits"):
        build_ocp(720, {"max_speed": 15.4})


def test_condensed_map_is_the_exact_flow_and_independent_of_travel_time():
    rng = np.random.default_rng(5)
    f = rng.uniform(0.5, 2.0, 40)
    f /= f.sum()
    mesh = ConvexMesh(f)
    w = rng.normal(size=40)
    x, v, a = node_states(w, f)  # normalised: T = 1, D = 1
    s = mesh.S @ w
    np.testing.assert_allclose(s, np.concatenate([x[1:], v[1:], a[1:]]), atol=1e-13)
    # the jerk-optimal motion at T and at 2 T (all limits inactive) is the same normalised motion:
    # the physical integral of j^2 scales as T^-5
    lim = ProfileLimits(100.0, 50.0, 50.0)
    ocp = build_ocp(100.0, lim, "jerk")
    qp1, qp2 = JerkQP(mesh).solve(ocp, 30.0), JerkQP(mesh).solve(ocp, 60.0)
    assert qp2.objective_value == pytest.approx(qp1.objective_value / 32, rel=1e-12)


def test_speed_stays_within_bounds_between_nodes():
    """The Bernstein bound keeps v <= vmax inside intervals, not only at the nodes.

    A long trip on a coarse mesh (intervals of ~2 s) where the jerk-optimal motion cruises at
    vmax: sampled finely, the exact motion never exceeds the limit.
    """
    lim = ProfileLimits(10.0, 2.0, 2.0)
    ocp = build_ocp(1000, lim, "jerk")
    n, T = 60, 115.0
    sol = JerkQP(ConvexMesh(np.full(n, 1 / n))).solve(ocp, T)
    assert sol.success
    tau = np.linspace(0, 1, 101)[:, None] * sol.h[None, :]
    v = sol.v[:-1] + sol.a[:-1] * tau + sol.u * tau**2 / 2
    assert v.max() <= lim.max_speed + 1e-7
    assert v.min() >= -1e-7
    assert sol.v.max() > lim.max_speed - 1e-3  # the bound is active: the test can fail
    assert node_times(sol.h)[-1] == pytest.approx(T)


def _uniform_case():
    lim = ProfileLimits(15.4, 2.5, 2.5, 2.0)
    return build_ocp(720, lim, "jerk"), ConvexMesh(np.full(50, 1 / 50))


def test_a_perturbed_qp_answer_is_rejected_naming_the_point(monkeypatch):
    """DAQP made to return its optimum nudged by 1e-6 (relative), still called "solved":
    verification must refuse it and say which travel time and which residual failed; the jerk
    QP then falls back to PIQP, whose verified answer is the true optimum."""
    import daqp

    ocp, mesh = _uniform_case()
    good = JerkQP(mesh).solve(ocp, 61.0)
    real = daqp.solve

    def nudged(*args, **kwargs):
        x, f, flag, info = real(*args, **kwargs)
        return x * (1 + 1e-6), f, flag, info

    real_run = qp.QPModel._run

    def nudged_run(self):  # the persistent workspace's answer (`profiles.qp.QPModel`), nudged alike
        x, f, flag, info = real_run(self)
        return np.asarray(x) * (1 + 1e-6), f, flag, info

    monkeypatch.setattr(daqp, "solve", nudged)
    monkeypatch.setattr(qp.QPModel, "_run", nudged_run)
    lo, hi, jn = mesh.bounds(ocp, 61.0)
    with pytest.raises(OptimisationError, match=r"^travel time 61\.0000 s: daqp returned a point that fails "
                                                r"verification: primal violation") as info:
        qp.solve_qp(mesh.P, np.zeros(mesh.n), mesh.A, lo, hi, lb=-jn, ub=jn, label="travel time 61.0000 s")
    assert info.value.status == "verification failed"
    rescued = JerkQP(mesh).solve(ocp, 61.0)
    assert rescued.extra["qp"].solver == "piqp" and good.extra["qp"].solver == "daqp"
    assert rescued.objective_value == pytest.approx(good.objective_value, rel=1e-8)
    assert good.success and good.extra["qp"].residuals.primal < qp.PRIMAL_TOL


def test_an_early_stopped_interior_point_answer_is_rejected():
    """PIQP stopped after 3 iterations but reported as solved would be off by percent; the
    duality gap and stationarity residuals catch it, while the converged answer passes."""
    ocp, mesh = _uniform_case()
    lo, hi, jn = mesh.bounds(ocp, 61.0)
    args = (mesh.P, np.zeros(mesh.n), mesh.A, lo, hi)
    full = qp.solve_qp(*args, lb=-jn, ub=jn, solver="piqp")
    ref = qp.solve_qp(*args, lb=-jn, ub=jn, solver="daqp")
    assert full.objective == pytest.approx(ref.objective, rel=1e-8)
    import piqp

    s = piqp.DenseSolver()
    s.settings.verbose, s.settings.max_iter = False, 3
    eq = lo == hi
    s.setup(np.asfortranarray(mesh.P), np.zeros(mesh.n), np.asfortranarray(mesh.A[eq]), hi[eq],
            np.asfortranarray(mesh.A[~eq]), lo[~eq], hi[~eq], -jn, jn)
    s.solve()
    r = s.result
    y = np.zeros(lo.size)
    y[eq], y[~eq] = r.y, np.asarray(r.z_u) - np.asarray(r.z_l)
    res = qp.residuals(mesh.P, np.zeros(mesh.n), mesh.A, lo, hi, np.asarray(r.x), y,
                       np.asarray(r.z_bu) - np.asarray(r.z_bl), -jn, jn)
    assert res.failures()
    with pytest.raises(OptimisationError, match="travel time 61.0000 s"):
        qp.check(res, "travel time 61.0000 s", "piqp")
    with pytest.raises(OptimisationError, match="Maximum_Iterations_Exceeded"):
        qp.solve_qp(*args, lb=-jn, ub=jn, solver="piqp", max_iter=3)


def test_lp_verification_and_peak_jerk_against_the_bang_bang_bound():
    """HiGHS's answer passes verification and equals the four-phase bang-bang bound 32 D / T^3
    (no limit active); the same answer with its peak variable lowered fails it."""
    lim = ProfileLimits(15.0, 2.0, 2.0)
    ocp = build_ocp(100.0, lim, "peak-jerk")
    lp = PeakJerkLP(ConvexMesh(np.full(40, 1 / 40)))
    sol = lp.solve(ocp, 30.0)
    assert sol.objective_value == pytest.approx(32 * 100 / 30**3, rel=1e-9)
    r = sol.extra["lp"]
    assert max(r.residuals.primal, r.residuals.dual, r.residuals.gap) < 1e-8
    x = r.x.copy()
    x[-1] *= 1 - 1e-4
    l, u, lb, ub = lp.bounds(ocp, 30.0)
    res = qp.residuals(None, lp._c, lp._lp.A, l, u, x, r.y, r.z, lb, ub)
    assert res.failures() and "primal violation" in res.failures()[0]
    # the LP's rows are the problem's: its jerks give a rest-to-rest motion of 100 m within the limits
    x_, v_, a_ = node_states(sol.u, sol.h)
    assert x_[-1] == pytest.approx(100.0, rel=1e-9) and abs(v_[-1]) < 1e-9 and abs(a_[-1]) < 1e-9
    assert v_.min() > -1e-9 and v_.max() < 15.0 + 1e-9 and np.abs(a_).max() < 2.0 + 1e-9


def test_bad_solver_name_and_unsolvable_problem():
    with pytest.raises(ValueError, match="solver"):
        qp.solve_qp(np.eye(1), [0.0], [[1.0]], [0.0], [1.0], solver="osqp")
    with pytest.raises(OptimisationError) as info:  # x >= 1 and x <= 0
        qp.solve_qp(np.eye(1), [0.0], [[1.0]], [1.0], [np.inf], ub=[0.0], label="case 7")
    assert info.value.status == qp.INFEASIBLE and str(info.value).startswith("case 7: daqp failed: infeasible")


def test_vdv_parameters_with_the_filter_maps_computed_once_are_the_same():
    """`VdvTranscription.solve` computes the filter maps once per solve and hands them to `_params`."""
    from profiles.vdv_ocp import _filter_maps, vdv_transcription

    tr = vdv_transcription(12, 50)
    h = np.array([0.5] * 6 + [1.7] * 6)
    assert np.array_equal(tr._params(h, 3.0, _filter_maps(h)), tr._params(h, 3.0))


def test_hot_started_jerk_qps_equal_cold_ones_and_a_failure_sets_the_workspace_up_again(monkeypatch):
    """Along a front DAQP's workspace keeps its working set (`profiles.qp.QPModel`): each hot
    started answer is verified and equals the cold solve at that travel time; a refused answer
    leaves no workspace behind, so the next solve is set up afresh and succeeds."""
    ocp, mesh = _uniform_case()
    prob = JerkQP(mesh)
    prev = None
    for T in (58.0, 61.0, 64.0, 70.0):
        sol = prob.solve(ocp, T, warm=prev)
        r = sol.extra["qp"]
        assert r.solver == "daqp" and r is prob._model.last
        cold = JerkQP(mesh).solve(ocp, T)
        assert sol.objective_value == pytest.approx(cold.objective_value, rel=1e-10)
        np.testing.assert_allclose(sol.u, cold.u, rtol=0, atol=1e-9 * np.abs(cold.u).max())
        prev = r
    model = prob._model
    lo, hi, jn = mesh.bounds(ocp, 61.0)
    f = mesh.fractions
    real_run = qp.QPModel._run
    monkeypatch.setattr(qp.QPModel, "_run", lambda self: (lambda x, fv, fl, i: (np.asarray(x) * 1.01, fv, fl, i))(
        *real_run(self)))
    with pytest.raises(OptimisationError, match="travel time 61.0000 s: daqp returned a point that fails"):
        model.solve(lo, hi, -jn * f, jn * f, label="travel time 61.0000 s")
    assert model.last is None and model._model is None
    monkeypatch.setattr(qp.QPModel, "_run", real_run)
    again = model.solve(lo, hi, -jn * f, jn * f)
    assert again.objective == pytest.approx(JerkQP(mesh).solve(ocp, 61.0).extra["qp"].objective, rel=1e-10)


#: Two fronts' travel times [s], walked at once through one shared problem.
_FRONTS = ((58.0, 61.0, 64.0, 70.0), (59.0, 62.5, 66.0, 75.0))


def _walk(prob, ocp, ts, out: dict, key: str) -> None:
    """Solve a front's travel times in turn, each from the previous answer (``extra[key]``)."""
    prev = None
    for T in ts:
        sol = prob.solve(ocp, T, warm=prev)
        out[T], prev = sol, sol.extra[key]


def _walk_in_threads(prob, ocp, key: str) -> dict:
    """`_walk` of each of `_FRONTS` on its own thread, all through `prob`; every solution by T."""
    import threading

    got: dict = {}
    errors: list[BaseException] = []

    def run(ts):
        try:
            _walk(prob, ocp, ts, got, key)
        except BaseException as exc:  # noqa: BLE001  (reported by the main thread)
            errors.append(exc)

    threads = [threading.Thread(target=run, args=(ts,)) for ts in _FRONTS]
    for th in threads:
        th.start()
    for th in threads:
        th.join(60)
    assert not errors, errors
    return got


def test_a_shared_jerk_qp_hot_starts_only_from_its_own_last_answer():
    """`QPModel.solve_after` decides hot or not under the workspace's lock: a foreign answer is
    refused (None, nothing solved), the last one hot-starts. Two threads walking fronts through
    one `JerkQP` each get the cold solve's answers; that part would hold without the lock too
    (the QP is strictly convex and every answer verified, so a hot start from another front's
    working set costs iterations, not accuracy): it checks that sharing is safe, not the lock."""
    ocp, mesh = _uniform_case()
    prob = JerkQP(mesh)
    first = prob.solve(ocp, 60.0).extra["qp"]
    model = prob._model
    lo, hi, jn = mesh.bounds(ocp, 63.0)
    f = mesh.fractions
    other = JerkQP(mesh).solve(ocp, 60.0).extra["qp"]
    assert model.solve_after(other, lo, hi, -jn * f, jn * f) is None and model.last is first
    hot = model.solve_after(first, lo, hi, -jn * f, jn * f)
    assert hot is model.last and hot.objective == pytest.approx(JerkQP(mesh).solve(ocp, 63.0).extra["qp"].objective,
                                                                 rel=1e-10)
    cold = {T: JerkQP(mesh).solve(ocp, T).objective_value for ts in _FRONTS for T in ts}
    got = _walk_in_threads(prob, ocp, "qp")
    assert got.keys() == cold.keys()
    for T, sol in got.items():
        assert sol.objective_value == pytest.approx(cold[T], rel=1e-10), T


def test_lp_model_solve_cold_or_from_its_last_basis():
    """`LPModel.solve`: ``cold`` forgets the basis, otherwise HiGHS continues from its last answer
    (fewer iterations to the same optimum), the convention of a front walked in one thread."""
    ocp = build_ocp(720.0, ProfileLimits(15.4, 2.5, 2.5), "peak-jerk")
    prob = PeakJerkLP(ConvexMesh(np.full(200, 1 / 200)))
    lp = prob._lp
    first = prob.solve(ocp, 60.0).extra["lp"]
    l, u, lb, ub = prob.bounds(ocp, 61.0)
    warm = lp.solve(prob._c, l, u, lb, ub)
    cold = lp.solve(prob._c, l, u, lb, ub, cold=True)
    assert lp.last is cold and first.basis is not None
    assert warm.objective == pytest.approx(cold.objective, rel=1e-12)
    assert warm.iterations < cold.iterations


def test_a_shared_peak_jerk_lp_serves_threads_each_from_its_own_basis():
    """`LPModel` holds one HiGHS instance: solves take its lock, and `solve_after` restarts from
    the caller's own previous basis when another solve came between. Two threads walking fronts
    through one `PeakJerkLP` get the answers of two separate sequential walks."""
    ocp = build_ocp(720.0, ProfileLimits(15.4, 2.5, 2.5), "peak-jerk")
    mesh = ConvexMesh(np.full(200, 1 / 200))
    alone: dict = {}
    for ts in _FRONTS:
        _walk(PeakJerkLP(mesh), ocp, ts, alone, "lp")
    shared = _walk_in_threads(PeakJerkLP(mesh), ocp, "lp")
    assert shared.keys() == alone.keys()
    for T, sol in shared.items():
        r, ref = sol.extra["lp"], alone[T].extra["lp"]
        assert r.objective == pytest.approx(ref.objective, rel=1e-12), T
        np.testing.assert_allclose(r.x, ref.x, rtol=0, atol=1e-8)


def _vdv_case(n: int = 60, T: float = 62.0, jerk: float | None = None):
    """The paper's trip (720 m, 15.4 m/s, +-2.5 m/s^2) on the stretched time-optimal mesh of N
    intervals at T, with the jerk QP's optimum there (the VDV solve's start)."""
    from profiles import optimal

    lim = ProfileLimits(15.4, 2.5, 2.5, jerk)
    ocp = build_ocp(720, lim, "vdv")
    opt = optimal._time_optimal(720.0, lim)
    mesh = ConvexMesh(optimal._mesh(opt.breakpoints(optimal._PHASE_REL), n))
    return ocp, JerkQP(mesh).solve(ocp, T)


@pytest.mark.parametrize("jerk", [None, 2.0])
def test_vdv_interior_point_reaches_ipopts_optimum_and_passes_verification(jerk):
    """The banded interior point (`profiles._vdv_ipm`) and IPOPT on the same transcription, from
    the same start: the same optimum (the interior point's no higher than IPOPT's by more than
    1e-9 relative), both verified against CasADi's derivatives of the declaration."""
    from profiles.vdv_ocp import _filter_maps, vdv_transcription

    ocp, start = _vdv_case(jerk=jerk)
    tr = vdv_transcription(60, 3000)
    ipm = tr.solve(ocp, start.h, start)
    assert ipm.extra["solver"] == "ipm" and ipm.success and 5 < ipm.iterations < 60
    maps = _filter_maps(start.h)
    ref = tr._solve_ipopt(ocp, start.h, start, None, maps, tr._bounds(ocp))
    assert ref.extra["solver"] == "ipopt" and ref.success
    assert ipm.objective_value <= ref.objective_value * (1 + 1e-9)
    assert ipm.objective_value == pytest.approx(ref.objective_value, rel=1e-6)
    r = ipm.extra["residuals"]
    assert max(r.primal, r.dual) < qp.PRIMAL_TOL and r.gap < qp.GAP_TOL
    # a true motion: the node states follow the exact flow of the returned jerks, rest to rest
    x, v, a = node_states(ipm.u, ipm.h)
    np.testing.assert_allclose(np.stack([ipm.x, ipm.v, ipm.a]), np.stack([x, v, a]), atol=1e-7)
    assert ipm.x[-1] == pytest.approx(720.0, abs=1e-7) and abs(ipm.v[-1]) < 1e-8


def test_a_wrong_interior_point_answer_is_refused_and_ipopt_takes_over(monkeypatch):
    """The interior point made to return its optimum with the jerks nudged by 1e-6 (relative)
    and still 'converged': verification refuses it (naming the travel time), and the solve falls
    back to IPOPT, whose verified answer is the optimum."""
    from profiles import _vdv_ipm as vdv_ipm
    from profiles.vdv_ocp import IPM_DUAL_TOLS, vdv_transcription

    ocp, start = _vdv_case()
    tr = vdv_transcription(60, 3000)
    good = tr.solve(ocp, start.h, start)
    real = vdv_ipm.VdvProblem.solve

    def nudged(self, *args, **kwargs):
        r = real(self, *args, **kwargs)
        w = r.w.copy()
        w[:, 5] *= 1 + 1e-6
        return vdv_ipm.IPMResult(w, r.lam_dyn, r.lam_init, r.lam_end, r.mult, r.iterations, True, r.objective)

    monkeypatch.setattr(vdv_ipm.VdvProblem, "solve", nudged)
    calls = []
    verify = tr._verify
    monkeypatch.setattr(tr, "_verify", lambda *a, **k: calls.append(a[6]) or verify(*a, **k))
    rescued = tr.solve(ocp, start.h, start)
    # refused at both of the interior point's tolerances, then IPOPT's answer checked
    assert calls == ["interior point"] * len(IPM_DUAL_TOLS) + ["IPOPT"]
    assert rescued.extra["solver"] == "ipopt"
    assert rescued.objective_value == pytest.approx(good.objective_value, rel=1e-6)
    monkeypatch.setattr(tr, "_verify", verify)
    z1, z2 = good.extra["z"]
    x0 = np.concatenate([good.x, good.v, good.a, good.u * (1 + 1e-6), z1, z2])
    p = tr._params(good.h, good.extra["scale"])
    with pytest.raises(OptimisationError, match=r"^travel time 62\.0000 s: interior point returned a point that "
                                                r"fails verification: primal violation"):
        tr._verify(x0, p, tr._bounds(ocp), good.extra["lam_g"], good.extra["lam_x"], "travel time 62.0000 s",
                   "interior point", 1e-8)


def test_riccati_recursion_and_banded_lu_solve_the_same_kkt_system():
    """One KKT system of the interior point solved three ways: the Riccati recursion over the
    stages, the compiled banded LU and LAPACK's dgbtrf/dgbtrs: the same solution, and it
    satisfies the system."""
    from scipy.linalg import lapack

    from profiles import _vdv_ipm as vdv_ipm
    from profiles import _vdv_kkt as kkt
    from profiles.vdv_ocp import _filter_maps

    ocp, start = _vdv_case(n=30)
    h = start.h
    prob = vdv_ipm.VdvProblem(h, _filter_maps(h), 720.0, 15.4, 2.5, 2.5, None, 2 * math.pi, math.sqrt(0.5))
    st = prob.st
    rng = np.random.default_rng(3)
    blocks = rng.normal(size=(31, 6, 6))
    blocks = blocks @ blocks.transpose(0, 2, 1) + 0.1 * np.eye(6)  # stage blocks: positive definite
    base = np.zeros((st.size, st.ldab))
    base.ravel()[st.ones] = 1.0
    base.ravel()[st.phi] = base.ravel()[st.phi_t] = -prob.phi.ravel()
    base.ravel()[st.block] = blocks.ravel()
    rhs = rng.normal(size=st.size)
    rhs[-1] = 0.0  # the dummy unknown's row
    ric = kkt._Riccati(30).solve(blocks, prob.phi, rhs)
    lu = kkt._BandLU(base.copy())
    x_lu = lu.solve(rhs)
    L, piv, info = lapack.dgbtrf(base.T.copy(order="F"), kkt.KL, kkt.KU)
    x_lapack = lapack.dgbtrs(L, kkt.KL, kkt.KU, rhs[:, None], piv)[0][:, 0]
    assert info == 0 and lu.info == 0 and ric is not None
    np.testing.assert_allclose(x_lu, x_lapack, rtol=0, atol=1e-10 * np.abs(x_lapack).max())
    np.testing.assert_allclose(ric, x_lapack, rtol=0, atol=1e-9 * np.abs(x_lapack).max())
    K = np.zeros((st.size, st.size))  # the dense matrix back from its band
    for j in range(st.size):
        for d in range(kkt.KL, st.ldab):
            i = j + d - kkt.KL - kkt.KU
            if 0 <= i < st.size:
                K[i, j] = base[j, d]
    assert np.max(np.abs(K @ ric - rhs)) < 1e-9 * np.abs(rhs).max() * np.abs(K).max()


def test_filter_maps_equal_scipys_matrix_exponential():
    from scipy.linalg import expm

    from profiles.vdv_ocp import _HP_OMEGA, _HP_ZETA, _filter_maps

    h = np.array([0.0, 0.0026, 0.31, 0.31, 1.7, 6.2, 40.0])
    m = np.zeros((4, 4))
    m[0, 1], m[1, 0], m[1, 1], m[1, 2], m[2, 3] = 1.0, -_HP_OMEGA**2, -2 * _HP_ZETA * _HP_OMEGA, 1.0, 1.0
    want = np.stack([np.stack([expm(m * x / 2)[:2], expm(m * x)[:2]]) for x in h])
    np.testing.assert_allclose(_filter_maps(h), want, rtol=0, atol=1e-13)


def test_vdv_interior_point_compiled_steps_equal_their_numpy_forms(monkeypatch):
    """The interior point's residuals, KKT blocks and step pieces compiled (`profiles._vdv_ipm`
    kernels) and in numpy: the same iterations to the same optimum (rounding aside)."""
    from profiles import _vdv_ipm as vdv_ipm
    from profiles.vdv_ocp import vdv_transcription

    if vdv_ipm._step_kernels() is None:
        pytest.skip("no compiled kernels (numba missing or NUMBA_DISABLE_JIT)")
    ocp, start = _vdv_case(jerk=2.0)
    tr = vdv_transcription(60, 3000)
    fast = tr.solve(ocp, start.h, start)
    monkeypatch.setattr(vdv_ipm, "_step_kernels", lambda: None)
    slow = tr.solve(ocp, start.h, start)
    assert fast.extra["solver"] == slow.extra["solver"] == "ipm"
    assert abs(fast.iterations - slow.iterations) <= 1
    assert fast.objective_value == pytest.approx(slow.objective_value, rel=1e-9)
    np.testing.assert_allclose(fast.u, slow.u, rtol=0, atol=1e-6 * np.abs(slow.u).max())


def test_each_vdv_solve_has_riccati_work_arrays_of_its_own():
    """The compiled Riccati recursion releases the GIL, so two VDV solves on one mesh may run at
    once: they must not share its work arrays (a shared cache of them once did)."""
    from profiles import _vdv_kkt as kkt

    a, b = kkt._riccati(30), kkt._riccati(30)
    assert all(x is not y and not np.shares_memory(x, y) for x, y in zip(a.work, b.work))
