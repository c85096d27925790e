"""profiles.mintime: the closed-form rest-to-rest minimum time, against ruckig (Berscheid & Kroeger 2021).

Oracles we did not write: ruckig's time-optimal trajectory (duration and states), and the
textbook closed forms of the symmetric cases (cruise with both limits reached: T = D/v + v/a + a/J;
no jerk limit: the trapezoid D/v + v/(2a) + v/(2d) and the triangle 2 sqrt(D/a) for a = d).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from profiles import kinematics
from profiles.limits import ProfileLimits
from profiles.mintime import minimum_time, time_optimal


def test_closed_forms_of_the_symmetric_cases():
    assert minimum_time(720, ProfileLimits(15.4, 2.5, 2.5, 2.0)) == pytest.approx(720 / 15.4 + 15.4 / 2.5 + 2.5 / 2.0,
                                                                                  rel=1e-15)
    assert minimum_time(720, ProfileLimits(15.4, 2.5, 2.0)) == pytest.approx(720 / 15.4 + 15.4 / 5 + 15.4 / 4, rel=1e-15)
    assert minimum_time(10, ProfileLimits(15.4, 2.5, 2.5)) == pytest.approx(2 * math.sqrt(10 / 2.5), rel=1e-15)
    # neither vmax nor amax reached: four jerk phases of (D / (2 J))^(1/3) each
    assert minimum_time(0.1, ProfileLimits(15.4, 2.5, 2.5, 2.0)) == pytest.approx(4 * (0.1 / 4) ** (1 / 3), rel=1e-14)


@pytest.mark.parametrize("distance, lim", [
    (720.0, ProfileLimits(15.4, 2.5, 2.5, 2.0)),     # cruise, both accelerations reached
    (720.0, ProfileLimits(15.4, 2.5, 2.0, 1.0)),     # asymmetric
    (20.0, ProfileLimits(15.4, 2.5, 2.5, 2.0)),      # vmax not reached
    (2.0, ProfileLimits(15.4, 2.5, 2.5, 2.0)),       # nor amax
    (100.0, ProfileLimits(30.0, 1.0, 3.0, 0.5)),     # amax reached on the rise only
    (5.0, ProfileLimits(15.4, 1.0, 1.5, 5.0)),
    (300.0, ProfileLimits(20.0, 1.5, 1.5, 0.3)),
])
def test_equals_ruckig_in_time_and_states(distance, lim, ruckig_trajectory):
    opt = time_optimal(distance, lim)
    traj = ruckig_trajectory(distance, lim)
    assert opt.travel_time == pytest.approx(traj.duration, rel=1e-9)
    keep = opt.durations > 0
    h, j = opt.durations[keep], opt.jerks[keep]
    t = np.linspace(0, opt.travel_time, 301)
    x, v, a, _ = kinematics.sample(t, h, j)
    ref = np.array([[traj.at_time(float(tk))[i][0] for i in range(3)] for tk in t])
    scale = max(distance, 1.0)
    assert np.abs(x - ref[:, 0]).max() < 1e-8 * scale
    assert np.abs(v - ref[:, 1]).max() < 1e-8 * scale
    assert np.abs(a - ref[:, 2]).max() < 1e-7
    xe, ve, ae = kinematics.node_states(j, h)
    assert (xe[-1], ve[-1], ae[-1]) == pytest.approx((distance, 0.0, 0.0), abs=1e-9 * scale)
    assert v.max() <= lim.max_speed * (1 + 1e-12) and a.max() <= lim.max_accel * (1 + 1e-12)
    assert -a.min() <= lim.max_decel * (1 + 1e-12)


def test_random_limits_equal_ruckig_with_and_without_jerk_limit(ruckig_trajectory):
    """Seeded property over 200 random trips (0.1 m to 3 km, asymmetric limits); no jerk limit is
    ruckig's with a jerk limit so large (1e12 m/s^3) that its phases are 1e-12 s."""
    rng = np.random.default_rng(2017)
    worst, worst_free = 0.0, 0.0
    for _ in range(200):
        distance = float(10 ** rng.uniform(-1, 3.5))
        lim = ProfileLimits(float(rng.uniform(3, 40)), float(rng.uniform(0.3, 5)), float(rng.uniform(0.3, 8)),
                            float(10 ** rng.uniform(-1, 1.3)))
        worst = max(worst, abs(minimum_time(distance, lim) / ruckig_trajectory(distance, lim).duration - 1))
        free = ProfileLimits(lim.max_speed, lim.max_accel, lim.max_decel)
        worst_free = max(worst_free, abs(minimum_time(distance, free) / ruckig_trajectory(distance, free, 1e12).duration - 1))
    assert worst < 1e-12
    assert worst_free < 1e-9


def test_phase_boundaries_drop_empty_phases():
    opt = time_optimal(20.0, ProfileLimits(15.4, 2.5, 2.5, 2.0))  # no cruise, no constant-acceleration phase
    b = opt.breakpoints()
    assert b[0] == 0.0 and b[-1] == opt.travel_time and np.all(np.diff(b) > 0)
    assert b.size - 1 == int(np.sum(opt.durations > 1e-9 * opt.travel_time)) < 7
    assert time_optimal(720.0, ProfileLimits(15.4, 2.5, 2.5)).jerks is None  # no jerk limit: the ramp
