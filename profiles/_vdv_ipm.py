"""A primal-dual interior point for the VDV surrogate on a fixed mesh, on its banded KKT system.

Problem (`profiles.vdv_ocp.VdvTranscription`, the same variables and rows): stage k = 0..N holds
w_k = (x_k [m], v_k [m/s], a_k [m/s^2], z1_k [m s], z2_k [m], u_k [m/s^3]) (u_N is a dummy,
fixed at 0), with

* dynamics: (x, v, a, z1, z2)_{k+1} = Phi_k w_k, the exact flow of the triple integrator and of
  the 1 Hz high-pass filter's states over interval k (`profiles.kinematics.flow`,
  `profiles.vdv_ocp._filter_maps`);
* rest to rest: x_0 = v_0 = a_0 = z1_0 = z2_0 = 0, x_N = D, v_N = a_N = 0;
* bounds: 0 <= v_k <= max_speed and -max_decel <= a_k <= max_accel at the inner nodes, the
  Bernstein mid-interval speed 0 <= v_k + a_k h_k / 2 <= max_speed, and |u_k| <= max_jerk if
  given. (The first and last intervals' Bernstein speeds are identically 0 under the rest
  conditions, so they are left out: an inequality with no interior has no barrier.)
* objective: scale x sum_k c_k (r_k . w_k)^4 over the Simpson points (nodes, weights
  (h_{k-1} + h_k) / 6, and mid-intervals, 4 h_k / 6), r_k the filter's output row.

Every row touches one stage, every dynamics row two neighbours, and the objective is separable
by stage: the Newton (KKT) system of the interior point is that of a linear-quadratic control
problem with state (x, v, a, z1, z2) and the scalar control u. It is solved by the Riccati
recursion over the stages (`profiles._vdv_kkt.riccati_steps`; Rao, Wright & Rawlings, "Application of
interior-point methods to model predictive control", JOTA 99 (1998)), O(N) with 5 x 5 blocks
and no matrix factorisation at all (the control is scalar): ~0.2 ms for N = 200, compiled. Should
a control's curvature not be positive, the whole matrix, with the unknowns ordered stage by stage
(10 sub- and super-diagonals), is factored by a banded LU with partial pivoting instead
(`profiles._vdv_kkt.band_lu`, LAPACK's dgbtf2; ~1 ms). The residuals and the pieces of each step are compiled
kernels too (`kkt_residuals` ...; numpy forms without numba), so an iteration costs ~1 ms where
IPOPT spent ~9 ms on the same problem (measured), most of it outside the linear algebra.

Method: Mehrotra's predictor-corrector on the primal-dual equations of the barrier problem
(Nocedal & Wright, "Numerical Optimization", 2nd ed., 2006, sec. 14.2 and 19.3), infeasible
start (the slacks of the bounds are variables), one step length for primal and dual (the
objective's gradient changes with the primal step), a fraction-to-boundary rule of 0.995 and a
backtracking on the largest residual when the quartic makes a full step worse. Variables
and rows are scaled to order one. The answer is not trusted here: `profiles.ocp` verifies it
against CasADi's derivatives of the declared problem (`profiles.qp.residuals`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ._vdv_kkt import ND, NV, _BandLU, _riccati, _structure

#: Stopping tolerances (scaled problem): primal and dual residuals, and the complementarity
#: sum(s z) relative to the objective (bounds the objective's distance to the optimum).
PRIMAL_TOL = 1e-9
DUAL_TOL = 1e-9
GAP_REL_TOL = 1e-10
#: Fraction to the boundary.
TAU = 0.995
#: Least slack of the start (scaled rows: a thousandth of the limit), and its complementarity
#: relative to the gradient's size. Measured on the paper's trip from the jerk QP's optimum
#: (T = 54.5, 62, 80 s without a jerk limit, 60, 62, 80 s with 2 m/s^3): 15-30 iterations; a
#: floor of 1e-2 took 37-50, 1e-5 up to 34; a complementarity of 1e-3 up to 33.
START_FLOOR = 1e-3
START_MU = 1e-4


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


def kkt_residuals(u, S, Z, rows, c, G, phi, end, bnd, M, y, grad, rd, re, rs):
    """The residuals of the interior point's equations at (u, S, Z) (numba kernel of `_numpy_residuals`,
    the same quantities): filter outputs y, the gradient, the dual residual rd, the rest and
    dynamics rows' residual re (laid out as the unknowns, `_Structure`) and the bound rows' rs."""
    n1 = rows.shape[0]
    n = n1 - 1
    for k in range(n1):
        o = 5 + 11 * k
        for q in range(2):
            acc = 0.0
            for i in range(6):
                acc += rows[k, q, i] * u[o + i]
            y[k, q] = acc
        for i in range(6):
            gr = 0.0
            for q in range(2):
                yk = y[k, q]
                gr += 4.0 * c[k, q] * (yk * yk * yk) * rows[k, q, i]
            grad[k, i] = gr
            rd[k, i] = gr
        for r in range(4):
            gv = 0.0
            for i in range(6):
                gv += G[k, r, i] * u[o + i]
            zz = Z[0, k, r] - Z[1, k, r]
            for i in range(6):
                rd[k, i] -= G[k, r, i] * zz
            rs[0, k, r] = M[0, k, r] * (gv - bnd[0, k, r] - S[0, k, r])
            rs[1, k, r] = M[1, k, r] * (-gv - bnd[1, k, r] - S[1, k, r])
    for i in range(re.shape[0]):
        re[i] = 0.0
    for i in range(5):
        rd[0, i] += u[i]
        re[i] = u[5 + i]
    for k in range(n):
        o = 5 + 11 * k
        for i in range(5):
            lk = u[o + 6 + i]
            rd[k + 1, i] += lk
            acc = u[o + 11 + i]
            for j in range(6):
                rd[k, j] -= phi[k, i, j] * lk
                acc -= phi[k, i, j] * u[o + j]
            re[o + 6 + i] = acc
    o = 5 + 11 * n
    rd[n, 0] += u[o + 6]
    rd[n, 1] += u[o + 7]
    rd[n, 2] += u[o + 8]
    rd[n, 5] += u[o + 9]
    re[o + 6] = u[o] - end[0]
    re[o + 7] = u[o + 1] - end[1]
    re[o + 8] = u[o + 2] - end[2]
    re[o + 9] = u[o + 5] - end[3]


def kkt_blocks(y, c, rows, W, G, reg, blocks):
    """Stage blocks 12 c y^2 r r' + G' W G + reg I of the KKT matrix (numba kernel)."""
    for k in range(rows.shape[0]):
        for i in range(6):
            for j in range(6):
                acc = reg if i == j else 0.0
                for q in range(2):
                    yk = y[k, q]
                    acc += 12.0 * c[k, q] * (yk * yk) * rows[k, q, i] * rows[k, q, j]
                for r in range(4):
                    acc += W[k, r] * G[k, r, i] * G[k, r, j]
                blocks[k, i, j] = acc


def kkt_rhs(rd, rc, Z, rs, S, M, G, re, rhs):
    """The Newton system's right-hand side for the complementarity target rc (numba kernel):
    -re in the multipliers' slots, -rd - G' (sum of the sides' (rc + Z rs) / S, signed) in the
    stage variables'."""
    for i in range(re.shape[0]):
        rhs[i] = -re[i]
    for k in range(rd.shape[0]):
        o = 5 + 11 * k
        for i in range(6):
            rhs[o + i] = -rd[k, i]
        for r in range(4):
            t = 0.0
            if M[0, k, r] > 0.0:
                t += (rc[0, k, r] + Z[0, k, r] * rs[0, k, r]) / S[0, k, r]
            if M[1, k, r] > 0.0:
                t -= (rc[1, k, r] + Z[1, k, r] * rs[1, k, r]) / S[1, k, r]
            for i in range(6):
                rhs[o + i] -= G[k, r, i] * t


def kkt_back(du, G, rs, rc, Z, S, M, dS, dZ):
    """The slacks' and bound multipliers' steps from the stage variables' (numba kernel)."""
    for k in range(G.shape[0]):
        o = 5 + 11 * k
        for r in range(4):
            dg = 0.0
            for i in range(6):
                dg += G[k, r, i] * du[o + i]
            for side in range(2):
                if M[side, k, r] > 0.0:
                    ds = (dg if side == 0 else -dg) + rs[side, k, r]
                    dS[side, k, r] = ds
                    dZ[side, k, r] = -(rc[side, k, r] + Z[side, k, r] * ds) / S[side, k, r]
                else:
                    dS[side, k, r] = 0.0
                    dZ[side, k, r] = 0.0


@functools.lru_cache(maxsize=1)
def _step_kernels():
    """(`kkt_residuals`, `kkt_blocks`, `kkt_rhs`, `kkt_back`) compiled by numba, or None: their
    numpy forms in `VdvProblem.solve` then (no numba, or NUMBA_DISABLE_JIT: the same quantities,
    ~3x the time of an iteration)."""
    from ._jit import jit_kernel

    def arr(types, nd, ro=True):
        return types.Array(types.float64, nd, "C", readonly=ro)

    sigs = {
        kkt_residuals: lambda t: t.void(arr(t, 1), arr(t, 3), arr(t, 3), arr(t, 3), arr(t, 2), arr(t, 3), arr(t, 3),
                                        arr(t, 1), arr(t, 3), arr(t, 3), arr(t, 2, False), arr(t, 2, False),
                                        arr(t, 2, False), arr(t, 1, False), arr(t, 3, False)),
        kkt_blocks: lambda t: t.void(arr(t, 2), arr(t, 2), arr(t, 3), arr(t, 2), arr(t, 3), t.float64,
                                     arr(t, 3, False)),
        kkt_rhs: lambda t: t.void(arr(t, 2), arr(t, 3), arr(t, 3), arr(t, 3), arr(t, 3), arr(t, 3), arr(t, 3),
                                  arr(t, 1), arr(t, 1, False)),
        kkt_back: lambda t: t.void(arr(t, 1), arr(t, 3), arr(t, 3), arr(t, 3), arr(t, 3), arr(t, 3), arr(t, 3),
                                   arr(t, 3, False), arr(t, 3, False)),
    }
    out = tuple(jit_kernel(fn, sig)[0] for fn, sig in sigs.items())
    return None if any(x is None for x in out) else out


class VdvProblem:
    """The surrogate problem of the module notes on one mesh, scaled, ready for `solve`.

    Parameters
    ----------
    h : array (N) [s]
        Interval lengths.
    maps : array (N, 2, 2, 4)
        `profiles.vdv_ocp._filter_maps` of h.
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
        return (self.rows * w[:, None, :]).sum(axis=2)

    def objective(self, w: np.ndarray) -> float:
        """The unscaled surrogate sum c y^4 [m^4/s^7] at scaled stage variables w (N + 1, 6)."""
        y2 = np.square(self.outputs(w))
        return float(np.sum(self.weights * y2 * y2))

    def _et_lambda(self, U: np.ndarray, li: np.ndarray) -> np.ndarray:
        """E' lambda as (N + 1, 6), the multipliers read from the unknowns' slots (`_Structure`)."""
        ld = U[:-1, NV:]
        out = np.zeros((self.n + 1, NV))
        out[0, :ND] = li
        out[1:, :ND] += ld
        out[:-1] -= (self.phi * ld[:, :, None]).sum(axis=1)
        out[-1, [0, 1, 2, 5]] += U[-1, NV:NV + 4]
        return out

    def _eq_residual(self, U: np.ndarray) -> np.ndarray:
        """Residuals of the rest and dynamics rows, laid out as the unknowns' multiplier slots (`_Structure`)."""
        w = U[:, :NV]
        out = np.zeros(self.st.size)
        V = out[ND:].reshape(self.n + 1, NV + ND)
        out[:ND] = w[0, :ND]
        V[:-1, NV:] = w[1:, :ND] - (self.phi * w[:-1, None, :]).sum(axis=2)
        V[-1, NV:NV + 4] = w[-1, [0, 1, 2, 5]] - self.end
        return out

    def solve(self, w0: np.ndarray, scale: float, max_iter: int = 200, dual_tol: float = DUAL_TOL) -> IPMResult:
        """Minimise scale x surrogate from the physical stage variables w0 (N + 1, 6), to a dual
        residual of ``dual_tol`` (scaled, relative to 1 + the gradient's largest entry)."""
        st, n = self.st, self.n
        sgn = np.array([1.0, -1.0])[:, None, None]  # lower side: g - lo >= 0; upper: hi - g >= 0
        bnd = np.stack([self.lo, -self.hi])
        M = np.stack([self.on, self.on]).astype(float)
        c = self.weights * scale
        u = np.zeros(st.size)  # the unknowns: multipliers and stage variables (`_Structure`)
        U = u[ND:].reshape(n + 1, NV + ND)  # views
        w = U[:, :NV]
        w[...] = np.asarray(w0, dtype=float) / self.sc[None, :]
        g = (self.g * w[:, None, :]).sum(axis=2)
        # slacks from the start, kept off zero (the start may sit on a bound: the jerk QP's optimum)
        S = np.where(M > 0, np.maximum(sgn * g - bnd, START_FLOOR), 1.0)
        y = self.outputs(w)
        grad_scale = max(float(np.max(np.abs(4 * c * y**3)[:, :, None] * np.abs(self.rows))), 1e-12)
        Z = M * (max(START_MU * grad_scale, 1e-8) / S)
        base = np.zeros((st.size, st.ldab))
        fb = base.ravel()
        fb[st.ones] = 1.0
        fb[st.phi] = -self.phi.ravel()
        fb[st.phi_t] = -self.phi.ravel()
        diag = np.arange(NV)
        riccati = _riccati(n)
        it, converged = 0, False

        kern = _step_kernels()
        L = st.size
        bnd_c, M_c = np.ascontiguousarray(bnd), np.ascontiguousarray(M)

        def residuals(u, S, Z):
            if kern is not None:
                y, grad, rd = np.empty((n + 1, 2)), np.empty((n + 1, NV)), np.empty((n + 1, NV))
                re, rs = np.empty(L), np.empty((2, n + 1, 4))
                kern[0](u, S, Z, self.rows, c, self.g, self.phi, self.end, bnd_c, M_c, y, grad, rd, re, rs)
                return y, grad, rd, re, rs
            return numpy_residuals(u, S, Z)

        def numpy_residuals(u, S, Z):
            U = u[ND:].reshape(n + 1, NV + ND)
            w = U[:, :NV]
            y = self.outputs(w)
            grad = ((4 * c * y**3)[:, :, None] * self.rows).sum(axis=1)
            g = (self.g * w[:, None, :]).sum(axis=2)
            rd = grad + self._et_lambda(U, u[:ND]) - ((Z[0] - Z[1])[:, :, None] * self.g).sum(axis=1)
            re = self._eq_residual(U)
            rs = M * (sgn * g - bnd - S)
            return y, grad, rd, re, rs

        def step_to_boundary(v, dv):
            neg = dv < 0
            return min(1.0, float(np.min(-v[neg] / dv[neg], initial=np.inf)))

        y, grad, rd, re, rs = residuals(u, S, Z)
        for it in range(1, max_iter + 1):
            gap = float(np.sum(S * Z * M))
            f = float(np.sum(c * np.square(np.square(y))))
            pres = max(float(np.max(np.abs(re))), float(np.max(np.abs(rs))))
            dmax = float(np.max(np.abs(rd)))
            dres = dmax / (1.0 + float(np.max(np.abs(grad))))
            if pres <= PRIMAL_TOL and dres <= dual_tol and gap <= GAP_REL_TOL * max(f, 1e-300):
                converged = True
                it -= 1
                break
            mu = gap / self.m
            # KKT matrix: stage blocks H_k + G_k' W_k G_k (+ a tiny primal regularisation: x and
            # the filter states have no curvature of their own), the constant rows in `base`
            W = (Z / S * M).sum(axis=0)
            if kern is not None:
                blocks = np.empty((n + 1, NV, NV))
                kern[1](y, c, self.rows, W, self.g, 1e-12, blocks)
            else:
                blocks = (self._rows_t * (12 * c * y**2)[:, None, :]) @ self.rows + (self._g_t * W[:, None, :]) @ self.g
                blocks[:, diag, diag] += 1e-12
            lu: list[_BandLU] = []

            def kkt_solve(rhs: np.ndarray) -> np.ndarray | None:
                # the Riccati recursion (O(N), ~0.2 ms), else the banded LU of the whole matrix
                # (~1 ms; it pivots, so it also takes a control without positive curvature)
                du = riccati.solve(blocks, self.phi, rhs) if not lu else None
                if du is not None:
                    return du
                if not lu:
                    ab = base.copy()
                    ab.ravel()[st.block] = blocks.ravel()
                    lu.append(_BandLU(ab))
                return lu[0].solve(rhs) if lu[0].info == 0 else None

            def direction(rc):
                if kern is not None:
                    rhs = np.empty(L)
                    kern[2](rd, rc, Z, rs, S, M_c, self.g, re, rhs)
                    du = kkt_solve(rhs)
                    if du is None:
                        return None
                    dS, dZ = np.empty((2, n + 1, 4)), np.empty((2, n + 1, 4))
                    kern[3](du, self.g, rs, rc, Z, S, M_c, dS, dZ)
                    return du, dS, dZ
                rhs = -re
                R = rhs[ND:].reshape(n + 1, NV + ND)
                R[:, :NV] = -rd - ((sgn * (rc + Z * rs) / S * M).sum(axis=0)[:, :, None] * self.g).sum(axis=1)
                du = kkt_solve(rhs)
                if du is None:
                    return None
                dg = (self.g * du[ND:].reshape(n + 1, NV + ND)[:, None, :NV]).sum(axis=2)
                dS = M * (sgn * dg + rs)
                dZ = -M * (rc + Z * dS) / S
                return du, dS, dZ

            # predictor (affine scaling), then the corrector with centring; the centring target
            # is kept above a tenth of the complementarity the stopping test asks for: beyond it
            # the multipliers over slacks only grow, and with them the KKT matrix's condition,
            # without bringing the optimum nearer
            d_aff = direction(S * Z * M)
            if d_aff is None:
                break
            du, dS, dZ = d_aff
            a_p, a_d = step_to_boundary(S, dS), step_to_boundary(Z, dZ)
            gap_aff = float(np.sum((S + a_p * dS) * (Z + a_d * dZ) * M))
            sigma = min(1.0, (gap_aff / max(gap, 1e-300)) ** 3)
            target = max(sigma * mu, 0.1 * GAP_REL_TOL * f / self.m)
            d_cc = direction(M * (S * Z + dS * dZ - target))
            if d_cc is None:
                break
            du, dS, dZ = d_cc
            alpha = TAU * min(step_to_boundary(S, dS), step_to_boundary(Z, dZ))
            old = max(pres, dmax)
            for _ in range(8):  # backtrack when the quartic makes the step worse
                cand = (u + alpha * du, S + alpha * dS, Z + alpha * dZ)
                res = residuals(*cand)
                new = max(float(np.max(np.abs(res[3]))), float(np.max(np.abs(res[4]))),
                          float(np.max(np.abs(res[2]))))
                if new <= (1 - 1e-4 * alpha) * old or old == 0.0 or (new <= 10 * old and alpha < 1e-3):
                    break
                alpha *= 0.5
            u, S, Z = cand
            S = np.where(M > 0, S, 1.0)
            y, grad, rd, re, rs = res
        U = u[ND:].reshape(n + 1, NV + ND)
        w = U[:, :NV]
        # physical units: a row scaled by 1 / rowscale has the multiplier lambda / rowscale (the
        # bound rows by their range, the rest and dynamics rows by their state's scale)
        mult = (Z[1] - Z[0]) * M[0] / self.gscale[None, :]
        return IPMResult(w * self.sc[None, :], U[:-1, NV:] / self.sc[None, :ND], u[:ND] / self.sc[:ND],
                         U[-1, NV:NV + 3] / self.sc[:3], mult, it, converged,
                         float(np.sum(c * np.square(np.square(self.outputs(w))))))


__all__ = ["VdvProblem", "IPMResult"]
