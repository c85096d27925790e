"""Exact kinematics of piecewise-constant jerk: the one implementation of the toolkit.

Model
-----
Every optimised lead motion of the toolkit (`profiles.ocp`, `profiles.optimal`,
`evaluation.convoy_optimal`) is a triple integrator x''' = j driven by a jerk j [m/s^3] held
constant over each interval of a mesh 0 = t_0 < t_1 < ... < t_N = T. Over an interval of length
h [s] the state (x [m], v [m/s], a [m/s^2]) moves by the exact flow (`flow`)::

    x+ = x + v h + a h^2/2 + j h^3/6,   v+ = v + a h + j h^2/2,   a+ = a + j h.

There is no integration error: a motion built from these formulas is a true motion, sampled
exactly. The flow is written once, with plain arithmetic, so the same function serves floats,
numpy arrays (one interval per element) and CasADi symbols (the optimiser's constraints).

What is built on it
-------------------
* `node_states`: the states at the nodes, from a start state and the interval jerks, by
  accumulating the flow's increments (a cumulative sum per component: vectorised, and on a
  uniform grid of jerk held per step it is the exact integration of a sampled jerk).
* `sample` / `sample_uniform`: x, v, a, j of the motion at any times, or on a uniform grid, by
  the flow from the node that starts each sample's interval (exact, not interpolated; written in
  Horner form there, the same polynomial with fewer operations). After the
  last node a rest-to-rest motion stays at rest: x holds x_N and v = a = j = 0.
* `pulse_response` and `jerk_maps`: the state a time t after the start of a unit jerk pulse of
  length h (the flow over the part of the pulse elapsed, then the flow with zero jerk), and from
  it the matrices that map the N interval jerks of a uniform mesh to the states at chosen times,
  from rest. The state is linear in the jerks, so these matrices are exact; the convoy-aware
  optimiser writes its QP with them.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from .profile import grid_size


def flow(x: Any, v: Any, a: Any, j: Any, h: Any) -> tuple[Any, Any, Any]:
    """State after an interval of length h [s] with constant jerk j [m/s^3] (module notes).

    Parameters
    ----------
    x, v, a : float, array or CasADi expression
        Position [m], speed [m/s] and acceleration [m/s^2] at the start of the interval.
    j : same
        Jerk [m/s^3] held over the interval.
    h : same
        Interval length [s] (>= 0).

    Returns
    -------
    (x+, v+, a+)
        The state at the end of the interval, of the arguments' type (element-wise for arrays).
    """
    return (x + v * h + a * h**2 / 2 + j * h**3 / 6, v + a * h + j * h**2 / 2, a + j * h)


def node_times(h: Any) -> np.ndarray:
    """Times [s] of the N + 1 nodes of a mesh of interval lengths h [s], from 0."""
    return np.concatenate(([0.0], np.cumsum(np.asarray(h, dtype=float))))


def node_states(j: Any, h: Any, x0: float = 0.0, v0: float = 0.0,
                a0: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """x [m], v [m/s], a [m/s^2] at the N + 1 nodes of a motion with interval jerks j [m/s^3].

    Parameters
    ----------
    j : array (N) [m/s^3]
        Jerk of each interval.
    h : float or array (N) [s]
        Interval lengths (one number for a uniform mesh).
    x0, v0, a0 : float
        State at the first node [m, m/s, m/s^2]; default at rest at 0.

    Notes
    -----
    Each component is the start value plus the cumulative sum of its increment over the
    intervals, the increment being `flow` from zero in that component (acceleration first, then
    speed, then position, each using the nodes of the one before).
    """
    j = np.asarray(j, dtype=float)
    h = np.broadcast_to(np.asarray(h, dtype=float), j.shape)
    a = np.cumsum(np.concatenate(([a0], flow(0.0, 0.0, 0.0, j, h)[2])))
    v = np.cumsum(np.concatenate(([v0], flow(0.0, 0.0, a[:-1], j, h)[1])))
    x = np.cumsum(np.concatenate(([x0], flow(0.0, v[:-1], a[:-1], j, h)[0])))
    return x, v, a


def sample(t: Any, h: Any, j: Any, x: Any = None, v: Any = None,
           a: Any = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """x, v, a, j of a piecewise-constant-jerk motion at times t [s] (exact).

    Parameters
    ----------
    t : array [s]
        Times, >= 0.
    h : array (N) [s]
        Interval lengths.
    j : array (N) [m/s^3]
        Jerk of each interval.
    x, v, a : arrays (N + 1), optional
        Node states [m, m/s, m/s^2], e.g. a solver's (kept as given, so its end conditions hold
        exactly at the last node); default `node_states` from rest.

    Returns
    -------
    x [m], v [m/s], a [m/s^2], j [m/s^3] at t; from the last node on, x = x_N and v = a = j = 0
    (the motion is at rest at its end stop).
    """
    t = np.atleast_1d(np.asarray(t, dtype=float))
    h = np.asarray(h, dtype=float)
    nodes = node_times(h)
    k = np.clip(np.searchsorted(nodes, t, side="right") - 1, 0, h.size - 1)
    return _sample_at(t, k, nodes, h, j, x, v, a)


def _sample_at(t: np.ndarray, k: np.ndarray, nodes: np.ndarray, h: np.ndarray, j: Any, x: Any, v: Any,
               a: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """`sample` with each time's interval index k already known."""
    j = np.asarray(j, dtype=float)
    if x is None or v is None or a is None:
        x, v, a = node_states(j, h)
    x, v, a = (np.asarray(q, dtype=float) for q in (x, v, a))
    # `flow` from each sample's node, in Horner form with the per-interval coefficients formed
    # once (the same polynomial to rounding, half the array operations on 1 ms grids)
    jk = j[k]
    tau = t - nodes[k]
    ak, vk = a[k], v[k]
    half_a, sixth_j, half_j = a[:-1] / 2, j / 6, j / 2
    as_ = ak + jk * tau
    vs = vk + tau * (ak + tau * half_j[k])
    xs = x[k] + tau * (vk + tau * (half_a[k] + tau * sixth_j[k]))
    after = t >= nodes[-1]
    xs[after], vs[after], as_[after], jk[after] = x[-1], 0.0, 0.0, 0.0
    return xs, vs, as_, jk


