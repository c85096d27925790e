"""Tests of profiles.optimal: optimal rest-to-rest profiles and their Pareto fronts.

Oracles we did not write:
* ruckig (Berscheid & Kroeger 2021), the time-optimal jerk-limited state-to-state motion, for
  the minimum travel time and the time-optimal profile itself;
* closed forms: the unconstrained minimum of integral j^2 dt over a rest-to-rest motion of
  duration T is the quintic x = D (10 s^3 - 15 s^4 + 6 s^5), s = t/T, with 720 D^2 / T^5; the
  least peak |jerk| over time T is the four-phase bang-bang motion (+J, -J, -J, +J, each T/4)
  with J = 32 D / T^3; without a jerk limit the minimum time is the ramp's D/v + v/(2a) + v/(2d);
* the paper's smooth (cubic) profile, whose integral j^2 the optimum must beat by >= 15 %.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from profiles import analytic, comfort
from profiles.errors import InfeasibleProfileError, ProfileError
from profiles.limits import ProfileLimits
from profiles.front import FrontPoint, JerkMotion, references, standing
from profiles.ocp import OptimisationError
from profiles.optimal import minimum_time, optimise, solve_profile
from profiles.output import jsonable

# The cubic (smooth) profile at its defaults: each phase has integral j^2 = 12 V^2 / T_r^3 with
# T_r = 1.5 V / a_peak (hand calculation, profiles.analytic), so 24 V^2 / T_r^3 = 2.3497 m^2/s^5.
CUBIC_JERK_SQ = 24 * 15.4**2 / (1.5 * 15.4 / 1.72) ** 3


# (distance [m], limits): cruising at vmax with amax reached; asymmetric decel; short trips where
# vmax is never reached (amax reached or not); a high-jerk short trip; a low-jerk long one.
CASES = [
    (720.0, ProfileLimits(15.4, 2.5, 2.5, 2.0)),
    (720.0, ProfileLimits(15.4, 2.5, 2.0, 1.0)),
    (20.0, ProfileLimits(15.4, 2.5, 2.5, 2.0)),
    (2.0, ProfileLimits(15.4, 2.5, 2.5, 2.0)),
    (100.0, ProfileLimits(30.0, 1.0, 3.0, 0.5)),
    (5.0, ProfileLimits(15.4, 1.0, 1.5, 5.0)),
    (300.0, ProfileLimits(20.0, 1.5, 1.5, 0.3)),
]


def _limit_violation(prof, lim: ProfileLimits, distance: float) -> float:
    """Largest violation of any limit or end condition by a 1 ms profile."""
    viol = [
        -prof.v.min(), prof.v.max() - lim.max_speed,
        prof.a.max() - lim.max_accel, -prof.a.min() - lim.max_decel,
        abs(prof.x[-1] - distance), abs(prof.v[-1]), abs(prof.a[-1]), abs(prof.x[0]), abs(prof.v[0]), abs(prof.a[0]),
    ]
    if lim.max_jerk is not None:
        viol.append(np.abs(prof.j).max() - lim.max_jerk)
    return float(max(viol))


def test_minimum_time_matches_ruckig_within_0p1_percent(ruckig_trajectory):
    errors = []
    for distance, lim in CASES:
        ours = minimum_time(distance, lim)
        theirs = ruckig_trajectory(distance, lim).duration
        errors.append(abs(ours / theirs - 1))
    # The closed form (profiles.mintime) is exact: equal to ruckig's to rounding, far inside the 0.1 % asked.
    assert max(errors) < 1e-3
    assert max(errors) < 1e-9, f"worst relative error {max(errors):.2e}"


def test_short_trips_do_not_reach_vmax(ruckig_trajectory):
    for distance, lim in CASES[2:4]:
        prof = solve_profile(distance, lim, "time")
        assert prof.peak_speed < 0.9 * lim.max_speed
        exact = prof.meta["travel_time_exact_s"]
        assert exact == pytest.approx(ruckig_trajectory(distance, lim).duration, abs=1e-7)
        assert 0.0 <= prof.travel_time - exact <= prof.dt + 1e-9  # at rest (profiles.rest) at the next sample


def test_time_optimal_profile_follows_ruckig(ruckig_trajectory):
    distance, lim = CASES[1]
    prof = solve_profile(distance, lim, "time")
    traj = ruckig_trajectory(distance, lim)
    t = np.linspace(0, traj.duration, 2001)
    ref = np.array([[traj.at_time(float(tk))[i][0] for i in range(3)] for tk in t])
    s = prof.at_time(t)
    assert np.abs(s["x"] - ref[:, 0]).max() < 1e-2  # 1 ms grid interpolation of x, v, a
    assert np.abs(s["v"] - ref[:, 1]).max() < 5e-3
    assert np.abs(s["a"] - ref[:, 2]).max() < 2e-3
    assert prof.meta["status"] == "analytic" and prof.meta["iterations"] == 0  # the closed form of profiles.mintime


def test_minimum_time_without_jerk_limit_is_the_ramp_and_matches_ruckig(ruckig_trajectory):
    for distance, lim in [(720.0, ProfileLimits(15.4, 2.5, 2.5)), (10.0, ProfileLimits(15.4, 1.0, 2.0))]:
        ours = minimum_time(distance, lim)
        theirs = ruckig_trajectory(distance, lim).duration  # with a 1e7 m/s^3 jerk limit
        assert ours == pytest.approx(theirs, rel=1e-5)
    lim = ProfileLimits(15.4, 2.5, 2.5)
    assert minimum_time(720.0, lim) == pytest.approx(720 / 15.4 + 15.4 / 2.5, rel=1e-12)
    assert solve_profile(720.0, lim, "time").smoothness == 1  # the acceleration jumps: jerk unbounded


def test_jerk_optimum_beats_smooth_profile_by_15_percent():
    smooth = analytic.cubic(720, 15.4)
    s = smooth.summary()
    assert s["jerk_sq_integral_m2ps5"] == pytest.approx(CUBIC_JERK_SQ, rel=1e-3)
    # The smooth profile's own peak acceleration (1.72 m/s^2) as the limit: the comparison is fair.
    lim = ProfileLimits(15.4, analytic.PAPER_PEAK_ACCEL, analytic.PAPER_PEAK_ACCEL)
    opt = solve_profile(720, lim, "jerk", smooth.meta["travel_time_exact_s"])
    saving = 1 - opt.jerk_sq_integral / s["jerk_sq_integral_m2ps5"]
    assert saving >= 0.15
    assert saving == pytest.approx(0.1802, abs=2e-3)  # measured: 18.0 % (1.9261 against 2.3497 m^2/s^5)
    assert max(opt.peak_accel, opt.peak_decel) <= max(s["peak_accel_mps2"], s["peak_decel_mps2"]) + 1e-9
    assert opt.meta["travel_time_exact_s"] == pytest.approx(smooth.meta["travel_time_exact_s"], rel=1e-12)
    assert _limit_violation(opt, lim, 720) < 1e-6


def test_jerk_optimum_matches_the_quintic_when_no_limit_is_active():
    distance, T = 100.0, 30.0  # quintic: peak v 6.25 m/s, peak a 0.64 m/s^2, all inside the limits
    lim = ProfileLimits(15.0, 2.0, 2.0, 5.0)
    prof = solve_profile(distance, lim, "jerk", T)
    exact = 720 * distance**2 / T**5
    assert prof.jerk_sq_integral >= exact * (1 - 1e-4)  # piecewise-constant jerk cannot beat it
    assert prof.jerk_sq_integral == pytest.approx(exact, rel=1e-3)
    s = np.linspace(0, 1, 301)
    np.testing.assert_allclose(prof.at_time(s * T)["v"], distance / T * (30 * s**2 - 60 * s**3 + 30 * s**4), atol=5e-3)


def test_peak_jerk_optimum_matches_bang_bang_bound():
    distance, T = 100.0, 30.0
    lim = ProfileLimits(15.0, 2.0, 2.0)
    prof = solve_profile(distance, lim, "peak-jerk", T)
    exact = 32 * distance / T**3
    assert prof.peak_jerk >= exact * (1 - 1e-6)
    assert prof.peak_jerk == pytest.approx(exact, rel=1e-4)  # measured: 2e-9


@pytest.fixture(scope="module")
def jerk_front():
    return optimise(720, ProfileLimits(15.4, 2.5, 2.5, 2.0), "jerk", points=20)


def test_front_is_monotone_and_spans_min_time_to_slack(jerk_front):
    f = jerk_front
    times = np.array([p.profile.meta["travel_time_exact_s"] for p in f.points])  # the solver's T
    m = f.measure()
    assert len(f.points) == 20 and f.dominated == 0
    assert times[0] == pytest.approx(minimum_time(720, f.limits), rel=1e-12)
    assert times[-1] == pytest.approx(1.5 * times[0], rel=1e-9)
    np.testing.assert_allclose(np.diff(times), np.diff(times)[0], rtol=1e-9)  # evenly spread
    assert np.all(np.diff(m) < 0)  # more time, less integral j^2
    assert f.points[0].status == "analytic"  # the time-optimal motion, in closed form
    assert all(p.status == "Solve_Succeeded" for p in f.points[1:])  # each verified (profiles.qp)


def test_every_front_profile_meets_its_limits_at_1ms(jerk_front):
    for p in jerk_front.points:
        prof = p.profile
        assert prof.dt == pytest.approx(1e-3, rel=1e-9)
        assert prof.smoothness == 2
        assert _limit_violation(prof, jerk_front.limits, 720) < 1e-6
        assert p.travel_time_s == prof.travel_time  # one definition (profiles.rest) ...
        assert abs(p.travel_time_s - prof.meta["travel_time_exact_s"]) <= prof.dt + 1e-9  # ... at rest within a sample
        assert p.vdv_mps175 == pytest.approx(comfort.vdv(prof.a, prof.dt), rel=1e-12)
        # the point's peaks are the exact ones of the piecewise-linear acceleration: the 1 ms
        # samples lie below them by at most peak jerk x dt, and meet them where a node is sampled
        for exact, sampled in ((p.peak_accel_mps2, prof.peak_accel), (p.peak_decel_mps2, prof.peak_decel)):
            assert sampled <= exact + 1e-12 and exact - sampled <= p.peak_jerk_mps3 * prof.dt + 1e-12
        assert p.peak_jerk_mps3 == pytest.approx(prof.peak_jerk, rel=1e-9)
        assert p.jerk_sq_integral_m2ps5 == pytest.approx(prof.jerk_sq_integral, rel=2e-2)
        # the samples are one motion: x is the integral of v to the accuracy of the rule
        assert abs(np.trapezoid(prof.v, prof.t) - prof.x[-1]) < 1e-6


def test_front_without_jerk_limit_and_other_objectives():
    lim = ProfileLimits(15.4, 2.5, 2.5)
    for objective in ("jerk", "peak-jerk"):
        f = optimise(720, lim, objective, points=6, n_intervals=120)
        times = [p.travel_time_s for p in f.points]
        assert times[0] > f.minimum_time_s  # unbounded objective at T_min itself: grid starts above it
        assert np.all(np.diff(f.measure()) < 0)
        for p in f.points:
            assert _limit_violation(p.profile, lim, 720) < 1e-6
    assert len(optimise(720, lim, "time").points) == 1


def test_jerk_limited_peak_jerk_front_of_the_papers_trip_is_solved():
    """The paper's trip with a 2 m/s^3 jerk limit, 20 points: the multiple-shooting LP (every
    bound a row) had HiGHS return a point 1.7e-8 outside its rows at 81.2449 s, which
    verification refused; the smaller LP of `profiles.ocp.PeakJerkLP` solves the whole front, each
    point verified, the peak |j| falling with the travel time and within the limit."""
    lim = ProfileLimits(15.4, 2.5, 2.5, 2.0)
    f = optimise(720, lim, "peak-jerk", points=20)
    peaks = f.measure()
    assert len(f.points) == 20 and np.all(np.diff(peaks) < 0) and peaks[0] <= 2.0 * (1 + 1e-9)
    assert all(p.status in ("Solve_Succeeded", "analytic") for p in f.points)


def test_vdv_objective_lowers_the_reported_vdv():
    lim = ProfileLimits(15.4, 2.5, 2.5)
    by_vdv = solve_profile(720, lim, "vdv", 62.0, n_intervals=120)
    by_jerk = solve_profile(720, lim, "jerk", 62.0, n_intervals=120)
    v_vdv = comfort.vdv(by_vdv.a, by_vdv.dt)
    v_jerk = comfort.vdv(by_jerk.a, by_jerk.dt)
    assert v_vdv < 0.5 * v_jerk  # the surrogate steers the real, band-limited VDV
    assert by_jerk.jerk_sq_integral < by_vdv.jerk_sq_integral  # and each wins its own measure
    assert _limit_violation(by_vdv, lim, 720) < 1e-6


def test_warm_started_front_equals_cold_front():
    lim = ProfileLimits(15.4, 2.5, 2.5, 2.0)
    warm = optimise(300, lim, "jerk", points=5, n_intervals=100)
    cold = optimise(300, lim, "jerk", points=5, n_intervals=100, warm_start=False)
    np.testing.assert_allclose(warm.measure(), cold.measure(), rtol=1e-6)


def test_travel_time_below_minimum_is_infeasible():
    lim = ProfileLimits(15.4, 2.5, 2.5, 2.0)
    tmin = minimum_time(720, lim)
    with pytest.raises(InfeasibleProfileError, match=r"^infeasible: the minimum travel time under these limits is 54\.1632 s"):
        solve_profile(720, lim, "jerk", 50.0)
    assert isinstance(InfeasibleProfileError("x"), ValueError)
    at_min = solve_profile(720, lim, "jerk", tmin)  # exactly the minimum: the time-optimal motion
    assert at_min.meta["objective"] == "time"


def test_solver_failure_is_typed_and_carries_the_status():
    with pytest.raises(OptimisationError) as info:
        optimise(720, ProfileLimits(15.4, 2.5, 2.5, 2.0), "jerk", points=3, n_intervals=50, max_iter=2)
    assert info.value.status == "Maximum_Iterations_Exceeded"
    assert "Maximum_Iterations_Exceeded" in str(info.value) and "travel time 67.7041 s" in str(info.value)
    assert isinstance(info.value, RuntimeError)
    for objective in ("peak-jerk", "vdv"):  # the LP's simplex and IPOPT have their caps too
        with pytest.raises(OptimisationError, match="Maximum_Iterations_Exceeded"):
            solve_profile(720, ProfileLimits(15.4, 2.5, 2.5, 2.0), objective, 60.0, n_intervals=50, max_iter=2)


def test_bad_arguments_name_the_parameter():
    lim = ProfileLimits(15.4, 2.5, 2.5)
    for kwargs, name in [({"objective": "comfort"}, "objective"), ({"points": 0}, "points"),
                         ({"slack": 1.0}, "slack"), ({"n_intervals": 3}, "n_intervals")]:
        with pytest.raises(ProfileError, match=name):
            optimise(720, lim, **kwargs)
    with pytest.raises(ProfileError, match="distance"):
        minimum_time(-1.0, lim)
    with pytest.raises(ProfileError, match="travel_time"):
        solve_profile(720, lim, "jerk", math.nan)
    with pytest.raises(ProfileError, match="dt"):
        optimise(720, lim, "vdv", dt=0.01)
    coarse = optimise(300, ProfileLimits(15.4, 2.5, 2.5, 2.0), "jerk", points=2, n_intervals=40, dt=0.01)
    assert math.isnan(coarse.points[0].vdv_mps175) and jsonable(coarse.points[0].to_dict())["vdv_mps175"] is None
    assert coarse.profiles[1].dt == pytest.approx(0.01)


def test_front_point_from_profile_and_json_ready_dict():
    lim = ProfileLimits(15.4, 2.5, 2.5)
    prof = solve_profile(720, lim, "jerk", 60.0, n_intervals=80)
    p = FrontPoint.from_profile(prof, "x")
    assert prof.meta["travel_time_exact_s"] == pytest.approx(60.0, rel=1e-12)
    assert p.travel_time_s == pytest.approx(60.0, abs=1e-3 + 1e-9)
    assert p.iterations == prof.meta["iterations"] > 0
    d = FrontPoint.from_profile(solve_profile(720, lim, "time")).to_dict()
    assert math.isinf(d["peak_jerk_mps3"]) and math.isinf(d["jerk_sq_integral_m2ps5"])  # the ramp: unbounded
    assert jsonable(d)["peak_jerk_mps3"] is None  # null in JSON
    assert list(d)[:7] == ["label", "travel_time_s", "peak_accel_mps2", "peak_decel_mps2", "peak_jerk_mps3",
                           "jerk_sq_integral_m2ps5", "vdv_mps175"]
    assert d["peak_accel_mps2"] == pytest.approx(2.5) and d["peak_decel_mps2"] == pytest.approx(2.5)


def test_references_stand_against_the_front(jerk_front):
    refs = {r.label: r for r in references(720, 15.4)}
    exact = 720 / 15.4 + 1.5 * 15.4 / 1.72
    assert refs["smooth"].profile.meta["travel_time_exact_s"] == pytest.approx(exact, rel=1e-12)
    assert 0 <= refs["smooth"].travel_time_s - exact <= 1e-3 + 1e-9  # arrives at the first sample after its end
    assert refs["smooth"].jerk_sq_integral_m2ps5 == pytest.approx(CUBIC_JERK_SQ, rel=1e-3)
    assert refs["smooth"].peak_accel_mps2 == pytest.approx(1.72) and refs["smooth"].status == "analytic"
    text, by = standing(refs["smooth"], jerk_front)  # the jerk limit 2 m/s^3 is met by the cubic (0.51)
    assert by is not None and text.startswith(f"dominated by {by}: ") and "% less integral j^2" in text
    best = next(p for p in jerk_front.points if p.label == by)
    assert best.travel_time_s <= refs["smooth"].travel_time_s
    assert best.jerk_sq_integral_m2ps5 < refs["smooth"].jerk_sq_integral_m2ps5
    # the step is faster than any motion under the acceleration limits
    text, by = standing(refs["step"], jerk_front)
    assert by is None and text.startswith("faster than the minimum time")
    assert text.endswith("(exceeds the acceleration, deceleration and jerk limits)")


def test_minimum_time_matches_ruckig_on_random_limits(ruckig_trajectory):
    """Seeded property: 20 random trips from 0.1 m to 3 km under random limits (incl. asymmetric).

    A fixed seed over a wide range found two failure modes while this was written (an IPOPT
    restoration failure from a start on the limits, and a merged-phase local minimum 3.7e-4 above
    ruckig) with the former IPOPT free-mesh solve. The closed form of `profiles.mintime` agrees
    with ruckig to 2e-15 over 3000 such draws.
    """
    rng = np.random.default_rng(20170111)
    worst = 0.0
    for _ in range(20):
        distance = float(10 ** rng.uniform(-1, 3.5))
        lim = ProfileLimits(float(rng.uniform(3, 40)), float(rng.uniform(0.3, 5)), float(rng.uniform(0.3, 8)),
                            float(10 ** rng.uniform(-1, 1.3)))
        worst = max(worst, abs(minimum_time(distance, lim) / ruckig_trajectory(distance, lim).duration - 1))
    assert worst < 1e-9


def test_no_jerk_limit_just_above_minimum_time_is_solved():
    """0.01 % above the ramp's time the ramp mesh is infeasible (its corners need acceleration
    jumps); the fallback mesh of a jerk-limited time-optimal motion makes the problem feasible."""
    lim = ProfileLimits(15.4, 2.5, 2.5)
    T = 1.0001 * minimum_time(720, lim)
    prof = solve_profile(720, lim, "jerk", T, n_intervals=100)
    assert prof.meta["travel_time_exact_s"] == pytest.approx(T, rel=1e-12)
    assert _limit_violation(prof, lim, 720) < 1e-6
    assert prof.peak_jerk > 100  # nearly the ramp: the jerk that buys the last 5 ms is large, but finite


def test_same_input_same_output_whatever_was_solved_before():
    """The LP model keeps HiGHS's basis between solves (its warm start); a front starts cold, so
    a front or a single profile is the same, bit for bit, after other solves on the same mesh."""
    lim = ProfileLimits(15.4, 2.5, 2.5)
    first = optimise(720, lim, "peak-jerk", points=4, n_intervals=60)
    one = solve_profile(720, lim, "peak-jerk", 75.0, n_intervals=60)
    again = optimise(720, lim, "peak-jerk", points=4, n_intervals=60)
    for p, q in zip(first.points, again.points, strict=True):
        assert np.array_equal(p.profile.j, q.profile.j) and p.to_dict(timing=False) == q.to_dict(timing=False)
    assert np.array_equal(one.j, solve_profile(720, lim, "peak-jerk", 75.0, n_intervals=60).j)


def test_front_points_are_lazy_and_their_numbers_are_the_eager_ones():
    """Issue 13's cheap measures: a front point holds its motion and samples the 1 ms profile only
    when asked; its travel time and VDV are those of the sampled profile, bit for bit, and the
    minimum-time point of a jerk-limited front (relabelled) stays lazy too."""
    lim = ProfileLimits(15.4, 2.5, 2.5, 2.0)
    fr = optimise(720, lim, "jerk", points=3, n_intervals=60)
    assert [p.label for p in fr.points] == ["opt-01", "opt-02", "opt-03"]
    for p in fr.points:
        assert p.motion is not None and isinstance(p.__dict__["_profile"], JerkMotion)  # not sampled yet
    for p in fr.points:
        eager = FrontPoint.from_profile(p.profile)
        assert (p.travel_time_s, p.vdv_mps175) == (eager.travel_time_s, eager.vdv_mps175)
        assert p.meta == p.profile.meta and p.status in ("Solve_Succeeded", "analytic")
    T = fr.points[1].meta["travel_time_exact_s"]
    one = solve_profile(720, lim, "jerk", T, n_intervals=60)
    for k in "txvaj":
        assert np.array_equal(getattr(one, k), getattr(fr.points[1].profile, k))
