"""The closed loop's output points, a block at a time on SIMD registers (internal).

:func:`dqlib._loop_kernels._output_points` computes, at each stored configuration, the pose, the
invariant error, the law's command and the disturbance velocity, one point after the other: chains
of dependent products, square roots and divisions that leave most of the processor's vector units
idle.  The points are independent, so here the same arithmetic runs on a block of up to
:data:`LANES` points at once: every scalar of the one-point code becomes a row of ``LANES`` numbers,
and every operation a loop over the lanes, which LLVM's loop vectorizer turns into SIMD
instructions.  Three rules make it do so (each measured; without them the loops stay scalar):

* the lane loops run over 32 lanes, a compile-time constant at the calls: eight lanes were unrolled into
  scalar code before the vectorizer saw them (numba leaves LLVM's SLP vectorizer, which handles unrolled
  code, switched off), and a run-time count ran at half the speed (run-time overlap checks and remainders);
* every work buffer is a flat array whose rows sit ``LANES`` apart (``X[r * LANES + l]``), so that
  two rows of one buffer are a constant distance apart, which LLVM can prove do not overlap; a
  loop never reads and writes different rows of the same buffer at a distance it cannot compute
  (the running pose alternates between two buffers);
* branches that do not depend on the lane (a prismatic joint, modified DH) sit outside the loops.

Each lane performs the operations of the one-point code in the same order (no sum is re-associated),
so the results are the same bits, which ``tests/test_lane_kernels.py`` checks.  Where a
pseudo-inverse falls back to the SVD in the one-point code (a Cholesky pivot not positive, or the
pivot ratio beyond ``MAX_NORMAL_COND``), the lane code flags the point and
:func:`dqlib._loop_kernels._output_points_lanes` recomputes it with the one-point code.

Buffer layouts, for ``n`` joints (``B[(row) * LANES + l]``): ``CSD`` (n, 3): each joint's half-angle
cosine, sine and offset; ``X``, ``V``, ``Pa``, ``Pb`` (8,); ``F``, ``J``, ``A`` (n, 8): the frames and
the Jacobian's and the law matrix's columns (column ``i``, entry ``r`` at row ``8 i + r``); ``L``
(n, n): ``A^T A``, then the Cholesky factor's lower triangle; ``D`` (n,): the factor's diagonal; ``S``
(1,): a scratch row; ``U`` (n,); ``flags`` (3,): the smallest and largest pivot and the SVD flag.

The functions are compiled with ``error_model="numpy"``: a division by zero gives ``inf`` or
``nan`` instead of raising (only a flagged point can meet one), which keeps a branch out of the loops.
"""

import math

import numpy as np
from numba import njit

from ._kernels import _dq_mul_s, _pure_qmul, _qmul, _z_screw_s

#: Points per block: the work buffers of a six-joint block take 77 kB (302 rows of 32), which the L2 cache holds
#: (16 and 64 lanes measured no faster, within this machine's noise).
LANES = 32

#: ``njit`` options of the lane kernels (see the module docstring).
LANE = {"cache": True, "_nrt": False, "error_model": "numpy"}
_INLINE = dict(LANE, inline="always")

_N = LANES


