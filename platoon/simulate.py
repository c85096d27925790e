"""Convoy simulation: exact zero-order-hold discretisation, one vehicle at a time.

Discretisation
--------------
The controller of each vehicle is sampled at dt: at t_k = k dt it reads its own state (x_i, v_i,
a_i) and its predecessor's (x_{i-1}, v_{i-1}, a_{i-1}, the latter communicated), computes

    u_i[k] = kP e_i[k] + kD de_i/dt[k] + f_i[k],
    e_i = x_{i-1} - x_i - (L_{i-1} + r_i + h v_i),   de_i/dt = v_{i-1} - v_i - h a_i   (eq. 3)

(the derivative of eq. (2) taken from the measured speeds and accelerations, so no numerical
differentiation), and holds it for one step. The feedforward filter f = F(s) a_{i-1} and the
vehicle G(s) of eq. (1) are continuous-time and discretised exactly for that held input (ZOH);
the delay phi is an exact shift of m = phi / dt samples (phi not a multiple of dt is an error).
At 1 ms this sampled-data model is the paper's continuous model to within the hold; it is exactly
the discrete system the independent cross-check in ``tests/test_platoon_crosscheck.py`` builds
with `scipy.signal.cont2discrete` and simulates with `scipy.signal.dlsim`.

Why one vehicle at a time, and the two backends
-----------------------------------------------
The convoy is a one-way cascade: vehicle i sees only vehicle i-1. So each vehicle is simulated
over the whole horizon before the next, driven by its predecessor's samples; nothing steps the
convoy sample by sample in Python. A vehicle is stepped in one of two ways (``backend``):

* "compiled" (the default where numba can be imported): `platoon.recursion.vehicle_steps`, the
  recursion above written sample by sample, compiled by numba to machine code (a few ns per
  sample; the compiled code equals its Python source bit for bit, tested). Actuator limits,
  zero delay and mixed vehicles need no special case.
* "numpy": the block scheme below, the same arithmetic arranged into about 350 NumPy calls per
  vehicle on the paper's ramp (about 3x slower, measured by ``benchmarks/bench_simulate.py``). It
  is the fallback where numba is not installed.

Both simulate the same discrete system and agree to rounding: 6e-11 m/s^2 over the benchmark's
ramp (h = 0.6 s), 6e-10 over US06, at most 1.6e-9 over the packaged scenarios (whose
string-unstable ones reach 44 m/s^2), measured; both are checked against the state-space
oracle. The rest of these notes, up to "Two threads", describes the block scheme.

The block scheme
----------------
Within a vehicle the loop is closed through the delay: the command u[k] reaches the plant at
k + m. Over a block of exactly m samples the plant's inputs are therefore the previous block's
commands, so the vehicle advances block by block by one exact linear map (`_block_map`, built
once per vehicle type by running the ZOH recursion on matrix-valued inputs):
``X_{b+1} = M X_b + [0; r_b]`` with ``X_b = [s_b; u_{b-1}]`` (the state (xi, v, a) at the block
start and the m commands in the delay line) and r_b the predecessor's part of the command.

Stepping that recursion block after block costs one small NumPy product per block (n / m Python
iterations per vehicle: 6 000 for US06 at 1 ms). Instead (`_command_chunked`) the horizon is cut
into C chunks of L ~ sqrt(n / m) blocks, and all chunks advance side by side, one product of M
with a (d x C) matrix per block position:

1. pass 1 runs every chunk from a guessed start state G_c (that of a follower at its desired
   spacing; only the end states E_c are kept);
2. by linearity the true start states follow chunk after chunk, S_{c+1} = E_c + M^L (S_c - G_c)
   (C small products; M^L cached);
3. pass 2 runs every chunk again from S_c, giving the commands of the whole horizon.

No approximation is made: the guess only keeps the intermediate numbers of pass 1 small (xi is
the distance travelled, 10^4 m on US06), and pass 2 is the plain recursion from exact states, so
the result equals the block-after-block recursion to rounding (tests: 1e-10 m/s^2, and the
state-space oracle to 1e-9). The command rows of M are zero above the diagonal (a command
depends only on earlier ones in the delay line), which the products skip (about 40 % of the
work). Python iterations per vehicle: 2 L + C ~ 3 sqrt(n / m) (about 250 for US06 instead of
6 000). Position, speed and acceleration at every sample then follow block by block
(`_block_motion`): pass 2 gives the exact state at every block start, and within a block the
plant's held inputs are the previous block's commands, so all blocks advance side by side
through their m samples, one product of the small ZOH map with a (rows x blocks) matrix per
sample (m Python iterations; rounding restarts at every block instead of accumulating over the
horizon as whole-horizon cumulative sums would). This replaced an order-1 `lfilter` and two
cumulative sums over the horizon, which cost as much as the command recursion itself (lfilter
and cumsum are sequential and run at 4-8 ns per sample). The blocks sit in the columns in the
order of pass 2's Z (block within chunk, then chunk), so they are loaded from Z by copying runs
of C values.

A follower's input r = kP xi_{i-1} + kD v_{i-1} + F(s) a_{i-1} is formed the same way, during its
predecessor's block motion (`_block_motion` with `succ`): the order-1 feedforward filter state w
(w[k+1] = q w[k] + (1 - q) a[k], the ZOH of 1 / (h s + 1)) is one more entry of the
predecessor's block recursion (`_chunk_maps` with q; it feeds nothing back, so the commands are
unchanged), and r one more row of the per-sample product (its coefficients folded into the ZOH
map); one copy puts it in the layout the follower's recursion reads. This replaced a
whole-horizon `lfilter` and the element-wise passes building r (the follower must take the
chunked path with the same delay; otherwise r is built from the motion in time order).

Two threads
-----------
With the compiled recursion a vehicle's samples are in time order as they are computed, and
its gap and summary (`_finish`) run on the worker thread while the main thread steps the
follower (the compiled code releases the GIL). In the block scheme, what a vehicle's follower
needs of it is ready when its block motion is: its input r and a guess at chunk starts
(`_BlockGuess`), both read from the block layout. The rest, the copies of
x, v, a, u into time order, the gap to the predecessor and the summary (`_finish`), is about
40 % of a vehicle's work and runs on one worker thread while the main thread goes on with the
follower (NumPy releases the GIL in those loops). Scratch arrays alternate between even and
odd vehicles, and vehicle i waits for the finish of vehicle i - 2 before reusing them, so the
threads never share an array that either writes. The arithmetic is the same on either
thread: results are bit for bit those of running everything inline (tested), which happens on
a machine with one CPU.

Why not one `lfilter` over the closed-loop transfer function U = D / (D + z^-m S) R (D the
plant's denominator (1 - 1/z)^2 (1 - p/z)): its coefficients sum to O(kP dt^3) while their
magnitudes are O(1), and the direct-form recursion amplifies rounding by that ratio
(sum |a_j| / |sum a_j| = 1e9 at 1 ms with the original gains, 2.5e10 with the new ones). On US06
we measured command errors of 2.7e-3 m/s^2 at 1 ms and still 1.8e-6 m/s^2 at 10 ms, against
1e-12 for the block map, which is state-space algebra and well conditioned at any dt.

Actuator limits (saturation)
----------------------------
A vehicle with ``max_accel`` / ``max_decel`` clips its desired acceleration u_i as it is formed.
The compiled recursion clips each sample's command. Clipping is not linear, so the block
scheme's chunks (which superpose chunk responses) do not apply: there a clipped vehicle is
advanced block after block (blocks of exactly m samples, one product each), which is exact
because a block's commands only reach the plant in the next block, so they are clipped as they
are formed, before they act. The unclipped vehicles of the same convoy still take the chunked
path. Only a clipped vehicle with zero delay (m = 0) is stepped sample by sample in Python
(slow path; not the paper's model); an unclipped one with m = 0 uses blocks of 128 samples.

The lead and the horizon
------------------------
Vehicles start at rest at standstill spacing: x_1(0) = x_d(0) - (L_0 + r_1), L_0 = L_1 for the
virtual lead. The default duration is the profile's plus a settling tail of
``20 s + 4 s x N`` (long enough for the slowest gain set of the paper, the new gains, to bring
the last vehicle to rest: ``arrival_time_s`` is then set for every vehicle). After the
profile's last sample the lead holds its final speed (at rest for the stop-to-stop profiles).
"""