def sample_uniform(h: Any, j: Any, dt: float, x: Any = None, v: Any = None,
                   a: Any = None) -> tuple[np.ndarray, ...]:
    """t, x, v, a, j of the motion of `sample` on a uniform grid of step dt [s] covering it.

    The grid runs from 0 to the first multiple of dt at or after the last node
    (`profiles.profile.grid_size`, which refuses absurd sizes).
    """
    h = np.asarray(h, dtype=float)
    t, nodes, k = uniform_index(h, dt)
    return (t, *_sample_at(t, k, nodes, h, j, x, v, a))


def uniform_index(h: Any, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The grid of `sample_uniform` (t [s]), the node times [s] and each sample's interval index.

    The grid is sorted: locating the N nodes in it (N binary searches, then runs of equal
    indices) gives the same interval of every sample as `sample`'s search of each sample among
    the nodes (the same comparisons t >= node), at a fraction of the cost.
    """
    t, nodes, counts = _uniform_runs(h, dt)
    return t, nodes, np.repeat(np.arange(counts.size), counts)


def _uniform_runs(h: Any, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """t, the node times and how many consecutive samples of t fall in each interval (`uniform_index`)."""
    h = np.asarray(h, dtype=float)
    t = np.arange(grid_size(float(np.sum(h)), dt)) * dt
    nodes = node_times(h)
    first = np.searchsorted(t, nodes[1:-1], side="right")
    return t, nodes, np.diff(np.concatenate(([0], first, [t.size])))


def accel_uniform(h: Any, j: Any, dt: float, a: Any) -> tuple[np.ndarray, np.ndarray]:
    """t [s] and a [m/s^2] of `sample_uniform` alone (bit for bit its t and a), without x, v, j.

    a = a_k + j_k (t - t_k) on each sample's interval, 0 from the last node on: the
    acceleration a filter needs (the VDV), at a third of the cost of the full sampling.
    """
    n, acc = accel_grid(h, j, dt, a)
    return np.arange(n) * dt, acc


def grid_runs(h: Any, dt: float) -> tuple[int, np.ndarray, np.ndarray, int]:
    """(samples n, node times [s], samples per interval, first sample at or after the last node) of
    the grid of `sample_uniform`, without forming its n times.

    The counts are those of `uniform_index` (the samples t_i = i dt <= each inner node, as
    ``np.searchsorted(t, node, side="right")`` counts them; the rest index as side="left"): a
    guess floor(node / dt) is corrected by comparing i dt with the node in floating point, the
    comparisons the search makes, since i dt is non-decreasing in i.
    """
    h = np.asarray(h, dtype=float)
    n = grid_size(float(np.sum(h)), dt)
    nodes = node_times(h)

    def count(x: np.ndarray, strict: bool) -> np.ndarray:
        """How many i in [0, n) have i dt <= x (< x when strict)."""
        inside = (lambda i: i * dt < x) if strict else (lambda i: i * dt <= x)
        c = np.clip(np.floor(x / dt).astype(np.int64) + 1, 0, n)  # guess
        while True:  # one correction at most in practice; the loop makes it exact in any case
            down = (c > 0) & ~inside(np.maximum(c - 1, 0).astype(float))
            up = (c < n) & inside(c.astype(float))
            if not (down.any() or up.any()):
                return c
            c = c - down + up

    first = count(nodes[1:-1], strict=False)
    rest = int(count(nodes[-1:], strict=True)[0])
    return n, nodes, np.diff(np.concatenate(([0], first, [n]))), rest


def accel_grid(h: Any, j: Any, dt: float, a: Any, out: np.ndarray | None = None) -> tuple[int, np.ndarray]:
    """(n, a [m/s^2]) of `accel_uniform` without its times: the n samples, in ``out[:n]`` when
    ``out`` (float64, C-contiguous, at least n long) is given, so that a caller measuring many
    motions reuses one buffer (a fresh 70 000-sample array costs its page faults, ~0.2 ms here).
    """
    h, j, a = (np.asarray(q, dtype=float) for q in (h, j, a))
    n, nodes, counts, rest = grid_runs(h, dt)
    acc = np.empty(n) if out is None else out[:n]
    kernel = _accel_kernel()
    if kernel is not None:  # one pass, no temporaries
        kernel(dt, nodes, np.ascontiguousarray(a), np.ascontiguousarray(j), counts, rest, acc)
        return n, acc
    # the operations of `_sample_at`, in its order, on the same values (each interval's repeated
    # over its run of samples: a third of the cost of gathering them sample by sample)
    rep = lambda q: np.repeat(q[:counts.size], counts)  # noqa: E731
    acc[...] = rep(a) + rep(j) * (np.arange(n) * dt - rep(nodes))
    acc[rest:] = 0.0
    return n, acc


def accel_steps(dt, nodes, a, j, counts, rest, acc):
    """acc[i] = a_k + j_k (i dt - t_k) over each interval k's run of counts[k] samples, 0 from
    sample `rest` on (numba kernel of `accel_grid`): the same IEEE operations, in the same order,
    as its numpy form and `_sample_at` (i dt is ``np.arange(n) * dt``'s product; numba leaves
    fastmath off, so nothing is fused into a multiply-add), hence the same bits (tested)."""
    i = 0
    for k in range(counts.shape[0]):
        ak, jk, tk = a[k], j[k], nodes[k]
        for _ in range(counts[k]):
            acc[i] = ak + jk * (float(i) * dt - tk)
            i += 1
    for r in range(rest, acc.shape[0]):
        acc[r] = 0.0


@functools.lru_cache(maxsize=1)
def _accel_kernel():
    """`accel_steps` compiled by numba (`profiles._jit.jit_kernel`), or None: numpy then."""
    from ._jit import jit_kernel

    def signature(types):
        f8 = types.float64
        ro = lambda dtype: types.Array(dtype, 1, "C", readonly=True)  # noqa: E731
        return types.void(f8, ro(f8), ro(f8), ro(f8), ro(types.int64), types.int64, types.Array(f8, 1, "C"))

    return jit_kernel(accel_steps, signature)[0]


def pulse_response(t: Any, h: float) -> tuple[Any, Any, Any]:
    """x, v, a at time t [s] after the start of a unit jerk pulse (1 m/s^3 on [0, h)), from rest.

    Zero for t <= 0; for t >= h the pulse has ended and the motion coasts with a = h.
    """
    t = np.asarray(t, dtype=float)
    during = np.clip(t, 0.0, h)
    coast = np.clip(t - h, 0.0, None)
    return flow(*flow(0.0, 0.0, 0.0, 1.0, during), 0.0, coast)


def jerk_maps(times: Any, n: int, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Matrices X, V, A with (X J)_p = x(times_p) etc. for the N jerks J of a uniform mesh of step h.

    The motion starts at rest at 0; interval k is [k h, (k + 1) h). Row p, column k is
    `pulse_response` at times_p - k h. Shape (len(times), n) each.
    """
    times = np.asarray(times, dtype=float).ravel()
    return pulse_response(times[:, None] - h * np.arange(n)[None, :], h)


__all__ = ["flow", "node_times", "node_states", "sample", "sample_uniform", "uniform_index", "accel_uniform",
           "accel_grid", "grid_runs",
           "pulse_response", "jerk_maps"]
