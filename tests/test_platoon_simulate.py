"""The fast paths of `platoon.simulate` (the compiled recursion, the chunked block recursion,
streamed summaries) against independent references: the whole-convoy state space of
``test_platoon_crosscheck`` simulated by `scipy.signal.dlsim`, plain per-step loops written from
eq. (1)-(3), and direct NumPy measures. Tests that simulate run on both backends."""

from __future__ import annotations

import importlib

import numpy as np
import pytest
from scipy.signal import cont2discrete

import profiles
from platoon import Controller, Platoon, Vehicle, simulate
from test_platoon_crosscheck import oracle_accel

sim = importlib.import_module("platoon.simulate")

RAMP = profiles.ramp(distance=200.0, vmax=12.0, accel=2.0)


@pytest.fixture(params=["compiled", "numpy"])
def backend(request):
    """Both of `simulate`'s backends: the compiled recursion and the NumPy block scheme."""
    return request.param


def test_many_chunks_heterogeneous_convoy_matches_state_space_oracle(backend):
    """40 s at 10 ms: every vehicle's horizon is split into several chunks of several blocks."""
    vehicles = (Vehicle(lag=0.5, delay=0.1), Vehicle(lag=0.3, delay=0.05, length=5.0), Vehicle(lag=0.8, delay=0.2))
    ctls = (Controller.new(0.6), Controller(1.0, 1.2, 0.8, "ideal"), Controller.original(0.5, "none"))
    plat = Platoon(vehicles, ctls)
    dt, duration = 0.01, 40.0
    for veh in vehicles:  # the chunked scheme is really exercised: > 1 chunk of > 1 block
        nb = -(-int(round(duration / dt + 1)) // sim.delay_samples(veh.delay, dt))
        assert sim._chunk_len(nb) > 1 and nb > sim._chunk_len(nb)
    ours = simulate(RAMP, plat, dt=dt, duration=duration, backend=backend).a
    ref = oracle_accel(RAMP, plat, dt, duration)
    assert np.abs(ours - ref).max() < 1e-9


def test_chunked_command_does_not_depend_on_the_guess():
    """The chunk-start guess only sizes intermediate numbers: a zero guess gives the same commands."""
    dt = 1e-3
    lead = sim.lead_on_grid(RAMP, dt, 40.0)
    ctl, veh = Controller.new(0.6), Vehicle()
    zoh = sim._Zoh.of(veh.lag, dt)
    f = sim._feedforward(lead.a, veh.lag, ctl.headway, ctl.feedforward, dt)
    xi = lead.x - lead.x[0]
    r = ctl.kp * xi + ctl.kd * lead.v + f
    fb = (ctl.kp, ctl.kp * ctl.headway + ctl.kd, ctl.kd * ctl.headway)
    good = sim._Guess(xi, lead.v, lead.a, ctl.headway)
    zero = sim._Guess(np.zeros_like(xi), np.zeros_like(xi), np.zeros_like(xi), 0.0)
    u1 = sim._command(r, zoh, fb, 100, None, good)
    u0 = sim._command(r, zoh, fb, 100, None, zero)
    useq = sim._command(r, zoh, fb, 100, None)  # the sequential block path (one block after another)
    assert np.abs(u1 - u0).max() < 1e-9
    assert np.abs(u1 - useq).max() < 1e-10


def _clipped_loop(lead, vehicles, ctl, dt):
    """Per-step loop of eqs. (1)-(3) with the filtered feedforward, clipping u where a vehicle has limits."""
    n = lead.t.size
    prev = np.column_stack((lead.x - lead.x[0], lead.v, lead.a))
    out = []
    q = np.exp(-dt / ctl.headway)
    for veh in vehicles:
        tau, m = veh.lag, int(round(veh.delay / dt))
        Ad, Bd, *_ = cont2discrete((np.array([[0.0, 1, 0], [0, 0, 1], [0, 0, -1 / tau]]),
                                    np.array([[0.0], [0], [1 / tau]]), np.eye(3), np.zeros((3, 1))), dt, method="zoh")
        lo = -veh.max_decel if veh.max_decel is not None else -np.inf
        hi = veh.max_accel if veh.max_accel is not None else np.inf
        s, w = np.zeros(3), 0.0
        hist = np.zeros(n + m)
        states = np.empty((n, 3))
        for k in range(n):
            states[k] = s
            e = prev[k, 0] - s[0] - ctl.headway * s[1]
            de = prev[k, 1] - s[1] - ctl.headway * s[2]
            hist[k + m] = min(max(ctl.kp * e + ctl.kd * de + w, lo), hi)
            w = q * w + (1 - q) * prev[k, 2]
            s = Ad @ s + Bd[:, 0] * hist[k]
        out.append(states[:, 2])
        prev = states
    return np.array(out)


def test_saturated_vehicle_followed_by_chunked_vehicles_matches_clipped_loop(backend):
    """Vehicle 2 clips (sequential block path); vehicles 1 and 3 take the chunked path."""
    vehicles = (Vehicle(), Vehicle(max_accel=1.2, max_decel=1.5), Vehicle())
    ctl = Controller.original(0.6, "filtered")
    plat = Platoon(vehicles, (ctl,) * 3)
    dt, duration = 0.01, 40.0
    res = simulate(RAMP, plat, dt=dt, duration=duration, backend=backend)
    assert res.u[1].max() == pytest.approx(1.2) and res.u[1].min() == pytest.approx(-1.5)  # limits active
    ref = _clipped_loop(res.lead, vehicles, ctl, dt)
    assert np.abs(res.a - ref).max() < 1e-9


def test_unstored_summaries_equal_stored_and_direct_measures(backend):
    plat = Platoon.uniform(4, controller=Controller.new(0.6))
    full = simulate(RAMP, plat, dt=1e-3, backend=backend)
    lean = simulate(RAMP, plat, dt=1e-3, store=False, backend=backend)
    assert full.summary() == lean.summary()
    assert np.array_equal(full.min_gap, lean.min_gap)
    for i, s in enumerate(full.summary()):
        a, v, gap = full.a[i], full.v[i], full.gap[i]
        assert s["min_gap_m"] == pytest.approx(gap.min(), abs=1e-9)
        assert s["peak_accel_mps2"] == a.max() and s["peak_decel_mps2"] == -a.min()
        assert s["peak_speed_mps"] == v.max()
        moving = np.flatnonzero(np.abs(v) > sim.REST_SPEED)
        assert moving[-1] < v.size - 1  # at rest at the end, so the arrival time is set
        assert s["arrival_time_s"] == pytest.approx(full.t[moving[-1] + 1])


@pytest.mark.parametrize("last", [-1, 0, 5, sim._REST_SEARCH - 1, sim._REST_SEARCH, 3 * sim._REST_SEARCH + 7, 99_999])
def test_last_moving_sample_search(last):
    v = np.zeros(100_000)
    if last >= 0:
        v[: last + 1] = 1.0
        v[last // 2] = -1.0
    assert sim._last_moving(v) == last
    v[-1] = -0.5  # moving backwards at the end
    assert sim._last_moving(v) == v.size - 1


def test_lead_on_grid_shares_an_aligned_profile_and_extends_a_short_one():
    p = profiles.ramp(distance=100.0, vmax=10.0, accel=2.0)
    assert sim.lead_on_grid(p, 1e-3, p.duration) is p
    longer = sim.lead_on_grid(p, 1e-3, p.duration + 2.0)
    assert longer.n_samples == p.n_samples + 2000
    assert np.array_equal(longer.t, np.arange(longer.n_samples) * 1e-3)
    assert np.all(longer.v[p.n_samples:] == p.v[-1])


def test_long_convoy_with_underflowing_wave_front_matches_oracle(backend):
    """60 vehicles: the wave's front reaches the last ones below 1e-300 m/s^2 (subnormal range,
    set to zero by the simulator for speed); the trajectories still match the state space."""
    plat = Platoon.uniform(60, controller=Controller.original(0.6))
    dt, duration = 0.01, 25.0
    res = simulate(RAMP, plat, dt=dt, duration=duration, backend=backend)
    first = res.a[-1][np.flatnonzero(res.a[-1])[0]]
    assert abs(first) < 1e-150  # the front is tiny far down the convoy
    ref = oracle_accel(RAMP, plat, dt, duration)
    assert np.abs(res.a - ref).max() < 1e-9


@pytest.mark.parametrize("first", [0, 3, sim._REST_SEARCH - 1, sim._REST_SEARCH, 2 * sim._REST_SEARCH + 5, 50_000])
def test_first_sample_above_level(first):
    r = np.zeros(50_000)
    r[: min(first, r.size)] = 1e-250  # below the level: not counted
    if first < r.size:
        r[first] = -2e-200
        r[first + 1:] = 1.0
    assert sim._first_above(r, sim._TINY) == first


def test_lead_on_grid_cache_is_per_profile_object():
    p = profiles.ramp(distance=100.0, vmax=10.0, accel=2.0)
    q = profiles.ramp(distance=120.0, vmax=10.0, accel=2.0)
    lp = sim.lead_on_grid(p, 1e-3, 30.0)
    assert sim.lead_on_grid(p, 1e-3, 30.0) is lp  # repeated simulations of one profile share it
    lq = sim.lead_on_grid(q, 1e-3, 30.0)
    assert lq.x[-1] == pytest.approx(q.x[-1]) and lp.x[-1] == pytest.approx(p.x[-1])
    assert sim.lead_on_grid(p, 1e-3, 31.0).n_samples == 31001


@pytest.mark.parametrize("n", [2999, 3000, 3001, 5120])
def test_block_motion_at_horizon_edges_matches_oracle_and_next_sample(n, backend):
    """Motion rebuilt block by block: horizons that end inside, at the end of, or just past a
    block (m = 10 samples) and exactly at a whole number of chunks (5120 = 32 chunks x 16 blocks x
    10 samples). ``a_next`` is the acceleration one step past the horizon: it equals the last
    sample of a run one step longer."""
    plat = Platoon.uniform(3, controller=Controller.new(0.6))
    dt = 0.01
    m = sim.delay_samples(plat.vehicles[0].delay, dt)
    nb = -(-n // m)
    if n == 5120:
        assert nb == 512 and sim._chunk_len(nb) == 16  # 32 whole chunks: no padding block
    duration = (n - 1) * dt
    res = simulate(RAMP, plat, dt=dt, duration=duration, backend=backend)
    assert res.t.size == n
    ref = oracle_accel(RAMP, plat, dt, duration + dt)
    assert np.abs(res.a - ref[:, :n]).max() < 1e-9
    assert np.abs(res.a_next - ref[:, n]).max() < 1e-9
    longer = simulate(RAMP, plat, dt=dt, duration=duration + dt, backend=backend)
    assert np.abs(res.a_next - longer.a[:, n]).max() < 1e-12
    assert np.abs(res.x - longer.x[:, :n]).max() < 1e-9


def test_mixed_controllers_at_1ms_match_oracle(backend):
    """Every feedforward kind and both gain sets in one convoy, each follower on the chunked path
    with motion rebuilt block by block (`_motion_blocks`), against the state space at 1 ms."""
    ctls = (Controller.new(0.6, "ideal"), Controller.original(0.6, "none"), Controller(0.5, 1.0, 0.3, "filtered"),
            Controller(1.0, 1.2, 0.8, "ideal"), Controller.new(1.2, "filtered"))
    plat = Platoon((Vehicle(),) * len(ctls), ctls)
    dt, duration = 1e-3, 40.0
    ours = simulate(RAMP, plat, dt=dt, duration=duration, backend=backend).a
    ref = oracle_accel(RAMP, plat, dt, duration)
    assert np.abs(ours - ref).max() < 1e-9



def _fields(res):
    return [res.x, res.v, res.a, res.u, res.a_next, res.min_gap] + [list(s.items()) for s in res.summaries]


def _same(a, b) -> bool:
    return all(np.array_equal(p, q) if isinstance(p, np.ndarray) else p == q for p, q in zip(a, b))


def test_finishing_on_the_worker_thread_is_bit_identical_to_inline(monkeypatch, backend):
    """Each vehicle's samples in time order, gap and summary are finished on a worker thread
    while the next vehicle runs (`_finisher`); the numbers must not depend on it. Mixed paths:
    a clipped vehicle (time order, finished at once) between chunked ones."""
    vehicles = (Vehicle(), Vehicle(max_accel=1.5), Vehicle(), Vehicle(delay=0.2), Vehicle())
    plat = Platoon(vehicles, (Controller.new(0.6),) * 5)
    for store in (True, False):
        threaded = simulate(RAMP, plat, dt=0.01, store=store, backend=backend)
        again = simulate(RAMP, plat, dt=0.01, store=store, backend=backend)
        with monkeypatch.context() as mp:
            mp.setattr(sim, "_POOL", sim._Inline())
            inline = simulate(RAMP, plat, dt=0.01, store=store, backend=backend)
        assert _same(_fields(threaded), _fields(inline)) and _same(_fields(threaded), _fields(again))


def _child_simulates(conn, backend) -> None:
    res = simulate(RAMP, Platoon.uniform(3), dt=0.01, backend=backend)
    conn.send(float(res.a.max()))
    conn.close()


def test_simulate_works_in_a_forked_child_after_the_worker_started(backend):
    """A forked child has no copy of the parent's worker thread: `_finisher` must start its own
    (else the child would wait forever for a result)."""
    import multiprocessing as mp

    if "fork" not in mp.get_all_start_methods():
        pytest.skip("no fork on this platform")
    expected = float(simulate(RAMP, Platoon.uniform(3), dt=0.01, backend=backend).a.max())  # the parent's worker exists now
    parent, child = mp.Pipe()
    proc = mp.get_context("fork").Process(target=_child_simulates, args=(child, backend))
    proc.start()
    got = parent.recv() if parent.poll(60) else None
    proc.join(10)
    if proc.is_alive():
        proc.kill()
    assert got == expected


def test_threads_environment_variable(monkeypatch, backend):
    """PLATOON_THREADS=1 runs on one thread with the same numbers; another value is an error naming it."""
    plat = Platoon.uniform(3)
    default = simulate(RAMP, plat, dt=0.01, backend=backend)
    monkeypatch.setenv(sim.THREADS_ENV, "1")
    assert isinstance(sim._finisher(), sim._Inline)
    assert _same(_fields(simulate(RAMP, plat, dt=0.01, backend=backend)), _fields(default))
    monkeypatch.setenv(sim.THREADS_ENV, "four")
    with pytest.raises(sim.PlatoonError, match=r"^PLATOON_THREADS: .*1 or 2.*'four'"):
        simulate(RAMP, plat, dt=0.01, backend=backend)


def test_a_failed_run_waits_for_its_jobs_on_the_worker(monkeypatch, backend):
    """An exception on the main thread (here in the last vehicle's share of the split finish)
    must not return while the worker still writes arrays the next run on this thread reuses."""
    import time

    if isinstance(sim._finisher(), sim._Inline):
        pytest.skip("one CPU: no worker thread")
    state = {}
    position = sim._finish_position

    motion = sim._finish_motion

    def slow_position(job):  # the last vehicle's share on the worker
        if job.index == 2:
            time.sleep(0.2)
        out = position(job)
        if job.index == 2:
            state["done"] = time.perf_counter()
        return out

    def failing_motion(job, gap_min):  # the last vehicle's share on the main thread
        if job.index == 2:
            raise KeyboardInterrupt
        return motion(job, gap_min)

    monkeypatch.setattr(sim, "_finish_position", slow_position)
    monkeypatch.setattr(sim, "_finish_motion", failing_motion)
    with pytest.raises(KeyboardInterrupt):
        simulate(RAMP, Platoon.uniform(2), dt=0.01, store=False, backend=backend)
    returned = time.perf_counter()
    assert "done" in state and state["done"] <= returned


_LATE_CALLERS = """
import atexit, threading, sys
sys.path.insert(0, {root!r})
import profiles
from platoon import Platoon, simulate
RAMP = profiles.ramp(distance=200.0, vmax=12.0, accel=2.0)
def sweep():
    for _ in range(15):
        simulate(RAMP, Platoon.uniform(4), dt=0.01)
    print("background sweep ok", flush=True)
def at_exit():
    simulate(RAMP, Platoon.uniform(4), dt=0.01)
    print("atexit ok", flush=True)
atexit.register(at_exit)
threading.Thread(target=sweep).start()  # outlives the main thread
"""


def test_simulate_from_a_thread_outliving_main_and_from_atexit():
    """The worker must keep serving while the interpreter shuts down: a non-daemon thread that
    runs after the main thread ended, and an atexit handler."""
    import subprocess
    import sys
    from pathlib import Path

    root = str(Path(__file__).resolve().parents[1])
    proc = subprocess.run([sys.executable, "-c", _LATE_CALLERS.format(root=root)], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "background sweep ok" in proc.stdout and "atexit ok" in proc.stdout, proc.stderr


def test_horizon_shorter_than_the_delay(backend):
    """n < m samples: nothing reaches any plant within the horizon (vehicles stay at rest)."""
    prof = profiles.VelocityProfile.from_samples(np.array([0.0, 0.01, 0.02]), np.array([0.0, 0.1, 0.0]))
    plat = Platoon.uniform(2)
    res = simulate(prof, plat, dt=0.01, duration=0.05, backend=backend)
    assert res.t.size == 6 and np.all(res.a == 0.0) and np.all(res.v == 0.0)
    ref = oracle_accel(prof, plat, 0.01, 0.05)
    assert np.abs(res.a - ref).max() < 1e-12


def test_scratch_is_reused_when_a_shape_shrinks():
    """The last vehicle has no successor, so its scratch has fewer rows: a view of the same
    buffer, not a new array (whose page faults would cost as much as a pass)."""
    work = sim._Work()
    big = work.get("Z0", (65, 104, 94))
    small = work.get("Z0", (65, 103, 94))
    assert small.base is big.base and small.flags.c_contiguous
    assert work.get("Z0", (3, 4)).base is not big.base  # far smaller: replaced


# ---------------------------------------------------------------------------------------------
# the compiled recursion and the choice of backend
def test_compiled_recursion_is_its_python_source_bit_for_bit():
    """numba compiles `vehicle_steps` without reassociating or fusing (no fastmath): the machine
    code gives exactly what the Python source gives, clipping, delay line and filter included."""
    from platoon import recursion

    kernel = recursion.compiled()
    if kernel is None:
        pytest.skip("numba not installed")
    rng = np.random.default_rng(7)
    n, dt = 4000, 1e-3
    pa = np.cumsum(rng.normal(size=n)) * 0.05
    pv = np.cumsum(pa) * dt
    pxi = np.cumsum(pv) * dt
    zoh = sim._Zoh.of(0.5, dt).coefficients()
    for m, lo, hi in ((100, -2e-3, 1e-3), (0, -np.inf, np.inf), (7, -np.inf, 1e-3)):
        args = (pxi, pv, pa, (4.0, 2.0, 0.3, 0.7), (4.0, 4.4, 1.2), zoh, np.exp(-dt / 0.6), m, lo, hi, 1e-200)
        py, nb = [np.empty(n) for _ in range(4)], [np.empty(n) for _ in range(4)]
        assert recursion.vehicle_steps(*args, *py) == kernel(*args, *nb)
        assert all(np.array_equal(p, q) for p, q in zip(py, nb))
        if np.isfinite(hi):
            assert py[3].max() == hi  # the limit was active


def test_backends_agree_on_a_mixed_convoy():
    """Cruise lead, a clipped vehicle, zero delay, two lags and every feedforward kind: the two
    backends simulate the same discrete system."""
    vehicles = (Vehicle(), Vehicle(max_accel=1.2, max_decel=1.0), Vehicle(delay=0.0), Vehicle(lag=0.3, delay=0.05),
                Vehicle())
    ctls = (Controller.new(0.6), Controller.original(0.6, "none"), Controller.original(0.6, "ideal"),
            Controller(1.0, 1.2, 0.8, "filtered"), Controller.new(0.0, "filtered"))
    for lead in ("virtual", "cruise"):
        plat = Platoon(vehicles, ctls, lead=lead)
        a = simulate(RAMP, plat, dt=0.01, backend="compiled")
        b = simulate(RAMP, plat, dt=0.01, backend="numpy")
        for name in ("x", "v", "a", "u", "a_next", "min_gap"):
            np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=0, atol=1e-9, err_msg=name)
        assert a.u[1].max() == pytest.approx(1.2)


def test_backend_choice_and_errors(monkeypatch):
    from platoon import recursion

    plat = Platoon.uniform(2)
    with pytest.raises(sim.PlatoonError, match=r"^backend: must be one of auto, compiled, numpy, got 'fast'$"):
        simulate(RAMP, plat, dt=0.01, backend="fast")
    numpy_res = simulate(RAMP, plat, dt=0.01, backend="numpy")
    monkeypatch.setattr(recursion, "compiled", lambda: None)  # as without numba
    assert _same(_fields(simulate(RAMP, plat, dt=0.01)), _fields(numpy_res))  # auto falls back
    with pytest.raises(sim.PlatoonError, match=r"^backend: 'compiled' needs numba"):
        simulate(RAMP, plat, dt=0.01, backend="compiled")


def test_compiled_without_a_writable_cache(monkeypatch):
    """numba refuses cache=True where it finds no writable cache directory; the recursion is then
    compiled for the process alone."""
    numba = pytest.importorskip("numba")
    from platoon import recursion

    njit = numba.njit

    def no_cache(*args, **kw):
        if kw.get("cache"):
            raise RuntimeError("cannot cache function: no locator available")
        return njit(*args, **kw)

    monkeypatch.setattr(numba, "njit", no_cache)
    kernel = recursion.compiled.__wrapped__()
    out = [np.empty(3) for _ in range(4)]
    ones = np.ones(3)
    assert kernel(ones, ones, ones, (1.0, 0.0, 0.0, 0.0), (1.0, 0.0, 0.0), sim._Zoh.of(0.5, 0.1).coefficients(),
                  0.0, 0, -np.inf, np.inf, 1e-200, *out) > 0.0
    assert np.array_equal(out[3], [1.0, 1.0 - out[0][1], 1.0 - out[0][2]])


def test_inputs_the_compiled_recursion_cannot_take_are_copied():
    ro = np.arange(6.0)
    ro.setflags(write=False)  # as every profile's arrays: taken as they are
    assert sim._contiguous(ro) is ro
    for arr in (np.arange(12.0)[::2], np.arange(6, dtype=np.float32)):
        c = sim._contiguous(arr)
        assert c.dtype == np.float64 and c.flags.c_contiguous and np.array_equal(c, arr)


def test_parameters_of_any_real_type_reach_the_compiled_recursion():
    """Validation admits any real number type; the compiled signature takes Python floats."""
    plat = Platoon.uniform(2, controller=Controller(np.longdouble(4), np.int64(2), np.float32(0.6)),
                           vehicle=Vehicle(max_accel=np.longdouble(1.5), max_decel=3))
    a = simulate(RAMP, plat, dt=0.01, backend="compiled")
    b = simulate(RAMP, plat, dt=0.01, backend="numpy")
    assert np.abs(a.a - b.a).max() < 1e-9 and a.u.max() == pytest.approx(1.5)


def test_numba_that_cannot_compile_or_is_disabled_leaves_the_numpy_scheme(monkeypatch):
    numba = pytest.importorskip("numba")
    from platoon import recursion

    monkeypatch.setattr(numba.config, "DISABLE_JIT", True)  # the Python source would be 30x slower
    assert recursion.compiled.__wrapped__() is None
    monkeypatch.setattr(numba.config, "DISABLE_JIT", False)

    def broken(*args, **kw):
        raise ValueError("no target for this CPU")

    monkeypatch.setattr(numba, "njit", broken)
    with pytest.warns(RuntimeWarning, match=r"numba cannot compile platoon.recursion \(no target for this CPU\)"):
        assert recursion.compiled.__wrapped__() is None