from __future__ import annotations

import math
import os
import queue
import threading
import weakref
import zipfile
from concurrent.futures import Future, wait
from dataclasses import dataclass, field, replace
from functools import cached_property, lru_cache
from typing import Any

import numpy as np
from scipy.signal import lfilter

from profiles import VelocityProfile
from profiles.fileio import atomic_write, atomic_write_text

from .model import Platoon, PlatoonError

#: Speed [m/s] below which a vehicle counts as standing still for ``arrival_time_s``.
REST_SPEED = 1e-2
#: Settling tail of the default duration: TAIL_BASE + TAIL_PER_VEHICLE * N [s].
TAIL_BASE = 20.0
TAIL_PER_VEHICLE = 4.0

_SIGNALS = (("x", "m"), ("v", "mps"), ("a", "mps2"), ("j", "mps3"), ("u", "mps2"), ("gap", "m"),
            ("spacing_error", "m"))


# ---------------------------------------------------------------------------------------------
# exact ZOH coefficients
def _lag_integrals(c: float) -> tuple[float, float, float]:
    """E1 = 1 - e^-c, E2 = c - E1, E3 = c^2/2 - E2, without cancellation for small c."""
    e1 = -math.expm1(-c)
    if c >= 1.0:
        e2 = c - e1
        return e1, e2, c * c / 2 - e2
    e2 = e3 = 0.0
    term = c  # c^k / k!
    for k in range(2, 30):
        term *= c / k
        e2 += term if k % 2 == 0 else -term
        if k >= 3:
            e3 += term if k % 2 == 1 else -term
    return e1, e2, e3


