"""A primal-dual interior point for the VDV surrogate on a fixed mesh, on its banded KKT system.

Problem (`profiles.ocp.VdvTranscription`, the same variables and rows): stage k = 0..N holds
w_k = (x_k [m], v_k [m/s], a_k [m/s^2], z1_k [m s], z2_k [m], u_k [m/s^3]) (u_N is a dummy,
fixed at 0), with

* dynamics: (x, v, a, z1, z2)_{k+1} = Phi_k w_k, the exact flow of the triple integrator and of
  the 1 Hz high-pass filter's states over interval k (`profiles.kinematics.flow`,
  `profiles.ocp._filter_maps`);
* rest to rest: x_0 = v_0 = a_0 = z1_0 = z2_0 = 0, x_N = D, v_N = a_N = 0;
* bounds: 0 <= v_k <= max_speed and -max_decel <= a_k <= max_accel at the inner nodes, the
  Bernstein mid-interval speed 0 <= v_k + a_k h_k / 2 <= max_speed, and |u_k| <= max_jerk if
  given. (The first and last intervals' Bernstein speeds are identically 0 under the rest
  conditions, so they are left out: an inequality with no interior has no barrier.)
* objective: scale x sum_k c_k (r_k . w_k)^4 over the Simpson points (nodes, weights
  (h_{k-1} + h_k) / 6, and mid-intervals, 4 h_k / 6), r_k the filter's output row.

Every row touches one stage, every dynamics row two neighbours, and the objective is separable
by stage, so with the unknowns ordered stage by stage (the multipliers of stage k's dynamics
between w_k and w_{k+1}) the Newton (KKT) matrix of the interior point is banded with 10
sub- and super-diagonals: LAPACK's banded LU (dgbtrf, partial pivoting: the matrix is
indefinite) factors it in O(N), ~0.3 ms for N = 200, once per iteration for both of Mehrotra's
solves. Per iteration the work is that factorisation and a few dozen vectorised numpy operations
on arrays of ~2000 numbers; IPOPT spends ~9 ms an iteration on the same problem (measured), most
of it outside the linear algebra.

Method: Mehrotra's predictor-corrector on the primal-dual equations of the barrier problem
(Nocedal & Wright, "Numerical Optimization", 2nd ed., 2006, sec. 14.2 and 19.3), infeasible
start (the slacks of the bounds are variables), one step length for primal and dual (the
objective's gradient changes with the primal step), a fraction-to-boundary rule of 0.995 and a
backtracking on the norm of the residuals when the quartic makes a full step worse. Variables
and rows are scaled to order one. The answer is not trusted here: `profiles.ocp` verifies it
against CasADi's derivatives of the declared problem (`profiles.qp.residuals`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

#: Variables per stage: x, v, a, z1, z2, u.
NV = 6
#: Dynamics rows per stage (x, v, a, z1, z2).
ND = 5
#: Sub- and super-diagonals of the KKT matrix in the stage ordering (module notes).
KL = KU = 10
#: Stopping tolerances (scaled problem): primal and dual residuals, and the complementarity
#: sum(s z) relative to the objective (bounds the objective's distance to the optimum).
PRIMAL_TOL = 1e-9
DUAL_TOL = 1e-9
GAP_REL_TOL = 1e-10
#: Fraction to the boundary.
TAU = 0.995
#: Least slack of the start, and its complementarity relative to the gradient's size.
START_FLOOR = 1e-3
START_MU = 1e-4
DEBUG = False


@dataclass(frozen=True, eq=False)
class IPMResult:
    """The interior point's answer, in physical units and the transcription's conventions.

    ``w`` (N + 1, 6) stage variables; ``lam_dyn`` (N, 5) dynamics multipliers, ``lam_init`` (5),
    ``lam_end`` (3: x_N, v_N, a_N); ``mult`` (N + 1, 4) the bound multipliers of the v, a,
    Bernstein and u rows (positive where the upper bound is active), all for the objective
    scale x surrogate; ``iterations``; ``converged``; ``objective`` the scaled surrogate.
    """

    w: np.ndarray
    lam_dyn: np.ndarray
    lam_init: np.ndarray
    lam_end: np.ndarray
    mult: np.ndarray
    iterations: int
    converged: bool
    objective: float


class _Structure:
    """Index maps of the KKT matrix's band storage on N intervals (built once per N)."""

    def __init__(self, n: int):
        self.n = n
        self.size = ND + (NV + ND) * n + NV + 4  # lam_init, (w_k, lam_k) k < N, w_N, lam_end (x, v, a, u)
        self.off = ND + (NV + ND) * np.arange(n + 1)  # first index of w_k
        ldab = 2 * KL + KU + 1
        self.ldab = ldab

        def flat(rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
            # LAPACK's dgbtrf band storage, transposed (`band_lu`): ab[j, KL + KU + i - j] = K[i, j]
            d = KL + KU + rows - cols
            assert np.all((d >= KL) & (d < ldab)), "outside the band"
            return cols * ldab + d

        i6 = np.arange(NV)
        # stage blocks (w_k, w_k), (N + 1) x 36
        r = self.off[:, None, None] + i6[None, :, None]
        c = self.off[:, None, None] + i6[None, None, :]
        self.block = flat(np.broadcast_to(r, (n + 1, NV, NV)).ravel(), np.broadcast_to(c, (n + 1, NV, NV)).ravel())
        # dynamics: rows lam_k (off_k + 6 + i), columns w_k (-Phi_k) and w_{k+1}[:5] (identity)
        lam = self.off[:-1, None] + NV + np.arange(ND)[None, :]  # (N, 5)
        self.lam = lam
        rr = np.broadcast_to(lam[:, :, None], (n, ND, NV))
        cc = np.broadcast_to(self.off[:-1, None, None] + i6[None, None, :], (n, ND, NV))
        self.phi = flat(rr.ravel(), cc.ravel())
        self.phi_t = flat(cc.ravel(), rr.ravel())
        nxt = self.off[1:, None] + np.arange(ND)[None, :]
        self.eye_dyn = np.concatenate([flat(lam.ravel(), nxt.ravel()), flat(nxt.ravel(), lam.ravel())])
        # rest conditions: lam_init (0..4) on w_0[:5]; lam_end on w_N[0, 1, 2, 5]
        self.lam_init = np.arange(ND)
        self.lam_end = self.off[-1] + NV + np.arange(4)
        w0 = self.off[0] + np.arange(ND)
        wn = self.off[-1] + np.array([0, 1, 2, 5])
        self.eye_rest = np.concatenate([flat(self.lam_init, w0), flat(w0, self.lam_init),
                                        flat(self.lam_end, wn), flat(wn, self.lam_end)])
        self.multipliers = np.concatenate([self.lam_init, lam.ravel(), self.lam_end])
        self.w_index = (self.off[:, None] + i6[None, :]).ravel()


def band_lu(ab, kl, ku, ipiv):
    """In-place LU with partial pivoting of a banded matrix (numba kernel): LAPACK's dgbtrf band
    storage transposed, element (i, j) at ab[j, kl + ku + i - j] (each column contiguous), the
    first kl of a column's slots for the fill-in. The algorithm of LAPACK's unblocked dgbtf2,
    the same pivots; returns 0, or j + 1 for a zero pivot in column j (as LAPACK's info).
    `ipiv` (n) receives the 0-based pivot rows."""
    n = ab.shape[0]
    kv = ku + kl
    ju = 0
    for j in range(n):
        km = min(kl, n - 1 - j)
        jp = 0
        best = abs(ab[j, kv])
        for r in range(1, km + 1):
            v = abs(ab[j, kv + r])
            if v > best:
                best, jp = v, r
        ipiv[j] = j + jp
        if best == 0.0:
            return j + 1
        ju = max(ju, min(j + ku + jp, n - 1))
        if jp != 0:
            for c in range(j, ju + 1):
                t = ab[c, kv + jp + j - c]
                ab[c, kv + jp + j - c] = ab[c, kv + j - c]
                ab[c, kv + j - c] = t
        piv = ab[j, kv]
        for r in range(1, km + 1):
            ab[j, kv + r] /= piv
        for c in range(j + 1, ju + 1):
            u = ab[c, kv + j - c]
            if u != 0.0:
                for r in range(1, km + 1):
                    ab[c, kv + r + j - c] -= ab[j, kv + r] * u
    return 0


def band_solve(ab, kl, ku, ipiv, b):
    """Solve in place with `band_lu`'s factors (numba kernel; LAPACK's dgbtrs, no transpose)."""
    n = ab.shape[0]
    kv = ku + kl
    for j in range(n):
        km = min(kl, n - 1 - j)
        p = ipiv[j]
        if p != j:
            t = b[p]
            b[p] = b[j]
            b[j] = t
        bj = b[j]
        for r in range(1, km + 1):
            b[j + r] -= ab[j, kv + r] * bj
    for j in range(n - 1, -1, -1):
        b[j] /= ab[j, kv]
        bj = b[j]
        for i in range(max(0, j - kv), j):
            b[i] -= ab[j, kv + i - j] * bj


@functools.lru_cache(maxsize=1)
def _band_kernels():
    """(`band_lu`, `band_solve`) compiled by numba (`profiles._jit.jit_kernel`), or None: LAPACK then."""
    from ._jit import jit_kernel

    def sig_lu(types):
        return types.int64(types.Array(types.float64, 2, "C"), types.int64, types.int64,
                           types.Array(types.int64, 1, "C"))

    def sig_solve(types):
        return types.void(types.Array(types.float64, 2, "C", readonly=True), types.int64, types.int64,
                          types.Array(types.int64, 1, "C", readonly=True), types.Array(types.float64, 1, "C"))

    lu, solve = jit_kernel(band_lu, sig_lu)[0], jit_kernel(band_solve, sig_solve)[0]
    return None if lu is None or solve is None else (lu, solve)


class _BandLU:
    """The factors of a banded matrix (`band_lu`, or LAPACK's dgbtrf without numba) and their solve."""

    def __init__(self, ab: np.ndarray):
        kernels = _band_kernels()
        self._k = kernels
        if kernels is not None:
            self.ipiv = np.empty(ab.shape[0], dtype=np.int64)
            self.ab = ab
            self.info = int(kernels[0](ab, KL, KU, self.ipiv))
        else:
            from scipy.linalg import lapack

            self.ab, self.ipiv, self.info = lapack.dgbtrf(ab.T, KL, KU, overwrite_ab=1)  # ab.T: Fortran order

    def solve(self, b: np.ndarray) -> np.ndarray:
        if self._k is not None:
            x = np.array(b, dtype=float)
            self._k[1](self.ab, KL, KU, self.ipiv, x)
            return x
        from scipy.linalg import lapack

        return lapack.dgbtrs(self.ab, KL, KU, b[:, None], self.ipiv)[0][:, 0]


_STRUCTURES: dict[int, _Structure] = {}


def _structure(n: int) -> _Structure:
    if n not in _STRUCTURES:
        _STRUCTURES[n] = _Structure(n)
    return _STRUCTURES[n]


class VdvProblem:
    """The surrogate problem of the module notes on one mesh, scaled, ready for `solve`.

    Parameters
    ----------
    h : array (N) [s]
        Interval lengths.
    maps : array (N, 2, 2, 4)
        `profiles.ocp._filter_maps` of h.
    distance : float [m]
    max_speed, max_accel, max_decel : float [m/s, m/s^2, m/s^2]
    max_jerk : float or None [m/s^3]
    omega, zeta : float [rad/s, -]
        The high-pass filter's natural frequency and damping.
    """

    def __init__(self, h: np.ndarray, maps: np.ndarray, distance: float, max_speed: float, max_accel: float,
                 max_decel: float, max_jerk: float | None, omega: float, zeta: float):
        h = np.asarray(h, dtype=float)
        n = self.n = h.size
        self.st = _structure(n)
        self.h = h
        T = float(np.sum(h))
        # variable scales: the sizes the motion's states reach
        self.sc = np.array([distance, max_speed, max_accel, max_accel / omega**2, max_accel / omega,
                            max_accel * n / T])
        sc = self.sc
        # dynamics Phi_k (N, 5, 6) in physical units, then scaled: rows / sc[:5], columns * sc
        phi = np.zeros((n, ND, NV))
        phi[:, 0, 0] = 1.0
        phi[:, 0, 1] = h
        phi[:, 0, 2] = h**2 / 2
        phi[:, 0, 5] = h**3 / 6
        phi[:, 1, 1] = 1.0
        phi[:, 1, 2] = h
        phi[:, 1, 5] = h**2 / 2
        phi[:, 2, 2] = 1.0
        phi[:, 2, 5] = h
        full = maps[:, 1]  # z at tau = h: rows z1, z2; columns z1, z2, a, u
        phi[:, 3:5, 3] = full[:, :, 0]
        phi[:, 3:5, 4] = full[:, :, 1]
        phi[:, 3:5, 2] = full[:, :, 2]
        phi[:, 3:5, 5] = full[:, :, 3]
        self.phi = phi / sc[None, :ND, None] * sc[None, None, :]
        # objective rows (N + 1, 2, 6): node output and mid-interval output, scaled by sc
        w2, c1 = omega**2, 2 * zeta * omega
        rows = np.zeros((n + 1, 2, NV))
        rows[:, 0, 2], rows[:, 0, 3], rows[:, 0, 4] = 1.0, -w2, -c1
        half = maps[:, 0]
        out = lambda col: -w2 * half[:, 0, col] - c1 * half[:, 1, col]  # noqa: E731
        rows[:n, 1, 2] = 1.0 + out(2)
        rows[:n, 1, 3] = out(0)
        rows[:n, 1, 4] = out(1)
        rows[:n, 1, 5] = h / 2 + out(3)
        self.rows = rows * sc[None, None, :]
        hp = np.concatenate(([0.0], h, [0.0]))
        self.weights = np.stack([(hp[:-1] + hp[1:]) / 6, np.concatenate([4 * h / 6, [0.0]])], axis=1)  # (N + 1, 2)
        # bound rows (N + 1, 4, 6): v, a, Bernstein, u, each divided by its range
        g = np.zeros((n + 1, 4, NV))
        g[:, 0, 1] = 1.0 / max_speed
        g[:, 1, 2] = 1.0 / max(max_accel, max_decel)
        g[:n, 2, 1] = 1.0 / max_speed
        g[:n, 2, 2] = h / 2 / max_speed
        jr = 1.0 if max_jerk is None else max_jerk
        g[:, 3, 5] = 1.0 / jr
        self.gscale = np.array([max_speed, max(max_accel, max_decel), max_speed, jr])
        self.g = g * sc[None, None, :]
        lo = np.empty((n + 1, 4))
        hi = np.empty((n + 1, 4))
        lo[:, 0], hi[:, 0] = 0.0, 1.0
        lo[:, 1], hi[:, 1] = -max_decel / self.gscale[1], max_accel / self.gscale[1]
        lo[:, 2], hi[:, 2] = 0.0, 1.0
        lo[:, 3], hi[:, 3] = -1.0, 1.0
        on = np.ones((n + 1, 4), dtype=bool)
        on[[0, n], 0] = on[[0, n], 1] = False  # node speed and acceleration fixed at the ends
        on[[0, n - 1, n], 2] = False  # Bernstein speed identically 0 on the first and last intervals
        on[:, 3] = max_jerk is not None
        on[n, 3] = False  # the dummy u_N
        self.on = on
        self.lo, self.hi = np.where(on, lo, 0.0), np.where(on, hi, 0.0)
        self.end = np.array([distance / sc[0], 0.0, 0.0, 0.0])  # x_N, v_N, a_N, u_N (scaled)
        self.m = int(2 * on.sum())
        self._rows_t = np.ascontiguousarray(self.rows.transpose(0, 2, 1))
        self._g_t = np.ascontiguousarray(self.g.transpose(0, 2, 1))

    # ---------------------------------------------------------------- pieces of the equations
    def outputs(self, w: np.ndarray) -> np.ndarray:
        """(N + 1, 2) filter outputs at the Simpson points [m/s^2]."""
        return np.einsum("kqi,ki->kq", self.rows, w)

    def objective(self, w: np.ndarray) -> float:
        """The unscaled surrogate sum c y^4 [m^4/s^7] at scaled stage variables w (N + 1, 6)."""
        y2 = np.square(self.outputs(w))
        return float(np.sum(self.weights * y2 * y2))

    def _eq_residual(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        dyn = w[1:, :ND] - np.einsum("kij,kj->ki", self.phi, w[:-1])
        return w[0, :ND].copy(), dyn, w[-1, [0, 1, 2, 5]] - self.end

    def _et_lambda(self, li: np.ndarray, ld: np.ndarray, le: np.ndarray) -> np.ndarray:
        """E' lambda as (N + 1, 6)."""
        out = np.zeros((self.n + 1, NV))
        out[0, :ND] += li
        out[1:, :ND] += ld
        out[:-1] -= np.einsum("kij,ki->kj", self.phi, ld)
        out[-1, [0, 1, 2, 5]] += le
        return out

    def solve(self, w0: np.ndarray, scale: float, max_iter: int = 200) -> IPMResult:
        """Minimise scale x surrogate from the physical stage variables w0 (N + 1, 6)."""
        st, n = self.st, self.n
        on = self.on
        w = np.asarray(w0, dtype=float) / self.sc[None, :]
        c = self.weights * scale
        gv = np.einsum("kri,ki->kr", self.g, w)
        # slacks from the start, kept off zero (the start may sit on a bound: the jerk QP's optimum)
        floor = START_FLOOR
        sl = np.where(on, np.maximum(gv - self.lo, floor), 1.0)
        su = np.where(on, np.maximum(self.hi - gv, floor), 1.0)
        y = self.outputs(w)
        grad_scale = max(float(np.max(np.abs(4 * c * y**3)[:, :, None] * np.abs(self.rows))), 1e-12)
        mu0 = max(START_MU * grad_scale, 1e-8)
        zl = np.where(on, mu0 / sl, 0.0)
        zu = np.where(on, mu0 / su, 0.0)
        li, ld, le = np.zeros(ND), np.zeros((n, ND)), np.zeros(4)
        onf = on.astype(float)
        base = np.zeros((st.size, st.ldab))
        flat_base = base.ravel()
        flat_base[st.eye_dyn] = 1.0
        flat_base[st.eye_rest] = 1.0
        flat_base[st.phi] = -self.phi.ravel()
        flat_base[st.phi_t] = -self.phi.ravel()
        reg = 1e-12  # primal regularisation (x and z have no curvature of their own)
        it, converged = 0, False

        def residuals(w, li, ld, le, sl, su, zl, zu):
            y = self.outputs(w)
            gradq = 4 * c * y**3  # d f / d y
            grad = np.einsum("kq,kqi->ki", gradq, self.rows)
            gv = np.einsum("kri,ki->kr", self.g, w)
            rd = grad + self._et_lambda(li, ld, le) - np.einsum("kr,kri->ki", zl - zu, self.g)
            ri, rdyn, rend = self._eq_residual(w)
            rl = np.where(on, gv - self.lo - sl, 0.0)
            ru = np.where(on, self.hi - gv - su, 0.0)
            return y, grad, rd, ri, rdyn, rend, rl, ru

        def norm(*parts) -> float:
            return max(float(np.max(np.abs(p), initial=0.0)) for p in parts)

        y, grad, rd, ri, rdyn, rend, rl, ru = residuals(w, li, ld, le, sl, su, zl, zu)
        for it in range(1, max_iter + 1):
            gap = float(np.sum(sl * zl * onf + su * zu * onf))
            f = float(np.sum(c * np.square(np.square(y))))
            pres = norm(ri, rdyn, rend, rl, ru)
            dres = norm(rd) / (1.0 + norm(grad))
            if pres <= PRIMAL_TOL and dres <= DUAL_TOL and gap <= GAP_REL_TOL * max(f, 1e-300):
                converged = True
                it -= 1
                break
            mu = gap / self.m
            if DEBUG:
                print(it, f"f={f:.6e} pres={pres:.2e} dres={dres:.2e} gap={gap:.2e}")
            # KKT matrix: stage blocks H_k + G_k' W_k G_k (+ reg), the constant rows in `base`
            hq = 12 * c * y**2
            W = (zl / sl + zu / su) * onf
            blocks = (self._rows_t * hq[:, None, :]) @ self.rows + (self._g_t * W[:, None, :]) @ self.g
            blocks[:, np.arange(NV), np.arange(NV)] += reg
            ab = base.copy()
            ab.ravel()[st.block] = blocks.ravel()
            lu = _BandLU(ab)
            if lu.info != 0:
                break

            def direction(rcl, rcu):
                rhs_w = -rd - np.einsum("kr,kri->ki", ((rcl + zl * rl) / sl - (rcu + zu * ru) / su) * onf, self.g)
                rhs = np.empty(st.size)
                rhs[st.w_index] = rhs_w.ravel()
                rhs[st.multipliers] = -np.concatenate([ri, rdyn.ravel(), rend])
                sol = lu.solve(rhs)
                dw = sol[st.w_index].reshape(n + 1, NV)
                dli, dld, dle = sol[st.lam_init], sol[st.lam.ravel()].reshape(n, ND), sol[st.lam_end]
                dg = np.einsum("kri,ki->kr", self.g, dw)
                dsl = (dg + rl) * onf
                dsu = (-dg + ru) * onf
                dzl = -(rcl + zl * dsl) / sl * onf
                dzu = -(rcu + zu * dsu) / su * onf
                return dw, dli, dld, dle, dsl, dsu, dzl, dzu

            def max_step(v, dv):
                neg = dv < 0
                return min(1.0, float(np.min(-v[neg] / dv[neg], initial=np.inf)))

            # predictor (affine scaling)
            d_aff = direction(sl * zl * onf, su * zu * onf)
            a_p = min(max_step(sl, d_aff[4]), max_step(su, d_aff[5]))
            a_d = min(max_step(zl, d_aff[6]), max_step(zu, d_aff[7]))
            gap_aff = float(np.sum(((sl + a_p * d_aff[4]) * (zl + a_d * d_aff[6])
                                    + (su + a_p * d_aff[5]) * (zu + a_d * d_aff[7])) * onf))
            sigma = min(1.0, (gap_aff / max(gap, 1e-300)) ** 3)
            # corrector with centring; the target kept above a tenth of the complementarity the
            # stopping test asks for: beyond it the multipliers over slacks only grow, and with
            # them the KKT matrix's condition, without bringing the optimum nearer
            target = max(sigma * mu, 0.1 * GAP_REL_TOL * f / self.m)
            rcl = (sl * zl + d_aff[4] * d_aff[6] - target) * onf
            rcu = (su * zu + d_aff[5] * d_aff[7] - target) * onf
            dw, dli, dld, dle, dsl, dsu, dzl, dzu = direction(rcl, rcu)
            alpha = TAU * min(max_step(sl, dsl), max_step(su, dsu), max_step(zl, dzl), max_step(zu, dzu))
            alpha = min(alpha, 1.0)
            old = max(pres, norm(rd))
            for _ in range(8):  # backtrack when the quartic makes the step worse
                cand = (w + alpha * dw, li + alpha * dli, ld + alpha * dld, le + alpha * dle, sl + alpha * dsl,
                        su + alpha * dsu, zl + alpha * dzl, zu + alpha * dzu)
                res = residuals(*cand)
                if max(norm(*res[3:]), norm(res[2])) <= (1 - 1e-4 * alpha) * old or old == 0.0:
                    break
                if max(norm(*res[3:]), norm(res[2])) <= old * 10 and alpha < 1e-3:
                    break
                alpha *= 0.5
            w, li, ld, le, sl, su, zl, zu = cand
            sl, su = np.where(on, sl, 1.0), np.where(on, su, 1.0)
            y, grad, rd, ri, rdyn, rend, rl, ru = res
        # physical units: multipliers of rows scaled by 1/rowscale are lambda / rowscale
        wp = w * self.sc[None, :]
        mult = (zu - zl) * onf / self.gscale[None, :]
        # the bound rows are scaled by 1/range and the variables by sc: a row's multiplier in
        # physical units is (zu - zl) / range; dynamics and rest rows are divided by sc of their state
        return IPMResult(wp, ld / self.sc[None, :ND], li / self.sc[:ND], le[:3] / self.sc[:3], mult, it, converged,
                         float(np.sum(c * np.square(np.square(self.outputs(w))))))


__all__ = ["VdvProblem", "IPMResult"]
