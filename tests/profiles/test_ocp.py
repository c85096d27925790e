"""Tests of profiles.ocp and profiles.limits: the problem declaration and its transcriptions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from profiles.errors import ProfileError
from profiles.limits import ProfileLimits
from profiles.kinematics import node_times
from profiles.ocp import MeshSolution, build_ocp, comfort_transcription, time_transcription
from profiles.optimal import _initial_guess  # internal on purpose: the cubic starting point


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


def test_uniform_mesh_overestimates_minimum_time_and_free_mesh_removes_the_error():
    """Why the minimum-time solve releases the mesh (profiles.ocp notes).

    Closed form for these limits (amax and vmax both reached): T = D/v + v/a + a/J = 54.16325 s.
    On a uniform mesh the jerk switching times fall between nodes: 40 intervals overshoot by
    > 0.1 %; with the interval lengths free the transcription recovers the closed form.
    """
    lim = ProfileLimits(15.4, 2.5, 2.5, 2.0)
    exact = 720 / 15.4 + 15.4 / 2.5 + 2.5 / 2.0
    ocp = build_ocp(720, lim, "time")
    tt = time_transcription(40)
    uniform = tt.solve(ocp, _initial_guess(ocp, 40), free_mesh=False)
    free = tt.solve(ocp, uniform, free_mesh=True)
    assert uniform.travel_time / exact - 1 > 1e-3
    assert free.travel_time == pytest.approx(exact, rel=1e-8)
    np.testing.assert_allclose(uniform.h, uniform.h[0], rtol=1e-9)
    assert free.h.min() >= -1e-12


def test_comfort_transcription_is_built_once_and_reused():
    assert comfort_transcription("jerk", 50) is comfort_transcription("jerk", 50)
    assert time_transcription(40) is time_transcription(40)


def test_speed_stays_within_bounds_between_nodes():
    """The Bernstein bound keeps v <= vmax inside intervals, not only at the nodes.

    A long trip on a coarse mesh (intervals of ~2 s) where the jerk-optimal motion cruises at
    vmax: sampled finely, the exact motion never exceeds the limit.
    """
    lim = ProfileLimits(10.0, 2.0, 2.0)
    ocp = build_ocp(1000, lim, "jerk")
    n, T = 60, 115.0
    h = np.full(n, T / n)
    tr = comfort_transcription("jerk", n)
    g = _initial_guess(ocp, n).stretched(T)
    sol = tr.solve(ocp, h, MeshSolution(h, g.x, g.v, g.a, g.u, "", 0, 0.0, 0.0))
    assert sol.success
    nodes = node_times(sol.h)
    tau = np.linspace(0, 1, 101)[:, None] * sol.h[None, :]
    v = sol.v[:-1] + sol.a[:-1] * tau + sol.u * tau**2 / 2
    assert v.max() <= lim.max_speed + 1e-7
    assert v.min() >= -1e-7
    assert sol.v.max() > lim.max_speed - 1e-3  # the bound is active: the test can fail
    assert nodes[-1] == pytest.approx(T)
