"""`profiles.rest`: the one at-rest definition and the arrival time it gives."""

import numpy as np
import pytest

import profiles
from profiles import rest

CHUNK = 1 << 14


@pytest.mark.parametrize("last", [-1, 0, 5, CHUNK - 1, CHUNK, 3 * CHUNK + 7, 99_999])
def test_last_moving_sample_at_chunk_boundaries(last):
    """The backward search finds the last non-rest sample wherever it falls against its chunks."""
    n = 100_000
    v, a = np.zeros(n), np.zeros(n)
    if last >= 0:
        v[last] = 2 * rest.REST_SPEED
    assert rest.last_moving(v, a, 1e-3) == last


def test_each_condition_alone_means_moving():
    n, dt = 1000, 1e-3
    for field, value in (("v", 1.01 * rest.REST_SPEED), ("a", 1.01 * rest.REST_ACCEL)):
        v, a = np.zeros(n), np.zeros(n)
        {"v": v, "a": a}[field][700] = value
        assert rest.last_moving(v, a, dt) == 700
    a = np.zeros(n)
    a[701:] = 1.01 * rest.REST_JERK * dt  # a below REST_ACCEL, but it changes at a jerk above REST_JERK
    assert rest.last_moving(np.zeros(n), a, dt) == 700
    assert rest.last_moving(np.zeros(n), np.zeros(n), dt, a_next=0.5) == n - 1


def test_planned_stops_arrive_at_their_exact_stop():
    """Step, ramp, cubic and a jerk-limited optimum brake to the end: each arrives at its stop
    to one sample (the jerk condition), although the cubic's speed is below 1 cm/s for 0.2 s."""
    for make in (profiles.step, profiles.ramp, profiles.cubic):
        prof = make()
        exact = prof.meta["travel_time_exact_s"]
        assert exact <= prof.travel_time <= exact + 1e-3 + 1e-9, prof.name
    cubic = profiles.cubic()
    slow = cubic.t[(cubic.v < rest.REST_SPEED) & (cubic.t > 30)]
    assert cubic.travel_time - slow[0] > 0.19  # speed alone would have ended the trip 0.2 s early


def test_an_asymptotic_creep_is_cut_off():
    """A follower creeping to rest as e^(-t/3 s) arrives where speed and acceleration settle."""
    dt = 1e-2
    t = np.arange(0, 60, dt)
    v = 0.5 * np.exp(-t / 3.0)
    a = -v / 3.0
    arrival = rest.arrival_time(t, v, a)
    assert arrival == pytest.approx(3.0 * np.log(0.5 / rest.REST_SPEED), abs=dt + 1e-9)


def test_arrival_none_when_moving_at_the_end_and_zero_when_never_moving():
    t = np.arange(100) * 0.1
    assert rest.arrival_time(t, np.ones(100), np.zeros(100)) is None
    assert rest.arrival_time(t, np.zeros(100), np.zeros(100)) == 0.0


def test_compiled_backward_scan_is_the_numpy_chunks_and_its_python_source(monkeypatch):
    """`last_moving`'s compiled scan (stopping at the first moving sample from the end) against
    the chunked NumPy scan and against its own Python source, with and without a_next, on traces
    that settle at random places, and at the thresholds themselves."""
    rng = np.random.default_rng(4)
    dt = 1e-3
    cases = []
    for _ in range(60):
        n = int(rng.integers(1, 3 * CHUNK))
        k = int(rng.integers(-1, n))
        v, a = np.zeros(n), np.zeros(n)
        if k >= 0:
            which = rng.integers(3)
            (v, a, a)[which][k] = (0.02, 0.02, 0.0)[which] * rng.choice([-1, 1])
            if which == 2:  # jerk only: a step of 2e-5 m/s^2 in one sample
                a[k + 1:] = 2e-5
        v += rng.uniform(-rest.REST_SPEED, rest.REST_SPEED, n) * (rng.random() < 0.5)  # on the rest side
        cases.append((v, a, None if rng.random() < 0.3 else float(rng.choice([0.0, 0.5, a[-1]]))))
    cases.append((np.full(5, rest.REST_SPEED), np.full(5, rest.REST_ACCEL), rest.REST_ACCEL))  # exactly at rest
    for v, a, a_next in cases:
        want = rest._last_moving_numpy(v, a, dt, a_next)
        assert rest.last_moving(v, a, dt, a_next) == want
        if a.size < 2000:
            assert rest.last_moving_steps(v, a, rest.REST_JERK * dt, 0.0 if a_next is None else a_next,
                                          a_next is not None, rest.REST_SPEED, rest.REST_ACCEL) == want
    monkeypatch.setattr(rest, "_rest_kernel", lambda: None)
    assert [rest.last_moving(v, a, dt, a_next) for v, a, a_next in cases] == \
        [rest._last_moving_numpy(v, a, dt, a_next) for v, a, a_next in cases]