@njit(**LANE)
def lane_chain(Q, k0, k_last, nl, dh, model, modified, CSD, Pa, Pb, F, X, J, with_jacobian):
    """:func:`dqlib._kernels._chain` at the configurations ``Q[min(k0 + l, k_last)]``, ``l < nl``."""
    n = Q.shape[1]
    for i in range(n):
        th0, d0, prismatic = dh[i, 0], dh[i, 1], dh[i, 2] != 0.0
        o = 3 * i * _N
        for l in range(nl):                 # libm's sine and cosine: scalar calls, as in _chain
            qi = Q[min(k0 + l, k_last), i]
            th = th0
            dd = d0
            if prismatic:
                dd += qi
            else:
                th += qi
            CSD[o + l] = math.cos(0.5 * th)
            CSD[o + _N + l] = math.sin(0.5 * th)
            CSD[o + 2 * _N + l] = dd
    b = model[n, 0]
    for r in range(8):
        br = b[r]
        for l in range(nl):
            Pa[r * _N + l] = br
    for i in range(n):
        f = 8 * i * _N
        o = 3 * i * _N
        if modified:
            m = model[i, 0]
            m0, m1, m2, m3, m4, m5, m6, m7 = m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7]
            for l in range(nl):
                f0, f1, f2, f3, f4, f5, f6, f7 = _dq_mul_s(
                    Pa[l], Pa[_N + l], Pa[2 * _N + l], Pa[3 * _N + l], Pa[4 * _N + l], Pa[5 * _N + l],
                    Pa[6 * _N + l], Pa[7 * _N + l], m0, m1, m2, m3, m4, m5, m6, m7)
                F[f + l], F[f + _N + l], F[f + 2 * _N + l], F[f + 3 * _N + l] = f0, f1, f2, f3
                F[f + 4 * _N + l], F[f + 5 * _N + l], F[f + 6 * _N + l], F[f + 7 * _N + l] = f4, f5, f6, f7
                (Pb[l], Pb[_N + l], Pb[2 * _N + l], Pb[3 * _N + l], Pb[4 * _N + l], Pb[5 * _N + l], Pb[6 * _N + l],
                 Pb[7 * _N + l]) = _z_screw_s(f0, f1, f2, f3, f4, f5, f6, f7, CSD[o + l], CSD[o + _N + l],
                                              CSD[o + 2 * _N + l])
        else:
            m = model[i, 1]
            m0, m1, m2, m3, m4, m5, m6, m7 = m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7]
            for l in range(nl):
                p0, p1, p2, p3 = Pa[l], Pa[_N + l], Pa[2 * _N + l], Pa[3 * _N + l]
                p4, p5, p6, p7 = Pa[4 * _N + l], Pa[5 * _N + l], Pa[6 * _N + l], Pa[7 * _N + l]
                F[f + l], F[f + _N + l], F[f + 2 * _N + l], F[f + 3 * _N + l] = p0, p1, p2, p3
                F[f + 4 * _N + l], F[f + 5 * _N + l], F[f + 6 * _N + l], F[f + 7 * _N + l] = p4, p5, p6, p7
                w0, w1, w2, w3, w4, w5, w6, w7 = _z_screw_s(p0, p1, p2, p3, p4, p5, p6, p7, CSD[o + l],
                                                            CSD[o + _N + l], CSD[o + 2 * _N + l])
                (Pb[l], Pb[_N + l], Pb[2 * _N + l], Pb[3 * _N + l], Pb[4 * _N + l], Pb[5 * _N + l], Pb[6 * _N + l],
                 Pb[7 * _N + l]) = _dq_mul_s(w0, w1, w2, w3, w4, w5, w6, w7, m0, m1, m2, m3, m4, m5, m6, m7)
        for r in range(8 * _N):
            Pa[r] = Pb[r]
    m = model[n, 1]
    m0, m1, m2, m3, m4, m5, m6, m7 = m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7]
    for l in range(nl):
        (X[l], X[_N + l], X[2 * _N + l], X[3 * _N + l], X[4 * _N + l], X[5 * _N + l], X[6 * _N + l],
         X[7 * _N + l]) = _dq_mul_s(Pa[l], Pa[_N + l], Pa[2 * _N + l], Pa[3 * _N + l], Pa[4 * _N + l],
                                    Pa[5 * _N + l], Pa[6 * _N + l], Pa[7 * _N + l], m0, m1, m2, m3, m4, m5, m6, m7)
    if not with_jacobian:
        return
    for i in range(n):
        f = 8 * i * _N
        if dh[i, 2] != 0.0:
            for l in range(nl):
                n1, n2, n3 = _axis(F, f, l)
                _column(X, J, f, l, 0.0, 0.0, 0.0, n1, n2, n3)
        else:
            for l in range(nl):
                n1, n2, n3 = _axis(F, f, l)
                # d k = (-d3, d2, -d1, d0); vec((d k) r*) doubled
                _, m1, m2, m3 = _qmul(-F[f + 7 * _N + l], F[f + 6 * _N + l], -F[f + 5 * _N + l], F[f + 4 * _N + l],
                                      F[f + l], -F[f + _N + l], -F[f + 2 * _N + l], -F[f + 3 * _N + l])
                _column(X, J, f, l, n1, n2, n3, 2.0 * m1, 2.0 * m2, 2.0 * m3)


