"""A seeded property test: 300 random but valid scenarios give finite summaries, or say why not.

Vehicles 1-20, gains kP 0.01-10 1/s^2 and kD 0-10 1/s, headway 0-2 s, lag 0.05-2 s, delay a
whole number of steps up to 0.5 s, dt 1-10 ms, mixed convoys, actuator limits, brake holds,
cruise leads, and lead profiles of every analytic kind and size, plus drive-cycle windows that
start in motion. Every summary value is None, a flag, a count or a finite number; a vehicle that
left the physical bound says so (diverged, with the time); reruns are bit for bit the same.
"""

import math

import numpy as np
import pytest

import profiles
from evaluation.compare import evaluate
from platoon import FEEDFORWARDS, Controller, Platoon, Vehicle, simulate

N_CASES = 300
#: The measures that are infinite where the math says so: the initial bump of an acceleration
#: that steps at the request, and the response time of a vehicle that never reaches 0.5 m/s^2
#: (a gentle lead, or a window in motion: evaluation.driveability).
UNBOUNDED_BY_CONSTRUCTION = ("initial_bump_mps3", "response_time_s")
_US06 = profiles.cycles.load("us06", dt=1e-3)


def _case(rng: np.random.Generator):
    dt = float(rng.choice([1e-3, 2e-3, 5e-3, 1e-2]))
    n = int(rng.integers(1, 21))

    def vehicle() -> Vehicle:
        limits = rng.random() < 0.2
        return Vehicle(length=float(rng.uniform(0, 20)), standstill_gap=float(rng.uniform(1, 20)),
                       lag=float(rng.uniform(0.05, 2.0)), delay=int(rng.integers(0, int(0.5 / dt) + 1)) * dt,
                       max_accel=float(rng.uniform(1, 5)) if limits else None,
                       max_decel=float(rng.uniform(1, 8)) if limits else None,
                       standstill="hold" if rng.random() < 0.2 else "linear")

    def controller() -> Controller:
        ff = str(rng.choice(FEEDFORWARDS))
        h = float(rng.uniform(0.05 if ff == "ideal" else 0.0, 2.0))
        return Controller(kp=float(rng.uniform(0.01, 10)), kd=float(rng.uniform(0, 10)), headway=h, feedforward=ff)

    if rng.random() < 0.7:
        plat = Platoon.uniform(n, vehicle(), controller(), lead="cruise" if rng.random() < 0.1 else "virtual")
    else:
        plat = Platoon(tuple(vehicle() for _ in range(n)), tuple(controller() for _ in range(n)))
    kind = rng.choice(["step", "ramp", "smooth", "window"])
    if kind == "window":
        t0 = float(rng.uniform(0, 500))
        prof = _US06.window(t0, t0 + float(rng.uniform(5, 90)))
    else:
        distance, vmax = float(rng.uniform(10, 1500)), float(rng.uniform(2, 35))
        make = {"step": profiles.step, "ramp": profiles.ramp, "smooth": profiles.cubic}[kind]
        prof = make(distance, vmax, dt=dt) if kind == "step" else make(distance, vmax, dt=dt)
    return prof, plat, dt


def _check_finite(summaries) -> None:
    for s in summaries:
        for key, value in s.items():
            assert value is None or isinstance(value, (bool, int)) or math.isfinite(value), (s["vehicle"], key, value)
        assert (s["diverged_at_s"] is not None) == s["diverged"]
        if s["diverged"]:
            assert s["arrival_time_s"] is None


@pytest.mark.parametrize("block", range(10))
def test_random_valid_scenarios_give_finite_summaries_or_say_why(block):
    rng = np.random.default_rng(2026_12_16 + block)
    for k in range(N_CASES // 10):
        prof, plat, dt = _case(rng)
        res = simulate(prof, plat, dt=dt, store=False)
        _check_finite(res.summaries)
        if k % 10 == 0:  # reruns are the same bit for bit, stored or not
            again = simulate(prof, plat, dt=dt, store=True)
            assert again.summary() == res.summary()
            if not again.diverged.any():  # (at dt > 1 ms the comfort filters' measures are None)
                for row in evaluate(again):
                    for key, value in row.items():
                        if key in UNBOUNDED_BY_CONSTRUCTION and value == math.inf:
                            continue
                        assert value is None or isinstance(value, (bool, int, str)) or math.isfinite(value), key
