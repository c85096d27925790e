"""profiles.kinematics: the exact flow of piecewise-constant jerk, against closed forms.

Oracles: the polynomial motion under constant jerk (x = j t^3 / 6 from rest), the same motion
integrated in one interval or cut into three, Simpson's rule on the sampled speed (exact for the
piecewise-quadratic v), the flow evaluated on CasADi symbols, and the matrices against the node
states they must reproduce.
"""

import casadi as ca
import numpy as np
import pytest

from profiles import kinematics as K


def test_flow_on_floats_arrays_and_casadi_symbols():
    x, v, a, j, h = 1.0, 2.0, -0.5, 0.3, 1.7
    want = (x + v * h + a * h**2 / 2 + j * h**3 / 6, v + a * h + j * h**2 / 2, a + j * h)
    assert K.flow(x, v, a, j, h) == pytest.approx(want, rel=1e-15)
    arr = K.flow(np.full(3, x), np.full(3, v), np.full(3, a), np.array([j, 0.0, -j]), h)
    assert arr[0][0] == pytest.approx(want[0]) and arr[2][1] == a
    sx = ca.SX.sym("s", 5)
    f = ca.Function("f", [sx], list(K.flow(*(sx[i] for i in range(5)))))
    assert [float(o) for o in f([x, v, a, j, h])] == pytest.approx(want, rel=1e-15)