@njit(**_INLINE)
def _axis(F, f, l):
    # r k r* for the frame's rotation r (as _chain)
    r0, r1, r2, r3 = F[f + l], F[f + _N + l], F[f + 2 * _N + l], F[f + 3 * _N + l]
    return 2.0 * (r1 * r3 + r0 * r2), 2.0 * (r2 * r3 - r0 * r1), r0 * r0 - r1 * r1 - r2 * r2 + r3 * r3


@njit(**_INLINE)
def _column(X, J, f, l, p1, p2, p3, m1, m2, m3):
    # column 0.5 l x of the Jacobian for the line l = (p1, p2, p3) + eps (m1, m2, m3), as _chain
    x0, x1, x2, x3 = X[l], X[_N + l], X[2 * _N + l], X[3 * _N + l]
    x4, x5, x6, x7 = X[4 * _N + l], X[5 * _N + l], X[6 * _N + l], X[7 * _N + l]
    w, a, b, c = _pure_qmul(p1, p2, p3, x0, x1, x2, x3)
    w1, a1, b1, c1 = _pure_qmul(p1, p2, p3, x4, x5, x6, x7)
    w2, a2, b2, c2 = _pure_qmul(m1, m2, m3, x0, x1, x2, x3)
    j = f + l
    J[j] = 0.5 * w
    J[j + _N] = 0.5 * a
    J[j + 2 * _N] = 0.5 * b
    J[j + 3 * _N] = 0.5 * c
    J[j + 4 * _N] = 0.5 * (w1 + w2)
    J[j + 5 * _N] = 0.5 * (a1 + a2)
    J[j + 6 * _N] = 0.5 * (b1 + b2)
    J[j + 7 * _N] = 0.5 * (c1 + c2)


@njit(**LANE)
def lane_matvec_diff(M, a, X, V, nl):
    """``V = M (a - X)`` lane by lane, ``M`` (8, 8), ``a`` (8,): the law's ``K T (x_d - x)`` and the error."""
    for i in range(8):
        m0, m1, m2, m3, m4, m5, m6, m7 = M[i, 0], M[i, 1], M[i, 2], M[i, 3], M[i, 4], M[i, 5], M[i, 6], M[i, 7]
        a0, a1, a2, a3, a4, a5, a6, a7 = a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7]
        for l in range(nl):
            s = 0.0
            s += m0 * (a0 - X[l])
            s += m1 * (a1 - X[_N + l])
            s += m2 * (a2 - X[2 * _N + l])
            s += m3 * (a3 - X[3 * _N + l])
            s += m4 * (a4 - X[4 * _N + l])
            s += m5 * (a5 - X[5 * _N + l])
            s += m6 * (a6 - X[6 * _N + l])
            s += m7 * (a7 - X[7 * _N + l])
            V[i * _N + l] = s


@njit(**LANE)
def lane_matmul(T, J, A, n, nl):
    """``A = T J`` lane by lane for ``T`` (8, 8) (:func:`dqlib._control_kernels.matmul_into`)."""
    for i in range(8):
        t0, t1, t2, t3, t4, t5, t6, t7 = T[i, 0], T[i, 1], T[i, 2], T[i, 3], T[i, 4], T[i, 5], T[i, 6], T[i, 7]
        for j in range(n):
            f = 8 * j * _N
            for l in range(nl):
                s = 0.0
                s += t0 * J[f + l]
                s += t1 * J[f + _N + l]
                s += t2 * J[f + 2 * _N + l]
                s += t3 * J[f + 3 * _N + l]
                s += t4 * J[f + 4 * _N + l]
                s += t5 * J[f + 5 * _N + l]
                s += t6 * J[f + 6 * _N + l]
                s += t7 * J[f + 7 * _N + l]
                A[f + i * _N + l] = s


