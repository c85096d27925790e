"""The linear algebra of the VDV interior point (`profiles._vdv_ipm`): its KKT system, solved by
the Riccati recursion over the stages, or factored as a banded matrix.

The KKT (Newton) system of the interior point is that of a linear-quadratic control problem with
state (x, v, a, z1, z2) and the scalar control u: every row touches one stage, every dynamics row
two neighbours. `riccati_steps` solves it by the Riccati recursion over the stages (Rao, Wright &
Rawlings, "Application of interior-point methods to model predictive control", JOTA 99 (1998)),
O(N) with 5 x 5 blocks and no matrix factorisation at all (the control is scalar): ~0.2 ms for
N = 200, compiled. Should a control's curvature not be positive, the whole matrix, with the
unknowns ordered stage by stage (`_Structure`: 10 sub- and super-diagonals), is factored by a
banded LU with partial pivoting instead (`band_lu`, LAPACK's dgbtf2; ~1 ms; LAPACK's dgbtrf
itself without numba).
"""

from __future__ import annotations

import functools

import numpy as np

#: Variables per stage: x, v, a, z1, z2, u.
NV = 6
#: Dynamics rows per stage (x, v, a, z1, z2).
ND = 5
#: Sub- and super-diagonals of the KKT matrix in the stage ordering (module notes).
KL = KU = 10
class _Structure:
    """Index maps of the KKT matrix's band storage on N intervals (built once per N).

    The unknowns, in order: the rest multipliers of stage 0 (5), then for each stage k = 0..N
    a slot of 11: w_k (6) and the multipliers of its dynamics rows (5; for k = N the end rows
    x_N, v_N, a_N, u_N and one dummy unknown with a unit diagonal), so that the unknown vector
    past its first 5 entries is an (N + 1, 11) array.
    """

    def __init__(self, n: int):
        self.n = n
        self.size = ND + (NV + ND) * (n + 1)
        self.off = ND + (NV + ND) * np.arange(n + 1)  # first index of w_k
        ldab = 2 * KL + KU + 1
        self.ldab = ldab

        def flat(rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
            # LAPACK's dgbtrf band storage, transposed (`band_lu`): ab[j, KL + KU + i - j] = K[i, j]
            d = KL + KU + rows - cols
            assert np.all((d >= KL) & (d < ldab)), "outside the band"
            return cols * ldab + d

        i6 = np.arange(NV)
        r = np.broadcast_to(self.off[:, None, None] + i6[None, :, None], (n + 1, NV, NV))
        c = np.broadcast_to(self.off[:, None, None] + i6[None, None, :], (n + 1, NV, NV))
        self.block = flat(r.ravel(), c.ravel())  # stage blocks (w_k, w_k)
        lam = self.off[:-1, None] + NV + np.arange(ND)[None, :]  # (N, 5) dynamics multipliers
        rr = np.broadcast_to(lam[:, :, None], (n, ND, NV))
        cc = np.broadcast_to(self.off[:-1, None, None] + i6[None, None, :], (n, ND, NV))
        self.phi, self.phi_t = flat(rr.ravel(), cc.ravel()), flat(cc.ravel(), rr.ravel())
        nxt = self.off[1:, None] + np.arange(ND)[None, :]
        w0 = self.off[0] + np.arange(ND)
        lam_end = self.off[-1] + NV + np.arange(4)
        wn = self.off[-1] + np.array([0, 1, 2, 5])
        ones = [(lam.ravel(), nxt.ravel()), (np.arange(ND), w0), (lam_end, wn)]
        self.ones = np.concatenate([flat(a, b) for a, b in ones] + [flat(b, a) for a, b in ones]
                                   + [flat(np.array([self.size - 1]), np.array([self.size - 1]))])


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


def riccati_steps(B, phi, rhs, out, P, pb, Pi, K, kb, kp, sb, sg, PA, small):
    """Solve the KKT system of `_Structure` by the Riccati recursion of its stages (numba kernel).

    The system is the optimality condition of min sum 1/2 dw_k' B_k dw_k - r_k' dw_k under the
    linearised rest and dynamics rows, with state s_k = dw_k[:5] and scalar control dw_k[5]:
    a backward pass builds the cost-to-go (P_k, p_k) with its linear dependence on the multiplier
    nu of the end rows x_N, v_N, a_N (Pi_k), a forward pass rolls the states out, nu solves a
    3 x 3 system, and the multipliers follow: lambda_k = -(P_{k+1} s_{k+1} + p_{k+1})
    (Rao, Wright & Rawlings, "Application of interior-point methods to model predictive
    control", JOTA 99 (1998)). ``rhs`` and ``out`` are laid out as the unknowns of
    `_Structure`; the rest are work arrays (``PA`` 5 x 5, ``small`` >= 36: nothing is allocated
    here). Returns 0, or 1 when a control's curvature R + b' P b is not positive and finite, or
    the end rows' 3 x 3 system is singular (the caller then factors the whole matrix).
    """
    n = phi.shape[0]
    nd = 5
    nv = 6
    stride = nd + nv
    # terminal stage: u_N fixed by its row; nu enters p_N through C' (the first three states)
    cN = rhs[nd + stride * n + nv + 3]
    for i in range(nd):
        for j in range(nd):
            P[n, i, j] = B[n, i, j]
        pb[n, i] = -rhs[nd + stride * n + i] + B[n, i, 5] * cN
        for j in range(3):
            Pi[n, i, j] = 1.0 if i == j else 0.0
    Pb = small[0:5]
    t = small[5:10]
    hsc = small[10:15]
    bPi = small[15:18]
    nu = small[18:21]
    a = small[21:33]  # the 3 x 4 system of the end rows, row-major
    for k in range(n - 1, -1, -1):
        o = nd + stride * k
        # e = -r_dyn_k, stored as rhs's multiplier slots (rhs there is -r_dyn)
        for i in range(nd):
            acc = 0.0
            for m in range(nd):
                acc += P[k + 1, i, m] * phi[k, m, 5]
            Pb[i] = acc
            acc = 0.0
            for m in range(nd):
                acc += P[k + 1, i, m] * rhs[o + nv + m]
            t[i] = acc + pb[k + 1, i]
            for j in range(nd):
                acc = 0.0
                for m in range(nd):
                    acc += P[k + 1, i, m] * phi[k, m, j]
                PA[i, j] = acc
        hcc = B[k, 5, 5]
        gc = -rhs[o + 5]
        for m in range(nd):
            hcc += phi[k, m, 5] * Pb[m]
            gc += phi[k, m, 5] * t[m]
        if not (hcc > 0.0) or hcc == np.inf:
            return 1
        for j in range(3):
            acc = 0.0
            for m in range(nd):
                acc += phi[k, m, 5] * Pi[k + 1, m, j]
            bPi[j] = acc
        for i in range(nd):
            acc = B[k, i, 5]
            for m in range(nd):
                acc += phi[k, m, i] * Pb[m]
            hsc[i] = acc
        for i in range(nd):
            K[k, i] = -hsc[i] / hcc
            gs = -rhs[o + i]
            for m in range(nd):
                gs += phi[k, m, i] * t[m]
            pb[k, i] = gs - hsc[i] * gc / hcc
            for j in range(nd):
                acc = B[k, i, j]
                for m in range(nd):
                    acc += phi[k, m, i] * PA[m, j]
                P[k, i, j] = acc - hsc[i] * hsc[j] / hcc
            for j in range(3):
                acc = 0.0
                for m in range(nd):
                    acc += phi[k, m, i] * Pi[k + 1, m, j]
                Pi[k, i, j] = acc - hsc[i] * bPi[j] / hcc
        kb[k] = -gc / hcc
        for j in range(3):
            kp[k, j] = -bPi[j] / hcc
        for i in range(nd):  # symmetrise P_k against rounding drift
            for j in range(i):
                v = 0.5 * (P[k, i, j] + P[k, j, i])
                P[k, i, j] = v
                P[k, j, i] = v
    # forward: s_0 = -r_init (rhs[:5]); states affine in nu: s = sb + sg nu
    for i in range(nd):
        sb[0, i] = rhs[i]
        for j in range(3):
            sg[0, i, j] = 0.0
    for k in range(n):
        o = nd + stride * k
        cb = kb[k]
        cg0, cg1, cg2 = kp[k, 0], kp[k, 1], kp[k, 2]
        for m in range(nd):
            cb += K[k, m] * sb[k, m]
            cg0 += K[k, m] * sg[k, m, 0]
            cg1 += K[k, m] * sg[k, m, 1]
            cg2 += K[k, m] * sg[k, m, 2]
        out[o + 5] = cb  # the control's nu-free part; nu's added below
        for i in range(nd):
            acc = phi[k, i, 5] * cb + rhs[o + nv + i]
            g0 = phi[k, i, 5] * cg0
            g1 = phi[k, i, 5] * cg1
            g2 = phi[k, i, 5] * cg2
            for m in range(nd):
                acc += phi[k, i, m] * sb[k, m]
                g0 += phi[k, i, m] * sg[k, m, 0]
                g1 += phi[k, i, m] * sg[k, m, 1]
                g2 += phi[k, i, m] * sg[k, m, 2]
            sb[k + 1, i] = acc
            sg[k + 1, i, 0] = g0
            sg[k + 1, i, 1] = g1
            sg[k + 1, i, 2] = g2
        kp[k, 0], kp[k, 1], kp[k, 2] = cg0, cg1, cg2  # now the control's nu-gradient
    # nu from the end rows: sb_N[:3] + sg_N[:3] nu = -r_end[:3] (rhs's end slots hold -r_end)
    oe = nd + stride * n + nv
    for i in range(3):
        for j in range(3):
            a[4 * i + j] = sg[n, i, j]
        a[4 * i + 3] = rhs[oe + i] - sb[n, i]
    for c in range(3):  # Gaussian elimination with partial pivoting on the 3 x 3 system
        p = c
        for r in range(c + 1, 3):
            if abs(a[4 * r + c]) > abs(a[4 * p + c]):
                p = r
        if a[4 * p + c] == 0.0:
            return 1
        if p != c:
            for j in range(4):
                tmp = a[4 * c + j]
                a[4 * c + j] = a[4 * p + j]
                a[4 * p + j] = tmp
        for r in range(c + 1, 3):
            f = a[4 * r + c] / a[4 * c + c]
            for j in range(c, 4):
                a[4 * r + j] -= f * a[4 * c + j]
    for c in range(2, -1, -1):
        acc = a[4 * c + 3]
        for j in range(c + 1, 3):
            acc -= a[4 * c + j] * nu[j]
        nu[c] = acc / a[4 * c + c]
    # the unknowns: states, controls, multipliers
    for k in range(n + 1):
        o = nd + stride * k
        for i in range(nd):
            out[o + i] = sb[k, i] + sg[k, i, 0] * nu[0] + sg[k, i, 1] * nu[1] + sg[k, i, 2] * nu[2]
        if k < n:
            out[o + 5] += kp[k, 0] * nu[0] + kp[k, 1] * nu[1] + kp[k, 2] * nu[2]
    out[nd + stride * n + 5] = cN
    for k in range(n):
        o1 = nd + stride * (k + 1)
        for i in range(nd):
            acc = pb[k + 1, i] + Pi[k + 1, i, 0] * nu[0] + Pi[k + 1, i, 1] * nu[1] + Pi[k + 1, i, 2] * nu[2]
            for m in range(nd):
                acc += P[k + 1, i, m] * out[o1 + m]
            out[nd + stride * k + nv + i] = -acc
    for i in range(3):
        out[oe + i] = nu[i]
    acc = rhs[nd + stride * n + 5]
    for m in range(nv):
        acc -= B[n, 5, m] * out[nd + stride * n + m]
    out[oe + 3] = acc
    out[oe + 4] = rhs[oe + 4]  # the dummy unknown (unit diagonal)
    for i in range(nd):  # lambda_init from the rows of s_0
        acc = rhs[nd + i]
        for m in range(nv):
            acc -= B[0, i, m] * out[nd + m]
        for m in range(nd):
            acc += phi[0, m, i] * out[nd + nv + m]
        out[i] = acc
    return 0


@functools.lru_cache(maxsize=1)
def _riccati_kernel():
    """`riccati_steps` compiled by numba (`profiles._jit.jit_kernel`), or None: the banded LU then."""
    from ._jit import jit_kernel

    def signature(types):
        f8 = types.float64
        ro = lambda nd: types.Array(f8, nd, "C", readonly=True)  # noqa: E731
        rw = lambda nd: types.Array(f8, nd, "C")  # noqa: E731
        return types.int64(ro(3), ro(3), ro(1), rw(1), rw(3), rw(2), rw(3), rw(2), rw(1), rw(2), rw(2), rw(3), rw(2),
                           rw(1))

    kernel, why = jit_kernel(riccati_steps, signature)
    # NUMBA_DISABLE_JIT (why empty) asks for the Python function: the same algorithm, slowly;
    # without numba at all, None: the banded LU through LAPACK instead
    return kernel if kernel is not None or why else riccati_steps


class _Riccati:
    """`riccati_steps` with its work arrays for N intervals."""

    def __init__(self, n: int):
        self.work = (np.empty((n + 1, ND, ND)), np.empty((n + 1, ND)), np.empty((n + 1, ND, 3)), np.empty((n, ND)),
                     np.empty(n), np.empty((n, 3)), np.empty((n + 1, ND)), np.empty((n + 1, ND, 3)), np.empty((ND, ND)),
                     np.empty(36))
        self.kernel = _riccati_kernel()

    def solve(self, blocks: np.ndarray, phi: np.ndarray, rhs: np.ndarray) -> np.ndarray | None:
        """The KKT system's solution, or None (no kernel, or a control without positive curvature)."""
        if self.kernel is None:
            return None
        out = np.empty(rhs.size)
        if self.kernel(blocks, phi, rhs, out, *self.work) != 0 or not np.all(np.isfinite(out)):
            return None
        return out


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

    (lu, why_lu), (solve, why_solve) = jit_kernel(band_lu, sig_lu), jit_kernel(band_solve, sig_solve)
    if lu is None or solve is None:  # NUMBA_DISABLE_JIT: the Python functions; no numba: LAPACK
        return None if (why_lu or why_solve) else (band_lu, band_solve)
    return lu, solve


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


def _riccati(n: int) -> _Riccati:
    """The recursion with work arrays of its own: one per solve, since the compiled recursion
    releases the GIL and two solves on one mesh may run at once (the arrays cost microseconds)."""
    return _Riccati(n)


def _structure(n: int) -> _Structure:
    if n not in _STRUCTURES:
        _STRUCTURES[n] = _Structure(n)
    return _STRUCTURES[n]
