"""The oracle the optimiser's tests share: ruckig's time-optimal rest-to-rest trajectory
(Berscheid & Kroeger 2021), an implementation we did not write."""

from __future__ import annotations

import pytest


def _ruckig_trajectory(distance: float, lim, jerk: float | None = None):
    """ruckig's trajectory from rest at 0 to rest at `distance` [m] under `lim`; the jerk limit is
    `jerk` if given, else the limits' own, else 1e7 m/s^3 (ruckig needs one; its phases are then
    well under a microsecond)."""
    from ruckig import InputParameter, Result, Ruckig, Trajectory

    inp = InputParameter(1)
    inp.current_position, inp.current_velocity, inp.current_acceleration = [0.0], [0.0], [0.0]
    inp.target_position, inp.target_velocity, inp.target_acceleration = [distance], [0.0], [0.0]
    inp.max_velocity = [lim.max_speed]
    inp.max_acceleration = [lim.max_accel]
    inp.min_acceleration = [-lim.max_decel]
    inp.max_jerk = [jerk if jerk is not None else lim.max_jerk if lim.max_jerk is not None else 1e7]
    traj = Trajectory(1)
    assert Ruckig(1).calculate(inp, traj) in (Result.Working, Result.Finished)
    return traj


@pytest.fixture
def ruckig_trajectory():
    return _ruckig_trajectory