@njit(**LANE)
def lane_pinv_apply(A, V, U, L, D, S, flags, max_cond, n, nl):
    """``U = A^+ V`` lane by lane through the normal equations, as :func:`dqlib._control_kernels.pinv_apply`
    does when it does not fall back to the SVD; ``flags[2 LANES + l]`` becomes non-zero where it would.

    ``L`` (n, n) receives ``A^T A`` and then the factor's lower triangle, ``D`` (n,) its diagonal;
    ``S`` (1,) is a scratch row.  Each loop over the lanes writes one buffer and reads others, and
    every difference is summed in the order of :func:`dqlib._control_kernels.factor_normal` and
    :func:`dqlib._control_kernels.chol_solve`.
    """
    for i in range(n):                      # A^T A
        fi = 8 * i * _N
        for j in range(i + 1):
            fj = 8 * j * _N
            o = (n * i + j) * _N
            for l in range(nl):
                s = 0.0
                for k in range(8):
                    s += A[fi + k * _N + l] * A[fj + k * _N + l]
                L[o + l] = s
    for l in range(nl):
        flags[l] = math.inf
        flags[_N + l] = 0.0
    for j in range(n):                      # Cholesky, column by column
        _minus_products(L, L, S, (n * j + j) * _N, n * j * _N, n * j * _N, j, nl)
        o = j * _N
        for l in range(nl):
            s = S[l]
            flags[2 * _N + l] += 0.0 if s > 0.0 else 1.0       # the one-point code would use the SVD
            d = math.sqrt(s)
            D[o + l] = d
            flags[l] = min(flags[l], d)
            flags[_N + l] = max(flags[_N + l], d)
        for i in range(j + 1, n):
            _minus_products(L, L, S, (n * i + j) * _N, n * i * _N, n * j * _N, j, nl)
            oij = (n * i + j) * _N
            for l in range(nl):
                L[oij + l] = S[l] * (1.0 / D[o + l])
    for l in range(nl):
        flags[2 * _N + l] += 0.0 if flags[l] * flags[l] * max_cond > flags[_N + l] * flags[_N + l] else 1.0
    for i in range(n):                      # A^T V
        fi = 8 * i * _N
        for l in range(nl):
            s = 0.0
            for k in range(8):
                s += A[fi + k * _N + l] * V[k * _N + l]
            U[i * _N + l] = s
    for i in range(n):                      # L y = A^T V
        _minus_products(U, L, S, i * _N, n * i * _N, 0, i, nl, U)
        for l in range(nl):
            U[i * _N + l] = S[l] / D[i * _N + l]
    for i in range(n - 1, -1, -1):          # L^T U = y
        for l in range(nl):
            S[l] = U[i * _N + l]
        for p in range(i + 1, n):
            o, op = (n * p + i) * _N, p * _N
            for l in range(nl):
                S[l] -= L[o + l] * U[op + l]
        for l in range(nl):
            U[i * _N + l] = S[l] / D[i * _N + l]


@njit(**_INLINE)
def _minus_products(B, L, S, start, a, b, count, nl, Y=None):
    # S = B[start] - sum_{p < count} L[a + p] L[b + p] (rows of LANES), or, with Y, L[a + p] Y[b + p]
    for l in range(nl):
        S[l] = B[start + l]
    for p in range(count):
        oa = a + p * _N
        ob = b + p * _N
        if Y is None:
            for l in range(nl):
                S[l] -= L[oa + l] * L[ob + l]
        else:
            for l in range(nl):
                S[l] -= L[oa + l] * Y[ob + l]


@njit(cache=True)
def lane_workspace(n):
    """The buffers of one block (see the module docstring): ``CSD, Pa, Pb, F, X, J, Xc, Jc, V, A, L, U, D, S,
    flags``."""
    return (np.empty(3 * n * _N), np.empty(8 * _N), np.empty(8 * _N), np.empty(8 * n * _N), np.empty(8 * _N),
            np.empty(8 * n * _N), np.empty(8 * _N), np.empty(8 * n * _N), np.empty(8 * _N), np.empty(8 * n * _N),
            np.empty(n * n * _N), np.empty(n * _N), np.empty(n * _N), np.empty(_N), np.empty(3 * _N))