def test_node_states_split_an_interval_without_error():
    rng = np.random.default_rng(3)
    h = rng.uniform(0.1, 2.0, 12)
    j = rng.uniform(-1.0, 1.0, 12)
    x, v, a = K.node_states(j, h, 5.0, 1.0, 0.2)
    # the same motion on a mesh with every interval cut in three
    x3, v3, a3 = K.node_states(np.repeat(j, 3), np.repeat(h / 3, 3), 5.0, 1.0, 0.2)
    np.testing.assert_allclose(x3[::3], x, rtol=1e-13)
    np.testing.assert_allclose(v3[::3], v, rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(a3[::3], a, rtol=1e-12, atol=1e-13)
    # one interval of constant jerk from rest: x = j t^3 / 6
    xs, vs, as_ = K.node_states([0.6], 2.0)
    assert (xs[-1], vs[-1], as_[-1]) == pytest.approx((0.6 * 8 / 6, 0.6 * 4 / 2, 0.6 * 2), rel=1e-15)


def test_sample_is_exact_between_nodes_and_at_rest_after():
    h = np.array([1.0, 2.0, 1.0])
    j = np.array([1.0, -1.0, 1.0])  # a: 0 -> 1 -> -1 -> 0; v ends at 0
    x, v, a = K.node_states(j, h)
    assert a[-1] == pytest.approx(0.0, abs=1e-15) and v[-1] == pytest.approx(0.0, abs=1e-15)
    t = np.array([0.5, 1.0, 2.5, 4.0, 9.0])
    xs, vs, as_, js = K.sample(t, h, j)
    assert xs[0] == pytest.approx(0.5**3 / 6) and as_[1] == pytest.approx(1.0)
    # t = 2.5: 1.5 s into interval 1 from (x1, v1, a1) with jerk -1
    assert (xs[2], vs[2], as_[2]) == pytest.approx(K.flow(x[1], v[1], a[1], -1.0, 1.5))
    assert js.tolist() == [1.0, -1.0, -1.0, 0.0, 0.0]  # held at rest from the last node on
    assert xs[-1] == x[-1] and vs[-1] == 0.0
    grid = K.sample_uniform(h, j, 0.01)
    assert grid[0][-1] == pytest.approx(4.0) and grid[0].size == 401
    # x is the integral of v: Simpson's rule is exact for the cubic pieces (nodes on the grid)
    tg, xg, vg = grid[0], grid[1], grid[2]
    simpson = np.sum((vg[:-2:2] + 4 * vg[1:-1:2] + vg[2::2]) * (tg[2::2] - tg[:-2:2]) / 6)
    assert simpson == pytest.approx(xg[-1], rel=1e-12)


def test_jerk_maps_reproduce_the_node_states():
    rng = np.random.default_rng(1)
    h, n = 0.5, 25
    J = rng.uniform(-1, 1, n)
    x, v, a = K.node_states(J, h)
    X, V, A = K.jerk_maps(h * np.arange(n + 1), n, h)
    np.testing.assert_allclose(A @ J, a, atol=1e-13)
    np.testing.assert_allclose(V @ J, v, atol=1e-12)
    np.testing.assert_allclose(X @ J, x, atol=1e-11)
    t = rng.uniform(0, n * h, 40)
    xs, vs, as_, _ = K.sample(t, np.full(n, h), J)
    Xt, Vt, At = K.jerk_maps(t, n, h)
    np.testing.assert_allclose(Vt @ J, vs, atol=1e-12)
    np.testing.assert_allclose(Xt @ J, xs, atol=1e-11)
    # a unit pulse: zero before it starts, (h^3/6, h^2/2, h) at its end, then coasting at a = h
    assert K.pulse_response(-1.0, h) == pytest.approx((0.0, 0.0, 0.0))
    assert K.pulse_response(h + 2.0, h) == pytest.approx(K.flow(h**3 / 6, h**2 / 2, h, 0.0, 2.0))


def test_accel_uniform_is_sample_uniform_acceleration_bit_for_bit():
    """`accel_uniform` (the VDV's input) repeats each interval's values over its run of samples; the
    numbers must be `sample_uniform`'s to the bit, on meshes with zero-length and sub-step intervals."""
    rng = np.random.default_rng(13)
    for _ in range(40):
        n = int(rng.integers(1, 40))
        h = rng.uniform(0.0, 2.0, n)
        h[rng.random(n) < 0.2] = rng.uniform(0.0, 2e-3)
        h[rng.random(n) < 0.1] = 0.0
        if h.sum() == 0:
            h[0] = 1.0
        j = rng.normal(size=n)
        x, v, a = K.node_states(j, h)
        for dt in (1e-3, 7e-3, 0.25):
            t, _, _, a_s, _ = K.sample_uniform(h, j, dt, x, v, a)
            t2, a2 = K.accel_uniform(h, j, dt, a)
            assert np.array_equal(t, t2) and np.array_equal(a_s, a2)
            assert np.array_equal(K.uniform_index(h, dt)[0], t)
            n, nodes, counts, rest = K.grid_runs(h, dt)  # the runs, found without the times
            t3, nodes3, k3 = K.uniform_index(h, dt)
            assert n == t3.size and np.array_equal(np.repeat(np.arange(counts.size), counts), k3)
            assert rest == np.searchsorted(t3, nodes3[-1], side="left")
            buf = np.full(n + 7, np.nan)
            n4, a4 = K.accel_grid(h, j, dt, a, out=buf)
            assert n4 == n and a4.base is buf and np.array_equal(a4, a_s) and np.isnan(buf[n:]).all()


def test_accel_grid_runs_on_exact_multiples_and_without_the_compiled_kernel(monkeypatch):
    """Nodes on exact multiples of dt (the ties of the run search) and the numpy fallback give the
    same bits as `sample_uniform`."""
    h = np.array([0.25, 0.5, 0.125, 0.125, 1.0])
    j = np.array([1.0, -0.5, 2.0, 0.0, -0.3])
    x, v, a = K.node_states(j, h)
    want = K.sample_uniform(h, j, 0.125, x, v, a)[3]
    assert np.array_equal(K.accel_uniform(h, j, 0.125, a)[1], want)
    monkeypatch.setattr(K, "_accel_kernel", lambda: None)
    assert np.array_equal(K.accel_uniform(h, j, 0.125, a)[1], want)
    assert np.array_equal(K.accel_uniform(h, j, 1e-3, a)[1], K.sample_uniform(h, j, 1e-3, x, v, a)[3])
