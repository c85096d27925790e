"""`platoon.model`: Table 1 defaults, the gain sets, validation messages, the string transfer
function Gamma(s) of eqs. (1)-(3) and what it predicts for a simulated convoy."""

from __future__ import annotations

import numpy as np
import pytest

import profiles
import platoon
from platoon import Controller, Platoon, PlatoonError, Vehicle, simulate


def test_table1_defaults_and_gain_sets():
    v = Vehicle()
    assert (v.length, v.standstill_gap, v.lag, v.delay) == (10.0, 10.0, 0.5, 0.1)
    assert (v.max_accel, v.max_decel) == (None, None)
    o, n = Controller.original(0.3), Controller.new()
    assert (o.kp, o.kd, o.headway) == (4.0, 2.0, 0.3)
    assert (n.kp, n.kd, n.headway) == (0.1609, 0.6575, 0.6)
    assert platoon.ORIGINAL_GAINS == {"kp": 4.0, "kd": 2.0} and platoon.NEW_GAINS == {"kp": 0.1609, "kd": 0.6575}
    p = Platoon.uniform()
    assert p.n == 5 and p.lead == "virtual" and p.controllers[0] == Controller.new(0.6)


def test_validation_names_value_field_and_limit():
    with pytest.raises(PlatoonError) as exc:
        Vehicle(lag=-0.5, delay=-1.0, standstill_gap=0.0, max_accel=0.0)
    lines = str(exc.value).splitlines()
    assert lines == ["standstill_gap: must be > 0 and <= 1000 m, got 0", "lag: must be > 0 and <= 100 s, got -0.5",
                     "delay: must be >= 0 and <= 10 s, got -1", "max_accel: must be > 0 and <= 1000 m/s^2, got 0"]
    with pytest.raises(PlatoonError, match=r"kp: must be > 0 and <= 10000 1/s\^2, got -1"):
        Controller(-1.0, 1.0, 0.6)
    with pytest.raises(PlatoonError, match="feedforward: must be one of none, filtered, ideal, got 'perfect'"):
        Controller(1.0, 1.0, 0.6, "perfect")
    with pytest.raises(PlatoonError, match="headway: must be > 0 s with feedforward ideal"):
        Controller(1.0, 1.0, 0.0, "ideal")
    with pytest.raises(PlatoonError, match="kd: must be a number >= 0 and <= 10000 1/s, got 'x'"):
        Controller(1.0, "x", 0.6)
    with pytest.raises(PlatoonError, match="vehicles: must hold at least 1 vehicle, got 0"):
        Platoon((), ())
    with pytest.raises(PlatoonError, match=r"controllers: must hold one controller per vehicle \(2\), got 1"):
        Platoon((Vehicle(), Vehicle()), (Controller.new(),))
    with pytest.raises(PlatoonError, match="vehicles: must be an integer >= 1, got 0"):
        Platoon.uniform(0)
    with pytest.raises(PlatoonError, match="lead: must be one of virtual, cruise"):
        Platoon.uniform(2, lead="boss")


def test_ideal_feedforward_without_delay_gives_gamma_one_over_h():
    """F = (tau s + 1)/(h s + 1) inverts H G s^2 without its delay: then Gamma = 1 / (1 + h s)."""
    s = 1j * np.logspace(-2, 2, 50)
    veh = Vehicle(delay=0.0)
    ctl = Controller(4.0, 2.0, 0.6, "ideal")
    np.testing.assert_allclose(platoon.string_transfer(s, veh, ctl), 1 / (1 + 0.6 * s), rtol=1e-12)
    assert np.all(np.abs(platoon.string_transfer(s, Vehicle(), ctl)) > 0)


def test_string_transfer_predicts_simulated_amplification():
    """Peak |Gamma| > 1 at h 0.3 (original gains, filtered): the simulated peaks grow; at h 0.6
    with the ideal feedforward sup |Gamma| <= 1 and they do not."""
    w = np.logspace(-2, 1.5, 2000)
    unstable = Controller.original(0.3, "filtered")
    stable = Controller.original(0.6, "ideal")
    assert np.abs(platoon.string_transfer(1j * w, Vehicle(), unstable)).max() > 1.2
    assert np.abs(platoon.string_transfer(1j * w, Vehicle(), stable)).max() <= 1.0 + 1e-9
    cubic = profiles.cubic(distance=300.0, vmax=15.0)
    grow = simulate(cubic, Platoon.uniform(6, controller=unstable), store=False)
    calm = simulate(cubic, Platoon.uniform(6, controller=stable), store=False)
    pg = [s["peak_abs_accel_mps2"] for s in grow.summary()]
    pc = [s["peak_abs_accel_mps2"] for s in calm.summary()]
    assert np.all(np.diff(pg) > 0) and np.all(np.diff(pc) <= 1e-9)