@dataclass(frozen=True)
class _Zoh:
    """Exact ZOH update of (xi, v, a) under a held input ud over one step dt.

    a+ = p a + (1 - p) ud;  v+ = v + cva a + cvu ud;  xi+ = xi + dt v + cxa a + cxu ud.
    """

    dt: float
    p: float
    cva: float
    cvu: float
    cxa: float
    cxu: float

    @classmethod
    def of(cls, lag: float, dt: float) -> "_Zoh":
        e1, e2, e3 = _lag_integrals(dt / lag)
        return cls(dt=dt, p=math.exp(-dt / lag), cva=lag * e1, cvu=lag * e2, cxa=lag**2 * e2, cxu=lag**2 * e3)

    def coefficients(self) -> tuple[float, float, float, float, float, float]:
        """(dt, p, cva, cvu, cxa, cxu), the update's coefficients (`platoon.recursion`)."""
        return self.dt, self.p, self.cva, self.cvu, self.cxa, self.cxu

    def matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """State matrix Phi (3x3) and input vector Gamma (3,) of the state (xi, v, a)."""
        phi = np.array([[1.0, self.dt, self.cxa], [0.0, 1.0, self.cva], [0.0, 0.0, self.p]])
        return phi, np.array([self.cxu, self.cvu, 1.0 - self.p])

    def motion(self, u: np.ndarray, m: int, n: int, v_out: np.ndarray | None = None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """xi, v (n samples) and a (n + 1 samples) from rest under the commands u[0..n-1] held
        and delayed by m samples (the plant input at k is ud[k] = u[k - m], zero before)."""
        a = np.zeros(n + 1)
        k = max(n - m, 0)  # samples with a nonzero plant input: ud[m:n] = u[:k]
        if k:
            a[m + 1:] = lfilter([1.0 - self.p], [1.0, -self.p], u[:k])  # a[k+1] = p a[k] + (1 - p) ud[k]
        ud = u[:k]
        buf = np.multiply(a[:n], self.cva)
        tmp = np.empty(n)
        tmp[:m] = 0.0
        np.multiply(ud, self.cvu, out=tmp[m:])
        buf += tmp
        v = np.empty(n) if v_out is None else v_out
        v[0] = 0.0
        np.cumsum(buf[:-1], out=v[1:])
        # xi increments dt v + cxa a + cxu ud
        np.multiply(ud, self.cxu, out=tmp[m:])
        tmp += np.multiply(v, self.dt, out=buf)
        tmp += np.multiply(a[:n], self.cxa, out=buf)
        xi = buf
        xi[0] = 0.0
        np.cumsum(tmp[:-1], out=xi[1:])
        return xi, v, a


def delay_samples(delay: float, dt: float, index: int | None = None) -> int:
    """The delay as a whole number of samples; `PlatoonError` if phi / dt is not an integer."""
    m = delay / dt
    k = int(round(m))
    if abs(m - k) > 1e-6 * max(1.0, m):
        who = f"vehicle {index}: " if index is not None else ""
        raise PlatoonError([(f"{who}delay", f"{delay:g} s is not a whole number of steps dt = {dt:g} s "
                                            f"({m:.6g} steps); choose dt dividing the delay")])
    return k


# ---------------------------------------------------------------------------------------------
# one vehicle
#: Target block length [samples] of the linear scheme (module notes): long enough that the one
#: NumPy call per block is cheap per sample, short enough that the dense map stays small.
BLOCK_TARGET = 128


@lru_cache(maxsize=64)
def _block_map(zoh: _Zoh, feedback: tuple[float, float, float], m: int, B: int) -> np.ndarray:
    """P with [u_b; s_next] = P [u_tail; s_b; r_b] over a block of B samples (module notes).

    u_tail: the last m commands before the block (the plant's held inputs at its first m
    samples), s_b = (xi, v, a) at the block start, r_b the predecessor's part of the command at
    the block's B samples; u_b the B commands u = r - c . s and s_next the state after the block.
    Built by running the exact ZOH recursion once on symbolic (matrix-valued) inputs, so B may
    exceed m (commands of the block then feed back within it) as long as the loop is linear.
    """
    c = np.asarray(feedback, dtype=float)
    phi, gam = zoh.matrices()
    nin = m + 3 + B
    s = np.zeros((3, nin))
    s[:, m:m + 3] = np.eye(3)
    u = np.zeros((B, nin))
    for k in range(B):
        u[k] = -(c @ s)
        u[k, m + 3 + k] += 1.0
        if k >= m:
            held = u[k - m]
        else:
            held = np.zeros(nin)
            held[k] = 1.0
        s = phi @ s + np.outer(gam, held)
    P = np.vstack((u, s))
    P.setflags(write=False)
    return P


#: OpenBLAS runs a matrix product with m n k <= 65536 x 4 on one thread. Every product of the
#: chunked scheme is cut below that size: on a shared 2-core machine, handing a mid-sized product
#: to a second thread that is busy elsewhere cost more (up to milliseconds) than the product.
_SERIAL_MNK = 262144
#: ... and a matrix-vector product with m n < 2304 x 4 (larger ones are split by rows).
_SERIAL_MN = 9216


def _chunk_len(nb: int) -> int:
    """Blocks per chunk L, a power of two near sqrt(nb): Python iterations per vehicle 2 L + nb / L."""
    return 1 << max(0, round(math.log2(math.sqrt(nb))))


def _serial_rows(k: int, n: int) -> int:
    """Rows per product of a (rows x k) @ (k x n) product kept single-threaded (`_SERIAL_MNK`)."""
    return max(1, _SERIAL_MNK // (k * n))


@lru_cache(maxsize=16)
def _chunk_maps(zoh: _Zoh, feedback: tuple[float, float, float], m: int, L: int,
                q: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(M, M^L) of the block recursion X_{b+1} = M X_b + [0; r_b] with X_b = [s_b; u_{b-1}]
    (state first, so that command row 3 + j of M only reaches columns < 3 + j), blocks of m samples.

    With q, X_b gains a last entry w_b: the successor's feedforward filter state
    w[k+1] = q w[k] + (1 - q) a[k] driven by this vehicle's acceleration (`_feedforward`), which
    is linear in X_b over a block and feeds nothing back (its column is zero except its own).
    """
    d = m + 3
    perm = np.r_[m:d, 0:m]
    M = np.ascontiguousarray(_block_map(zoh, feedback, m, m)[perm][:, perm])  # r columns are [I; 0] at B = m
    if q is not None:
        phi, gam = zoh.matrices()
        s = np.zeros((3, d + 1))
        s[:, :3] = np.eye(3)
        w = np.zeros(d + 1)
        w[d] = 1.0
        for k in range(m):  # within a block the held inputs are u_{b-1}
            w = q * w + (1.0 - q) * s[2]
            s = phi @ s
            s[:, 3 + k] += gam
        Mx = np.zeros((d + 1, d + 1))
        Mx[:d, :d] = M
        Mx[d] = w
        M = Mx
    ML = np.linalg.matrix_power(M, L)  # log2(L) products, once per vehicle type and L
    for arr in (M, ML):
        arr.setflags(write=False)
    return M, ML


def _advance(Z: np.ndarray, M: np.ndarray, RT: np.ndarray, g: int) -> None:
    """Z[j+1] = M Z[j] + [0; r of block j] for j = 0, 1, ..., skipping the zeros above the
    diagonal of M's command rows (rows 3 + lo .. 3 + hi need columns < 3 + hi only) when the
    products are large enough for the saving to exceed the cost of more NumPy calls."""
    m = RT.shape[1]
    d = Z.shape[1]
    extra = d > m + 3  # the successor's feedforward state (`_chunk_maps`)
    if d * d * Z.shape[2] <= _SERIAL_MNK:  # small: one single-threaded product per block
        for j in range(Z.shape[0] - 1):
            np.matmul(M, Z[j], out=Z[j + 1])
            Z[j + 1, 3:m + 3] += RT[j]
        return
    for j in range(Z.shape[0] - 1):
        src, dst = Z[j], Z[j + 1]
        np.matmul(M[:3], src, out=dst[:3])
        for lo in range(0, m, g):
            hi = min(m, lo + g)
            np.matmul(M[3 + lo:3 + hi, :3 + hi], src[:3 + hi], out=dst[3 + lo:3 + hi])
        if extra:
            np.matmul(M[m + 3:], src, out=dst[m + 3:])
        dst[3:m + 3] += RT[j]


class _Work:
    """Scratch arrays reused from one vehicle to the next and between calls: a fresh
    multi-megabyte array costs its page faults on first touch, about as much as a pass.
    `simulate` keeps one per thread (`_thread_work`), for sweeps and repeated runs.

    Each name owns one flat buffer, and `get` returns a view of its first elements in the asked
    shape, so a name whose shape changes from vehicle to vehicle (the last one has no successor,
    hence fewer rows) does not reallocate; a buffer is replaced only when it is too small or more
    than 4 times too large."""

    def __init__(self) -> None:
        self._buffers: dict[str, np.ndarray] = {}

    def get(self, name: str, shape: tuple[int, ...]) -> np.ndarray:
        size = math.prod(shape)
        buf = self._buffers.get(name)
        if buf is None or buf.size < size or buf.size > 4 * size + 4096:
            buf = self._buffers[name] = np.empty(size)
        return buf[:size].reshape(shape)


_WORK = threading.local()


def _thread_work() -> _Work:
    """This thread's scratch arrays, kept between `simulate` calls: the page faults of fresh
    arrays cost ~13 ms of a 5-vehicle US06 run at 1 ms (about 6 %). The memory kept is that of
    the largest recent run's scratch (arrays of one horizon's samples, double-buffered: 112 MB
    on the calling thread and 10 MB on the worker after US06 at 1 ms, measured); no result refers
    to it. Every array is fully written before it is read, so reuse is safe."""
    work = getattr(_WORK, "work", None)
    if work is None:
        work = _WORK.work = _Work()
    return work


def _chunked_blocks(r: np.ndarray | None, zoh: _Zoh, feedback: tuple[float, float, float], m: int,
                    guess: "_Guess | _BlockGuess", work: _Work | None = None, q: float | None = None,
                    n: int | None = None, RT: np.ndarray | None = None, name: str = "Z") -> np.ndarray:
    """The unclipped block recursion of a vehicle with m >= 1, chunks side by side (module notes).

    Returns Z, shape (L + 1, m + 3, C): Z[j, :, c] = [s; u_prev] at the start of block c L + j
    (s = (xi, v, a) there, u_prev the m commands of the block before), exact (pass 2). Blocks
    past the horizon (r = 0 there) pad the last chunk. With q (`_chunk_maps`) Z has one more
    row, the successor's feedforward state. r may be given instead in the layout RT of shape
    (L, m, C) (RT[j, k, c]: sample k of block c L + j; `_block_motion` makes it), with
    n the number of samples. ``name`` is the scratch array Z is kept in (`_Work`).
    """
    work = _Work() if work is None else work
    n = r.size if n is None else n
    d = m + 3 + (q is not None)
    nb = -(-n // m)
    L = _chunk_len(nb)
    C = -(-nb // L)
    M, ML = _chunk_maps(zoh, feedback, m, L, q)
    g = _serial_rows(d, C)
    if RT is None:
        # r of block j of chunk c at RT[j, :, c]: chunks side by side in the columns
        RT = work.get("RT", (L, m, C))
        R2 = RT.reshape(L * m, C)
        full, rest = divmod(n, L * m)
        R2[:, :full] = r[:full * L * m].reshape(full, L * m).T
        R2[:, full:] = 0.0
        if rest:
            R2[:rest, full] = r[full * L * m:]
    # pass 1: every chunk from a guess of its start state; only the end states are kept
    G = guess.states(C, L, m)
    if q is not None:
        G = np.vstack((G, G[2:3]))  # filtered acceleration ~ acceleration
    G[:, 0] = 0.0  # the convoy starts at rest: chunk 0 starts exactly there
    Z = work.get(name, (L + 1, d, C))
    Z[0] = G
    _advance(Z, M, RT, g)
    # true chunk start states, chunk after chunk: S_c+1 = end_c + M^L (S_c - G_c)
    S = np.empty((C, d))
    S[0] = 0.0
    endT = Z[L].T
    gv = max(1, _SERIAL_MN // d)
    D = np.empty(d)
    for c in range(C - 1):
        np.subtract(S[c], G[:, c], out=D)
        for lo in range(0, d, gv):
            np.dot(ML[lo:lo + gv], D, out=S[c + 1, lo:lo + gv])
        S[c + 1] += endT[c]
    # pass 2: every chunk again, from its true start state
    Z[0] = S.T
    _advance(Z, M, RT, g)
    return Z


def _commands_of(Z: np.ndarray, n: int, out: np.ndarray | None = None, m: int | None = None) -> np.ndarray:
    """The horizon's n commands in time order from the block recursion's Z (`_chunked_blocks`)."""
    L, m = Z.shape[0] - 1, Z.shape[1] - 3 if m is None else m
    u = np.empty(n) if out is None else out
    full, rest = divmod(n, L * m)
    U = Z[1:, 3:m + 3].transpose(2, 0, 1)  # (chunk, block, sample) = time order
    u[:full * L * m].reshape(full, L, m)[...] = U[:full]
    if rest:
        u[full * L * m:] = U[full].reshape(-1)[:rest]
    return u


def _command_chunked(r: np.ndarray, zoh: _Zoh, feedback: tuple[float, float, float], m: int,
                     guess: "_Guess", out: np.ndarray | None = None) -> np.ndarray:
    """The unclipped command of a vehicle with m >= 1 by the chunked block recursion (module notes)."""
    return _commands_of(_chunked_blocks(r, zoh, feedback, m, guess), r.size, out)


def _motion_rows(has_w: bool, succ: bool) -> tuple[int, int]:
    """(state rows, rows) of `_block_motion`'s array: xi, v, a, [w if has_w], [r if succ], u."""
    ns = 3 + has_w
    return ns, ns + succ + 1


def _block_motion(zoh: _Zoh, Z: np.ndarray, m: int, Wx: np.ndarray, n: int, work: _Work,
                  succ: "tuple[float | None, tuple[float, ...]] | None" = None) -> np.ndarray | None:
    """Every block of the horizon through its m samples, side by side, in Wx (module notes).

    Within block b the plant's held inputs are the commands of block b - 1 (the delay is one
    block), so all blocks advance side by side from their exact start states (pass 2 of
    `_chunked_blocks`), one product of the small ZOH map with a (rows x blocks) matrix per
    sample of a block: m NumPy calls instead of whole-horizon filters and cumulative sums, and
    rounding never accumulates over more than m steps.

    Wx, shape (m + 1, rows, L C): Wx[k, :, j C + c] is sample k of block c L + j (row m: the
    sample after the block), rows (`_motion_rows`) xi, v, a, then the successor's feedforward
    state w (when Z has it, `_chunk_maps`), then the successor's input r (with succ), then the
    held command u. Columns run in Z's order (block within chunk, then chunk), so Wx is filled
    from Z by copying runs of C values, and the successor's r of block j of every chunk,
    Wx[:m, r, jC:jC+C], is the (m x C) slab its own recursion adds (`_advance`).

    succ = (q, cr): the successor's r = cr . (xi, v, a, w) at every sample (one more row of the
    per-sample product, cr folded into the ZOH map). Returns r copied into the contiguous
    layout (L, m, C) that `_chunked_blocks` takes (scratch "RTn" of `work`), zero past the
    horizon and before its front (`_flush_front`), or None without succ.
    """
    L, C = Z.shape[0] - 1, Z.shape[2]
    ns, nr = _motion_rows(Z.shape[1] > m + 3, succ is not None)
    phi, gam = zoh.matrices()
    PG = np.zeros((nr - 1, nr))  # new (state, r) from (state, r, u); r itself feeds nothing
    PG[:3, :3], PG[:3, nr - 1] = phi, gam
    if ns == 4:
        qf = succ[0]
        PG[3, 2], PG[3, 3] = 1.0 - qf, qf
    # block c L + j starts at Z[j, :, c]: its state, its held commands and the successor's w
    Wx[0, :3].reshape(3, L, C)[...] = Z[:L, :3].transpose(1, 0, 2)
    if ns == 4:
        Wx[0, 3].reshape(L, C)[...] = Z[:L, m + 3]
    Wx[:m, nr - 1].reshape(m, L, C)[...] = Z[:L, 3:m + 3].transpose(1, 0, 2)
    if succ is not None:
        cr = np.zeros(ns)
        cr[:len(succ[1])] = succ[1]
        PG[ns] = cr @ PG[:ns]  # r at the next sample from this sample's state and input
        np.matmul(cr, Wx[0, :ns], out=Wx[0, ns])
    step = max(1, _SERIAL_MNK // (nr * nr))  # columns per product kept single-threaded
    for k in range(m):
        for lo in range(0, L * C, step):
            np.matmul(PG, Wx[k, :, lo:lo + step], out=Wx[k + 1, :nr - 1, lo:lo + step])
    if succ is None:
        return None
    # r in the layout its consumer reads contiguously: (block within chunk, sample, chunk);
    # `_advance` on a strided view of Wx ran twice as slowly as this one copy costs.
    RTn = work.get("RTn", (L, m, C))
    RTn[...] = Wx[:m, ns].reshape(m, L, C).transpose(1, 0, 2)
    RT2 = RTn.reshape(L * m, C)  # chunk c in time order in column c
    full_c, rest_c = divmod(n, L * m)
    RT2[:, full_c + (rest_c > 0):] = 0.0
    if rest_c:
        RT2[rest_c:, full_c] = 0.0  # samples past the horizon
    _flush_front(RT2)
    return RTn


def _time_order(Wx: np.ndarray, row: int, n: int, m: int, L: int, out: np.ndarray) -> np.ndarray:
    """Signal `row` of `_block_motion`'s Wx at its n samples in time order, written into out."""
    C = Wx.shape[2] // L
    src = Wx[:m, row].reshape(m, L, C)
    full, rest = divmod(n, L * m)
    out[:full * L * m].reshape(full, L, m)[...] = src[:, :, :full].transpose(2, 1, 0)
    if rest:
        out[full * L * m:] = src[:, :, full].T.reshape(-1)[:rest]
    return out


def _sample_after(Wx: np.ndarray, row: int, n: int, m: int, L: int) -> float:
    """Signal `row` of Wx at sample n, one step past the horizon (row m of a block is the sample
    after it)."""
    C = Wx.shape[2] // L
    b, k = divmod(n - 1, m)
    return float(Wx[k + 1, row, (b % L) * C + b // L])


def _flush_front(RT2: np.ndarray) -> None:
    """Zero r (chunk layout RT2[:, c], chunk c in time order) before its first sample with
    |r| >= _TINY (see `simulate`)."""
    for c in range(RT2.shape[1]):
        col = RT2[:, c]
        idx = np.flatnonzero((col >= _TINY) | (col <= -_TINY))
        if idx.size:
            col[:idx[0]] = 0.0
            return
        col[:] = 0.0


@dataclass(frozen=True)
class _Guess:
    """The predecessor's motion in time order, to guess a follower's state at chunk starts (values
    only shorten the numbers the chunked scheme cancels; any guess gives the same result to rounding)."""

    xi: np.ndarray
    v: np.ndarray
    a: np.ndarray
    headway: float

    def states(self, C: int, L: int, m: int) -> np.ndarray:
        """[xi; v; a; u_tail (m)] at the starts k0 = c L m of chunks c < C (one column each):
        commands = the predecessor's acceleration, the state that of a follower at its desired spacing."""
        k0 = np.minimum(np.arange(C) * (L * m), self.xi.size - 1)
        G = np.empty((m + 3, k0.size))
        G[0] = self.xi[k0] - self.headway * self.v[k0]
        G[1] = self.v[k0]
        G[2] = self.a[k0]
        G[3:] = self.a[np.minimum(np.arange(m)[:, None] + np.maximum(k0 - m, 0), self.a.size - 1)]
        return G


@dataclass(frozen=True)
class _BlockGuess:
    """The same guess (`_Guess`) from the predecessor's block motion (`_block_motion`'s Wx, same
    m and L), so a follower need not wait for its predecessor's samples in time order."""

    Wx: np.ndarray
    L: int
    headway: float

    def states(self, C: int, L: int, m: int) -> np.ndarray:
        """As `_Guess.states`; chunk c starts at block c L, Wx column c."""
        Wx = self.Wx
        Cp = Wx.shape[2] // self.L
        if L != self.L or C != Cp or Wx.shape[0] != m + 1:
            raise AssertionError("block guess: the successor's chunking differs from its predecessor's")
        G = np.empty((m + 3, C))
        G[0] = Wx[0, 0, :C] - self.headway * Wx[0, 1, :C]
        G[1] = Wx[0, 1, :C]
        G[2] = Wx[0, 2, :C]
        G[3:, 0] = 0.0
        G[3:, 1:] = Wx[:m, 2, (L - 1) * C:L * C - 1]  # block c L - 1 = (c - 1) L + L - 1
        return G


def _command(r: np.ndarray, zoh: _Zoh, feedback: tuple[float, float, float], m: int,
             limits: tuple[float, float] | None, guess: _Guess | None = None,
             out: np.ndarray | None = None) -> np.ndarray:
    """The command u = clip(r - c . s) of one vehicle over the whole horizon (module notes)."""
    n = r.size
    if limits is None and m >= 1 and guess is not None:
        return _command_chunked(r, zoh, feedback, m, guess, out)
    if limits is not None and m == 0:  # clipped with no delay: step by step (slow path)
        c = np.asarray(feedback, dtype=float)
        phi, gam = zoh.matrices()
        lo, hi = limits
        u = np.empty(n)
        s = np.zeros(3)
        for k in range(n):
            u[k] = min(max(r[k] - c @ s, lo), hi)
            s = phi @ s + gam * u[k]
        if out is not None:
            out[:] = u
            return out
        return u
    # Clipping is applied between blocks, so a clipped vehicle's block is exactly its delay.
    B = m if limits is not None else max(m, BLOCK_TARGET // max(m, 1) * max(m, 1))
    P = _block_map(zoh, feedback, m, B)
    nb = -(-n // B)
    # Row j of W: the commands of block j-1, the state at the start of block j, then r over
    # block j. Row j from column B - m on is exactly the input of block j, and the product
    # writes block j's commands and the next state into row j+1 in place: one NumPy call per block.
    W = np.zeros((nb + 1, B + 3 + B))
    rp = np.zeros((nb + 1) * B)
    rp[:n] = r
    W[:, B + 3:] = rp.reshape(nb + 1, B)
    lo_col = B - m
    if limits is None:
        for j in range(nb):
            np.dot(P, W[j, lo_col:], out=W[j + 1, :B + 3])
    else:
        lo, hi = limits
        for j in range(nb):
            row = W[j + 1]
            np.dot(P, W[j, lo_col:], out=row[:B + 3])
            np.clip(row[:B], lo, hi, out=row[:B])
    u = W[1:, :B].reshape(-1)[:n]
    if out is not None:
        out[:] = u
        return out
    return u


def _feedforward(a_prev: np.ndarray, lag: float, headway: float, kind: str, dt: float) -> np.ndarray:
    """f = F(s) a_{i-1} under ZOH of the sampled a_{i-1} (filter starts at rest)."""
    if kind == "none":
        return np.zeros_like(a_prev)
    if headway == 0.0:  # filtered with h = 0 is F = 1 ("ideal" requires h > 0)
        return a_prev.copy()
    q = math.exp(-dt / headway)
    w = lfilter([0.0, 1.0 - q], [1.0, -q], a_prev)
    if kind == "filtered":
        return w
    k = lag / headway  # (tau s + 1)/(h s + 1) = tau/h + (1 - tau/h)/(h s + 1)
    return k * a_prev + (1.0 - k) * w


# ---------------------------------------------------------------------------------------------
# result
@dataclass(frozen=True)
class VehicleTrace:
    """One vehicle's trajectories: t [s], x [m], v [m/s], a [m/s^2], j [m/s^3], u [m/s^2], gap [m],
    spacing_error [m] (gap and spacing error NaN for a cruise lead, which has no predecessor)."""

    index: int
    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    a: np.ndarray
    j: np.ndarray
    u: np.ndarray
    gap: np.ndarray
    spacing_error: np.ndarray


@dataclass(frozen=True, eq=False)
class ConvoyResponse:
    """Trajectories and per-vehicle summaries of a simulated convoy.

    Arrays are shaped (vehicles, samples), row i-1 holding vehicle i. ``x`` is the front-bumper
    position [m], ``v`` speed [m/s], ``a`` acceleration [m/s^2], ``u`` desired acceleration
    (controller output, after any clipping) [m/s^2], ``j`` jerk [m/s^3] as the forward difference
    (a[k+1] - a[k]) / dt (the mean jerk over each step, exact for the ZOH motion), ``gap`` the
    bumper-to-bumper gap x_{i-1} - x_i - L_{i-1} [m], ``spacing_error`` gap - r - h v [m]. With
    ``store=False`` the trajectory arrays are ``None`` and only ``min_gap``, ``collided`` and
    `summary` are kept. ``lead`` is the desired profile on the simulation grid.
    """

    t: np.ndarray
    lead: VelocityProfile
    platoon: Platoon
    dt: float
    min_gap: np.ndarray
    collided: np.ndarray
    summaries: tuple[dict, ...]
    x: np.ndarray | None = None
    v: np.ndarray | None = None
    a: np.ndarray | None = None
    u: np.ndarray | None = None
    a_next: np.ndarray | None = field(default=None, repr=False)  # a one step past the horizon

    @property
    def n_vehicles(self) -> int:
        """Number of vehicles N (lead not counted)."""
        return self.platoon.n

    @property
    def stored(self) -> bool:
        """True when trajectories are kept."""
        return self.x is not None

    def _need(self) -> None:
        if not self.stored:
            raise ValueError("trajectories were not stored (simulate(..., store=False)); only summary() is available")

    @cached_property
    def j(self) -> np.ndarray:
        """Jerk (a[k+1] - a[k]) / dt [m/s^3], shape (vehicles, samples)."""
        self._need()
        return np.diff(np.concatenate((self.a, self.a_next[:, None]), axis=1), axis=1) / self.dt

    @cached_property
    def gap(self) -> np.ndarray:
        """Bumper-to-bumper gap to the predecessor [m]; NaN for a cruise lead (no predecessor)."""
        self._need()
        return _gaps(self.x, self.lead.x, self.platoon)

    @cached_property
    def spacing_error(self) -> np.ndarray:
        """Spacing error e_i = gap - r - h v of eq. (3) [m]."""
        self._need()
        r = np.array([veh.standstill_gap for veh in self.platoon.vehicles])[:, None]
        h = np.array([c.headway for c in self.platoon.controllers])[:, None]
        return self.gap - r - h * self.v

    def vehicle(self, i: int) -> VehicleTrace:
        """Trajectories of vehicle i, 1 <= i <= N (paper numbering; the lead is ``lead``)."""
        self._need()
        if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not 1 <= i <= self.n_vehicles:
            raise IndexError(f"vehicle: index must be an integer in 1..{self.n_vehicles}, got {i!r}")
        k = int(i) - 1
        return VehicleTrace(index=int(i), t=self.t, x=self.x[k], v=self.v[k], a=self.a[k], j=self.j[k],
                            u=self.u[k], gap=self.gap[k], spacing_error=self.spacing_error[k])

    def summary(self) -> list[dict]:
        """Per-vehicle measures (JSON-ready, units in the keys): see `vehicle_summary`."""
        return [dict(s) for s in self.summaries]

    @property
    def string_amplification(self) -> float:
        """Peak |a| of the last vehicle over that of vehicle 1 [-] (> 1: amplified along the convoy)."""
        first = self.summaries[0]["peak_abs_accel_mps2"]
        last = self.summaries[-1]["peak_abs_accel_mps2"]
        return float(last / first) if first > 0 else math.nan

    # ------------------------------------------------------------------ files
    def columns(self, every: int = 1) -> dict[str, np.ndarray]:
        """Flat named columns with units: time_s, lead_*, then x1_m, v1_mps, ... per vehicle.

        every : int
            Keep every `every`-th sample (1: all).
        """
        self._need()
        if isinstance(every, bool) or not isinstance(every, (int, np.integer)) or every < 1:
            raise ValueError(f"every: must be an integer >= 1, got {every!r}")
        k = slice(None, None, int(every))
        cols = {"time_s": self.t[k], "lead_x_m": self.lead.x[k], "lead_v_mps": self.lead.v[k],
                "lead_a_mps2": self.lead.a[k]}
        for i in range(self.n_vehicles):
            for name, unit in _SIGNALS:
                cols[f"{name}{i + 1}_{unit}"] = getattr(self, name)[i][k]
        return cols

    def to_csv(self, path: str | os.PathLike, every: int = 1) -> None:
        """Write the trajectories as one CSV (columns from `columns`), atomically, 10 significant digits."""
        cols = self.columns(every)
        data = np.column_stack(list(cols.values()))
        lines = [",".join(cols)]
        lines += [",".join(f"{v:.10g}" for v in row) for row in data]
        atomic_write_text(path, "\n".join(lines) + "\n")

    def to_npz(self, path: str | os.PathLike, every: int = 1) -> None:
        """Write the trajectories as an uncompressed NPZ (same names as `columns`), atomically and
        reproducibly (fixed zip timestamps), full precision."""
        cols = self.columns(every)

        def write(out) -> None:
            with zipfile.ZipFile(out, "w", compression=zipfile.ZIP_STORED) as zf:
                for name, arr in cols.items():
                    info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
                    with zf.open(info, "w", force_zip64=True) as fh:
                        np.lib.format.write_array(fh, np.ascontiguousarray(arr, dtype=float), allow_pickle=False)

        atomic_write(path, write)


def _gaps(x: np.ndarray, lead_x: np.ndarray, platoon: Platoon) -> np.ndarray:
    lengths = np.array([veh.length for veh in platoon.vehicles])
    prev = np.vstack((lead_x[None, :], x[:-1]))
    prev_len = np.concatenate(([lengths[0]], lengths[:-1]))[:, None]
    gap = prev - x - prev_len
    if platoon.lead == "cruise":
        gap[0] = np.nan
    return gap


def vehicle_summary(index: int, t: np.ndarray, v: np.ndarray, a: np.ndarray, a_next: float,
                    gap: np.ndarray | None, dt: float, lead_stops: bool) -> dict:
    """Summary measures of one vehicle (keys carry units).

    ``peak_accel_mps2`` / ``peak_decel_mps2`` largest acceleration / deceleration (positive);
    ``peak_abs_accel_mps2``; ``peak_jerk_mps3`` largest |a[k+1] - a[k]| / dt (as
    `profiles.comfort.peak_jerk`); ``peak_jerk_per_ms`` the same in the paper's convention, the
    acceleration change per millisecond [m/s^2 per ms] (= per sample at dt = 1 ms);
    ``rms_jerk_mps3``; ``peak_speed_mps``; ``min_gap_m`` smallest bumper-to-bumper gap (None for a
    cruise lead); ``collided`` gap <= 0 at some sample; ``arrival_time_s`` the time after which
    the vehicle stays below 1 cm/s to the end (None if the lead does not stop or the vehicle is
    still moving at the end of the horizon).
    """
    return _summary(index, t, v, a, a_next, None if gap is None else float(gap.min()), dt, lead_stops)


#: Inputs r before the first sample at least this large [m/s^2] are set to zero (see `simulate`).
_TINY = 1e-200
#: Samples per look when searching backwards for the last moving sample.
_REST_SEARCH = 1 << 14


def _first_above(r: np.ndarray, level: float) -> int:
    """Index of the first sample with |r| >= level (r.size if none), searched from the start."""
    for lo in range(0, r.size, _REST_SEARCH):
        seg = r[lo:lo + _REST_SEARCH]
        idx = np.flatnonzero((seg >= level) | (seg <= -level))
        if idx.size:
            return lo + int(idx[0])
    return r.size


def _last_moving(v: np.ndarray) -> int:
    """Index of the last sample with |v| > REST_SPEED, -1 if none (searched from the end: a
    convoy that stops is at rest over its settling tail)."""
    hi = v.size
    while hi > 0:
        lo = max(0, hi - _REST_SEARCH)
        seg = v[lo:hi]
        idx = np.flatnonzero((seg > REST_SPEED) | (seg < -REST_SPEED))
        if idx.size:
            return lo + int(idx[-1])
        hi = lo
    return -1


def _summary(index: int, t: np.ndarray, v: np.ndarray, a: np.ndarray, a_next: float, min_gap: float | None,
             dt: float, lead_stops: bool, work: _Work | None = None) -> dict:
    da = np.subtract(a[1:], a[:-1], out=None if work is None else work.get("da", (a.size - 1,)))
    last = float(a_next - a[-1])
    pj = max(float(da.max()), -float(da.min()), abs(last)) / dt
    amax, amin = float(a.max()), float(a.min())
    moving = _last_moving(v) if lead_stops else v.size - 1
    if not lead_stops or moving == v.size - 1:
        arrival = None
    else:
        arrival = round(float(t[moving + 1]), 9) if moving >= 0 else 0.0
    return {
        "vehicle": int(index),
        "peak_accel_mps2": max(amax, 0.0),
        "peak_decel_mps2": max(-amin, 0.0),
        "peak_abs_accel_mps2": max(amax, -amin),
        "peak_jerk_mps3": pj,
        "peak_jerk_per_ms": pj * 1e-3,
        "rms_jerk_mps3": math.sqrt((float(np.einsum("i,i->", da, da)) + last * last) / a.size) / dt,
        "peak_speed_mps": float(v.max()),
        "min_gap_m": min_gap,
        "collided": bool(min_gap is not None and min_gap <= 0.0),
        "arrival_time_s": arrival,
    }


# ---------------------------------------------------------------------------------------------
def default_duration(profile: VelocityProfile, platoon: Platoon) -> float:
    """Profile duration plus the settling tail TAIL_BASE + TAIL_PER_VEHICLE * N [s] (module notes);
    no tail for a profile that does not end at rest (a drive-cycle window)."""
    if profile.travel_time is None:
        return profile.duration
    return profile.duration + TAIL_BASE + TAIL_PER_VEHICLE * platoon.n


#: Recent `lead_on_grid` results by (id(profile), dt, duration), each with a weak reference that
#: proves the profile is still the same object (profiles are frozen, so a result stays valid):
#: sweeps simulate one profile many times.
_LEAD_CACHE: dict[tuple[int, float, float], tuple[Any, VelocityProfile]] = {}
_LEAD_CACHE_SIZE = 8


def lead_on_grid(profile: VelocityProfile, dt: float, duration: float) -> VelocityProfile:
    """The desired profile on the grid k dt, 0 <= k dt <= duration, holding its final speed after its end."""
    key = (id(profile), float(dt), float(duration))
    hit = _LEAD_CACHE.get(key)
    if hit is not None and hit[0]() is profile:
        return hit[1]
    lead = _lead_on_grid(profile, dt, duration)
    if len(_LEAD_CACHE) >= _LEAD_CACHE_SIZE:
        _LEAD_CACHE.pop(next(iter(_LEAD_CACHE)))
    try:
        _LEAD_CACHE[key] = (weakref.ref(profile), lead)
    except TypeError:  # not weakly referenceable: not cached
        pass
    return lead


def _lead_on_grid(profile: VelocityProfile, dt: float, duration: float) -> VelocityProfile:
    steps = np.diff(profile.t)
    uniform = bool(np.all(np.abs(steps - steps[0]) <= 1e-9 * max(steps[0], 1e-300) + 1e-12))  # = is_uniform
    if not (uniform and abs(profile.duration / (profile.n_samples - 1) - dt) <= 1e-12 * dt):
        profile = profile.resample(dt)
    n = int(round(duration / dt)) + 1
    t = np.arange(n) * dt
    if n == profile.n_samples and np.array_equal(t, profile.t):
        return profile  # already on the grid (frozen, so shared as it is)
    k = min(n, profile.n_samples)
    x, v, a, j = (np.empty(n) for _ in range(4))
    x[:k], v[:k], a[:k], j[:k] = profile.x[:k], profile.v[:k], profile.a[:k], profile.j[:k]
    if n > k:
        v[k:] = profile.v[-1]
        x[k:] = profile.x[-1] + profile.v[-1] * (t[k:] - profile.t[-1])
        a[k:] = 0.0
        j[k:] = 0.0
    return VelocityProfile(t=t, x=x, v=v, a=a, j=j, name=profile.name, smoothness=profile.smoothness,
                           meta=profile.meta)


def _input_coefficients(veh, ctl, dt: float) -> tuple[float | None, tuple[float, float, float, float]]:
    """(q, (cx, cv, ca, cw)) of a follower's input from its predecessor,
    r = cx xi_{i-1} + cv v_{i-1} + ca a_{i-1} + cw w, with w the ZOH of 1 / (h s + 1) applied to
    a_{i-1} (pole q; None when r needs no filter): kP and kD of eq. (3) and F(s) (`_feedforward`)."""
    if ctl.feedforward == "none":
        return None, (ctl.kp, ctl.kd, 0.0, 0.0)
    if ctl.headway == 0.0:
        return None, (ctl.kp, ctl.kd, 1.0, 0.0)
    q = math.exp(-dt / ctl.headway)
    if ctl.feedforward == "filtered":
        return q, (ctl.kp, ctl.kd, 0.0, 1.0)
    kk = veh.lag / ctl.headway
    return q, (ctl.kp, ctl.kd, kk, 1.0 - kk)


def _successor_input(platoon: Platoon, k: int, dt: float, m: int) -> tuple[float | None, tuple[float, ...]] | None:
    """(q, cr) for vehicle index k (0-based) to get its input r = cr . (xi, v, a, w) from its
    predecessor's block motion (`_block_motion`); None when it does not take the same chunked
    path (no such vehicle, clipped, another delay). w = lfilter of a with pole q (`_feedforward`)."""
    if k >= platoon.n:
        return None
    veh, ctl = platoon.vehicles[k], platoon.controllers[k]
    if veh.saturated or delay_samples(veh.delay, dt, k + 1) != m:
        return None
    q, cr = _input_coefficients(veh, ctl, dt)
    return q, cr if q is not None else cr[:3]


#: Backends of `simulate`: "compiled" (`platoon.recursion`, numba), "numpy" (the block scheme of
#: the module notes) and "auto" (compiled when numba can be imported).
BACKENDS = ("auto", "compiled", "numpy")


def _kernel(backend: str):
    """The compiled per-vehicle recursion for `backend`, or None for the NumPy block scheme."""
    if backend not in BACKENDS:
        raise PlatoonError([("backend", f"must be one of {', '.join(BACKENDS)}, got {backend!r}")])
    if backend == "numpy":
        return None
    from .recursion import compiled

    kernel = compiled()
    if kernel is None and backend == "compiled":
        raise PlatoonError([("backend", "'compiled' needs numba, which cannot be imported or compile here "
                                        "(or NUMBA_DISABLE_JIT is set); install numba or use backend 'numpy'")])
    return kernel


def _contiguous(arr: np.ndarray) -> np.ndarray:
    """arr as the compiled recursion reads it: float64, C-contiguous (copied if not)."""
    if arr.dtype == np.float64 and arr.flags.c_contiguous:
        return arr
    return np.array(arr, dtype=np.float64, order="C")


def _floats(values: tuple) -> tuple[float, ...]:
    """Parameters as Python floats, which the compiled signature takes (validation admits any real
    number type, np.longdouble included)."""
    return tuple(float(v) for v in values)


def simulate(profile: VelocityProfile, platoon: Platoon, dt: float = 1e-3, duration: float | None = None,
             store: bool = True, backend: str = "auto") -> ConvoyResponse:
    """Simulate the convoy following the desired lead profile (module notes).

    Parameters
    ----------
    profile : VelocityProfile
        Desired motion of the lead (resampled to dt if its grid differs).
    platoon : Platoon
        Vehicles, controllers and lead mode.
    dt : float [s]
        Step, > 0; every vehicle's delay must be a whole number of steps.
    duration : float [s], optional
        Simulated horizon, >= the profile's duration; default `default_duration`.
    store : bool
        Keep trajectories (default). False keeps only per-vehicle summaries, min gaps and collision
        flags: memory O(samples) instead of O(vehicles x samples), for sweeps.
    backend : {"auto", "compiled", "numpy"}
        How each vehicle is stepped: "compiled" sample by sample in machine code
        (`platoon.recursion`, needs numba), "numpy" by the block scheme of the module notes,
        "auto" (default) compiled when numba can be imported. Both are the same discrete system;
        they agree to rounding (at most 1.6e-9 m/s^2 over the packaged scenarios, measured), and
        each gives the same result bit for bit from run to run.

    Returns
    -------
    ConvoyResponse

    Raises
    ------
    PlatoonError
        Invalid dt, duration or backend, or a delay that is not a whole number of steps; one line
        per problem.
    """
    probs = []
    if isinstance(dt, bool) or not isinstance(dt, (int, float)) or not math.isfinite(dt) or dt <= 0:
        raise PlatoonError([("dt", f"must be a finite number > 0 s, got {dt!r}")])
    platoon.validate()
    for i, veh in enumerate(platoon.vehicles, start=1):
        try:
            delay_samples(veh.delay, dt, i)
        except PlatoonError as exc:
            probs += exc.problems
    if duration is None:
        duration = default_duration(profile, platoon)
    elif isinstance(duration, bool) or not isinstance(duration, (int, float)) or not math.isfinite(duration):
        probs.append(("duration", f"must be a finite number of seconds, got {duration!r}"))
    elif duration < profile.duration - 1e-9:
        probs.append(("duration", f"must be >= the profile's duration {profile.duration:g} s, got {duration:g} s"))
    if probs:
        raise PlatoonError(probs)
    kernel = _kernel(backend)
    lead = lead_on_grid(profile, dt, float(duration))
    t = lead.t
    n = t.size
    lead_stops = profile.travel_time is not None
    N = platoon.n
    if store:
        X, V, A, U = (np.empty((N, n)) for _ in range(4))
    work = _thread_work()
    pool = _finisher()
    done: list[Future] = []  # vehicle i's finish (`_finish`), in order
    # The predecessor: absolute position x [m] (for the gap), displacement from its start xi
    # [m], speed, acceleration (in time order: wait for its finish before reading), its start
    # x0 and length, and, from the chunked path, its block motion Wx and this vehicle's input RT.
    prev = _Prev(x=lead.x, xi=lead.x - lead.x[0], v=lead.v, a=lead.a, x0=float(lead.x[0]),
                 length=platoon.vehicles[0].length)
    tmp = np.empty(n)
    try:
        for i, (veh, ctl) in enumerate(zip(platoon.vehicles, platoon.controllers)):
            limits = None
            if veh.saturated:
                limits = (-veh.max_decel if veh.max_decel is not None else -np.inf,
                          veh.max_accel if veh.max_accel is not None else np.inf)
            cruise = i == 0 and platoon.lead == "cruise"
            zoh = _Zoh.of(veh.lag, dt)
            m = delay_samples(veh.delay, dt, i + 1)
            chunked = kernel is None and limits is None and m >= 1  # the block scheme's fast path
            succ = _successor_input(platoon, i + 1, dt, m) if chunked else None
            if cruise:
                feedback = (0.0, platoon.cruise_kp, platoon.cruise_kd)
                x0 = prev.x0
            else:
                feedback = (ctl.kp, ctl.kp * ctl.headway + ctl.kd, ctl.kd * ctl.headway)
                x0 = prev.x0 - prev.length - veh.standstill_gap
            headway = 0.0 if cruise else ctl.headway
            slot = i % 2  # scratch of vehicle i - 2 is reused: wait for its finish
            if i >= 2:
                done[i - 2].result()
            outs = ((X[i], V[i], A[i], U[i]) if store else
                    tuple(work.get(f"{name}{slot}", (n,)) for name in ("x", "v", "a")) + (None,))
            job = _FinishJob(index=i + 1, n=n, t=t, dt=float(dt), lead_stops=lead_stops, x0=x0,
                             prev_x=None if cruise else prev.x, prev_length=prev.length, outs=outs)
            if kernel is not None:
                xi = work.get(f"xi{slot}", (n,))
                u = outs[3] if store else work.get(f"u{slot}", (n,))
                if cruise:
                    q, cr = None, (0.0, platoon.cruise_kp, 1.0 + platoon.cruise_kd, 0.0)
                else:
                    q, cr = _input_coefficients(veh, ctl, dt)
                lo, hi = limits if limits is not None else (-math.inf, math.inf)
                a_next = kernel(*(_contiguous(arr) for arr in (prev.xi, prev.v, prev.a)), _floats(cr),
                                _floats(feedback), _floats(zoh.coefficients()), 0.0 if q is None else float(q),
                                m, float(lo), float(hi), _TINY, xi, outs[1], outs[2], u)
                _submit_finish(pool, replace(job, xi=xi, a_next=a_next), done, last=i == N - 1)
                prev = _Prev(x=outs[0], xi=xi, v=outs[1], a=outs[2], x0=x0, length=veh.length)
                continue
            r = None
            if prev.RT is None:  # the input from the predecessor's samples in time order
                if done:
                    done[-1].result()
                pxi = prev.xi if prev.xi is not None else np.subtract(prev.x, prev.x0)
                if cruise:
                    r = np.multiply(prev.v, platoon.cruise_kp)
                    r += np.multiply(prev.a, 1.0 + platoon.cruise_kd, out=tmp)
                else:
                    r = _feedforward(prev.a, veh.lag, ctl.headway, ctl.feedforward, dt)
                    r += np.multiply(pxi, ctl.kp, out=tmp)
                    r += np.multiply(prev.v, ctl.kd, out=tmp)
                # Far down a long convoy the front of the wave is so small that it underflows into
                # subnormal numbers, on which floating point runs ~100x slower: r is set to zero before
                # its first sample above 1e-200 m/s^2 (the front; later samples are left as they are).
                r[:_first_above(r, _TINY)] = 0.0
                guess = _Guess(pxi, prev.v, prev.a, headway)
            else:
                guess = _BlockGuess(prev.Wx, prev.L, headway)
            if chunked:
                q = None if succ is None else succ[0]
                Z = _chunked_blocks(r, zoh, feedback, m, guess, work, q=q, n=n, RT=prev.RT, name=f"Z{slot}")
                del r
                L = Z.shape[0] - 1
                _, nr = _motion_rows(q is not None, succ is not None)
                Wx = work.get(f"Wx{slot}", (m + 1, nr, L * Z.shape[2]))
                RT = _block_motion(zoh, Z, m, Wx, n, work, succ)
                _submit_finish(pool, replace(job, Z=Z, Wx=Wx, m=m, L=L), done, last=i == N - 1)
                prev = _Prev(x=outs[0], xi=None, v=outs[1], a=outs[2], x0=x0, length=veh.length, Wx=Wx, L=L, RT=RT)
            else:  # clipped or without delay: in time order, finished here
                for fut in done:
                    fut.result()
                u = _command(r, zoh, feedback, m, limits, guess, outs[3])
                del r
                xi, v, a_ext = zoh.motion(u, m, n, outs[1])
                done.append(_completed(_finish(replace(job, xi=xi, a=a_ext))))
                prev = _Prev(x=outs[0], xi=xi, v=outs[1], a=outs[2], x0=x0, length=veh.length)
    finally:  # a failed run leaves no job behind that could still write scratch the next run reuses
        wait(done)
    results = [fut.result() for fut in done]
    summaries = tuple(res[0] for res in results)
    min_gap = np.array([np.inf if res[1] is None else res[1] for res in results])
    kw = dict(x=X, v=V, a=A, u=U, a_next=np.array([res[2] for res in results])) if store else {}
    return ConvoyResponse(t=t, lead=lead, platoon=platoon, dt=float(dt), min_gap=min_gap,
                          collided=min_gap <= 0.0, summaries=summaries, **kw)


def _submit_finish(pool, job: "_FinishJob", done: list[Future], last: bool) -> None:
    """Append job's finish (`_finish`) on the worker to done; the last vehicle's finish is all
    that is left, so it is split between the threads."""
    if last and not isinstance(pool, _Inline):
        position = pool.submit(_finish_position, job)
        done.append(position)  # waited for by simulate's finally clause whatever happens next
        done[-1] = _completed(_finish_motion(job, position))
    else:
        done.append(pool.submit(_finish, job))


@dataclass(frozen=True)
class _Prev:
    """What a vehicle needs of its predecessor (see `simulate`)."""

    x: np.ndarray
    xi: np.ndarray | None
    v: np.ndarray
    a: np.ndarray
    x0: float
    length: float
    Wx: np.ndarray | None = None
    L: int = 0
    RT: np.ndarray | None = None


@dataclass(frozen=True)
class _FinishJob:
    """One vehicle's samples in time order, gap and summary (`_finish`): from its block motion Wx
    and recursion Z (chunked path), or from its time-order xi and a (with the sample after the
    horizon, a[n]) and outs already holding v and u, or (compiled recursion) from xi, with outs
    already holding v, a and u and a_next the sample after the horizon."""

    index: int
    n: int
    t: np.ndarray
    dt: float
    lead_stops: bool
    x0: float
    prev_x: np.ndarray | None  # the predecessor's absolute position; None for a cruise lead
    prev_length: float
    outs: tuple  # (x, v, a, u or None) to fill; x absolute [m]
    Z: np.ndarray | None = None
    Wx: np.ndarray | None = None
    m: int = 0
    L: int = 0
    xi: np.ndarray | None = None
    a: np.ndarray | None = None
    a_next: float | None = None  # with outs already holding v and a (compiled recursion)


def _finish(job: _FinishJob) -> tuple[dict, float | None, float]:
    """(summary, min gap [m] or None, a one sample past the horizon [m/s^2]) of one vehicle,
    filling job.outs. Reads only its own arrays and its predecessor's x (finished before it)."""
    gap_min = _finish_position(job)
    return _finish_motion(job, gap_min)


def _finish_position(job: _FinishJob) -> float | None:
    """x in time order (job.outs[0], absolute [m]) and the min gap to the predecessor [m]."""
    n, x = job.n, job.outs[0]
    if job.Wx is not None:
        _time_order(job.Wx, 0, n, job.m, job.L, x)
        x += job.x0
    else:
        np.add(job.xi, job.x0, out=x)
    if job.prev_x is None:
        return None
    # gap = x_{i-1} - x_i - L_{i-1}
    return float(np.subtract(job.prev_x, x, out=_thread_work().get("gap", (n,))).min()) - job.prev_length


def _finish_motion(job: _FinishJob, gap_min: "float | None | Future") -> tuple[dict, float | None, float]:
    """v, a, u in time order (job.outs[1:]) and the summary; gap_min may be the pending result
    of `_finish_position` on another thread (waited for only when the summary needs it)."""
    n = job.n
    _, v, a, u = job.outs
    if job.Wx is not None:
        if u is not None:
            _commands_of(job.Z, n, u, job.m)
        _time_order(job.Wx, 1, n, job.m, job.L, v)
        _time_order(job.Wx, 2, n, job.m, job.L, a)
        a_next = _sample_after(job.Wx, 2, n, job.m, job.L)
    elif job.a is not None:  # a from `_Zoh.motion`, with the sample after the horizon
        a[:] = job.a[:n]
        a_next = float(job.a[n])
    else:
        a_next = job.a_next
    if isinstance(gap_min, Future):
        gap_min = gap_min.result()
    return _summary(job.index, job.t, v, a, a_next, gap_min, job.dt, job.lead_stops, _thread_work()), gap_min, a_next


def _completed(value: Any) -> Future:
    fut: Future = Future()
    fut.set_result(value)
    return fut


class _Inline:
    """An executor that runs each job at once (one CPU)."""

    @staticmethod
    def submit(fn, *args) -> Future:
        fut: Future = Future()
        try:
            fut.set_result(fn(*args))
        except BaseException as exc:  # re-raised by result(), as a worker's would be
            fut.set_exception(exc)
        return fut


class _Worker:
    """One daemon thread running jobs in the order they are submitted (`_finisher`). Not a
    ThreadPoolExecutor: that refuses work once the interpreter has begun shutting down (a sweep
    in a background thread that outlives the main one, or an atexit handler), while a daemon
    thread serves until the end."""

    def __init__(self) -> None:
        self._jobs: queue.SimpleQueue = queue.SimpleQueue()
        threading.Thread(target=self._run, name="platoon-finish", daemon=True).start()

    def _run(self) -> None:
        while True:
            fut, fn, args = self._jobs.get()
            try:
                fut.set_result(fn(*args))
            except BaseException as exc:  # re-raised by result() in the submitting thread
                fut.set_exception(exc)

    def submit(self, fn, *args) -> Future:
        fut: Future = Future()
        fut.set_running_or_notify_cancel()
        self._jobs.put((fut, fn, args))
        return fut


def _cpu_budget() -> int:
    """CPUs this process may use: its affinity, capped by a cgroup CPU quota (containers)."""
    try:
        n = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        n = os.cpu_count() or 1
    quota = _cgroup_cpus()
    return max(1, n if quota is None else min(n, quota))


def _cgroup_cpus() -> int | None:
    """Whole CPUs of this cgroup's quota, None without one (cgroup v2, then v1)."""
    try:
        with open("/sys/fs/cgroup/cpu.max") as fh:
            quota, period = fh.read().split()[:2]
    except (OSError, ValueError):
        try:
            with open("/sys/fs/cgroup/cpu/cpu.cfs_quota_us") as fq, open("/sys/fs/cgroup/cpu/cpu.cfs_period_us") as fp:
                quota, period = fq.read().strip(), fp.read().strip()
        except OSError:
            return None
    try:
        return None if quota in ("max", "-1") else max(1, int(quota) // int(period))
    except ValueError:
        return None


_POOL: "_Worker | _Inline | None" = None
_POOL_LOCK = threading.Lock()


def _reset_after_fork() -> None:
    """In a forked child: the parent's worker thread does not exist there, and the lock may have
    been held by a thread of the parent at the fork."""
    global _POOL, _POOL_LOCK
    _POOL = None
    _POOL_LOCK = threading.Lock()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_reset_after_fork)

#: Environment variable: "1" runs a simulation on one thread (for many simulations run in
#: parallel processes, which the worker thread would oversubscribe); unset or "2", two threads.
THREADS_ENV = "PLATOON_THREADS"


def _finisher():
    """The worker for `_finish` (vehicle i's absolute position, gap and summary, and in the block
    scheme its copies into time order, all releasing the GIL) while vehicle i + 1 is stepped: the two share no array that either
    writes (`simulate` double-buffers the scratch). One per process, started on first use;
    inline with one CPU or PLATOON_THREADS=1."""
    global _POOL
    setting = os.environ.get(THREADS_ENV, "").strip()
    if setting not in ("", "1", "2"):
        raise PlatoonError([(THREADS_ENV, f"environment variable must be 1 or 2 (threads), got {setting!r}")])
    if setting == "1":
        return _Inline()
    with _POOL_LOCK:
        if _POOL is None:
            _POOL = _Worker() if _cpu_budget() > 1 else _Inline()
        return _POOL


__all__ = ["simulate", "ConvoyResponse", "VehicleTrace", "vehicle_summary", "default_duration", "lead_on_grid",
           "delay_samples", "REST_SPEED", "THREADS_ENV", "TAIL_BASE", "TAIL_PER_VEHICLE"]
