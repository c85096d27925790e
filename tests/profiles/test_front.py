"""`profiles.front.FrontPoint.from_motion`: a lazy profile, and measures equal to the eager ones bit for bit.

Issue 13 ("cheap measures after each solve"): a front point holds its piecewise-constant-jerk
motion and samples the 1 ms profile only when asked; its travel time and VDV come from the grid's
acceleration alone. Every number must be the one the eager path (sample the profile, then
`FrontPoint.from_profile`) gives, to the bit, so these tests compare them exactly.
"""

from __future__ import annotations

import numpy as np
import pytest

from profiles import front, kinematics
from profiles.front import FrontPoint, JerkMotion


def _motion(h, j, dt=1e-3, meta=None) -> JerkMotion:
    h, j = np.asarray(h, dtype=float), np.asarray(j, dtype=float)
    x, v, a = kinematics.node_states(j, h)
    return JerkMotion(h, j, x, v, a, dt, "m", meta or {"status": "Solve_Succeeded", "iterations": 3})


def _rest_to_rest(scale: float = 1.0, rest_after: float = 0.0) -> JerkMotion:
    """A seven-phase rest-to-rest motion (jerks +J, 0, -J, 0, -J, 0, +J), then `rest_after` s at rest."""
    J = 0.8 * scale
    h = [1.5, 2.0, 1.5, 10.0, 1.5, 2.0, 1.5]
    j = [J, 0.0, -J, 0.0, -J, 0.0, J]
    if rest_after:
        h, j = h + [rest_after], j + [0.0]
    return _motion(h, j)


def _eager(m: JerkMotion) -> FrontPoint:
    return FrontPoint.from_profile(m.profile(), "x")


@pytest.mark.parametrize("rest_after", [0.0, 0.3, 2.0])  # 2 s of rest: more than `_TAIL` samples at rest
def test_measures_equal_the_eager_ones_bit_for_bit(rest_after):
    m = _rest_to_rest(rest_after=rest_after)
    lazy, eager = FrontPoint.from_motion(m, "x"), _eager(m)
    assert lazy.travel_time_s == eager.travel_time_s
    assert lazy.vdv_mps175 == eager.vdv_mps175
    assert np.isfinite(lazy.vdv_mps175) and lazy.travel_time_s == pytest.approx(20.0, abs=1.5e-3)  # arrives at its stop, not after the rest
    # exact polynomial measures: within one sample's change of the sampled ones
    assert lazy.peak_accel_mps2 == pytest.approx(eager.peak_accel_mps2, abs=1e-3)
    assert lazy.jerk_sq_integral_m2ps5 == pytest.approx(eager.jerk_sq_integral_m2ps5, rel=1e-3)
    assert (lazy.status, lazy.iterations) == (eager.status, eager.iterations)


def test_a_motion_cut_off_in_motion_arrives_at_its_last_node_in_both_paths():
    """Sampling puts the motion at rest from its last node on (`profiles.kinematics.sample`), so a
    motion cut off at 1.5 m/s arrives there, on the grid, in both paths alike."""
    m = _motion([1.0, 1.0], [1.0, 0.0])
    assert FrontPoint.from_motion(m).travel_time_s == _eager(m).travel_time_s == 2.0


def test_arrival_from_the_tail_agrees_with_the_whole_grid(monkeypatch):
    """The tail search and its fallback give `profiles.rest.arrival_time`'s answer, with any tail length."""
    m = _rest_to_rest(rest_after=0.5)
    want = _eager(m).travel_time_s
    for tail in (1, 2, 50, 499, 501, 10**6):
        monkeypatch.setattr(front, "_TAIL", tail)
        assert FrontPoint.from_motion(m).travel_time_s == want, tail


def test_profile_is_sampled_on_first_access_only_and_equals_the_eager_one():
    m = _rest_to_rest()
    p = FrontPoint.from_motion(m, "x")
    assert isinstance(p.__dict__["_profile"], JerkMotion)  # not sampled by the measures
    assert p.motion is m and p.meta is m.meta
    q = p.relabelled("y")
    assert q.label == "y" and p.label == "x" and isinstance(q.__dict__["_profile"], JerkMotion)
    prof = p.profile
    assert p.profile is prof  # built once
    t, x, v, a, j = kinematics.sample_uniform(m.h, m.u, m.dt, m.x, m.v, m.a)
    for got, want in zip((prof.t, prof.x, prof.v, prof.a, prof.j), (t, x, v, a, j)):
        assert np.array_equal(got, want)
    assert prof.smoothness == 2 and prof.name == "m" and prof.meta == m.meta
    assert q.profile is not prof and np.array_equal(q.profile.x, prof.x)  # q keeps its own recipe


def test_profile_field_refuses_other_types():
    with pytest.raises(TypeError, match="VelocityProfile or JerkMotion"):
        FrontPoint(profile=np.zeros(3), travel_time_s=1.0, peak_accel_mps2=0.0, peak_decel_mps2=0.0,
                   peak_jerk_mps3=0.0, jerk_sq_integral_m2ps5=0.0, vdv_mps175=0.0, status="", iterations=0,
                   solve_time_s=0.0)


def test_points_measured_through_shared_buffers_equal_the_separate_ones():
    """`FrontPoint.from_motions` (one pair of buffers for a front, longest motion first or last)
    gives every point the numbers `from_motion` gives it alone, to the bit."""
    ms = [_rest_to_rest(scale=s, rest_after=r) for s, r in ((1.0, 0.0), (0.5, 2.0), (2.0, 0.3))]
    for order in (ms, ms[::-1]):
        shared = FrontPoint.from_motions(order, ["a", "b", "c"])
        for p, m in zip(shared, order):
            alone = FrontPoint.from_motion(m)
            assert (p.travel_time_s, p.vdv_mps175) == (alone.travel_time_s, alone.vdv_mps175) == \
                (_eager(m).travel_time_s, _eager(m).vdv_mps175)
    assert [p.label for p in shared] == ["a", "b", "c"]
