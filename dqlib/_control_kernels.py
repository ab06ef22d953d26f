"""numba kernel of the control laws: the only implementation of ``theta' = (T J)^+ K T (x_d - x)``.

Every law of :mod:`dqlib.controllers` is ``theta' = A^+ K T (x_d - x)`` with
``A = T J``: the H-infinity law has ``T = H-(x_d) C8``, the baseline [11]
``T = I``, ``K = k I``.  The pseudo-inverse is applied through the normal
equations with a Cholesky factorisation (the same matrix as ``pinv(A)`` when
``A`` has full column rank); when a Cholesky pivot ratio squared exceeds
``MAX_NORMAL_COND`` (``A^T A`` is singular or badly conditioned) the kernel
falls back to LAPACK's SVD pseudo-inverse and counts the fallback.  The
closed-loop kernels of :mod:`dqlib._loop_kernels` call these functions; the
plain-NumPy reference law lives in the tests.

The products are written as dot products summed in a register (accumulating into
the output array made every update a store and a load: 0.38 against 0.26 us for
the 8 x 6 pseudo-inverse), and the small kernels are inlined into their callers
(``inline="always"``), which saves a call with a dozen array arguments each time.

Each kernel has a body taking its sizes as arguments (``_factor_normal(A, L, max_cond, m, n)``)
and a front that calls it with the literal sizes ``m = 8, n = 6`` when ``A`` has them (every
dual-quaternion Jacobian has 8 rows and the book's arms have 6 joints), else with the array's
own.  With literal sizes LLVM unrolls the loops and keeps the sums in registers: the law plus one
pseudo-inverse went from 0.99 to 0.51 us.  The floating-point operations and their order are
the same in every specialisation, so the results are the same bits.
"""

import math

import numpy as np
from numba import njit

from ._kernels import NO_NRT

#: Largest ``(d_max / d_min)^2`` of the Cholesky pivots of ``A^T A`` for which the
#: normal equations are used (condition number of ``A^T A``); beyond it the SVD.
MAX_NORMAL_COND = 1e8


@njit(cache=True, inline="always")
def factor_normal(A, L, max_cond):
    """Cholesky factor ``L`` of ``A^T A`` (lower triangle, in place); False when (nearly) singular."""
    m, n = A.shape
    if m == 8 and n == 6:
        return _factor_normal(A, L, max_cond, 8, 6)
    return _factor_normal(A, L, max_cond, m, n)


@njit(cache=True, inline="always")
def _factor_normal(A, L, max_cond, m, n):
    for i in range(n):                      # (A^T A)_ij as dot products, summed in a register
        for j in range(i + 1):
            s = 0.0
            for k in range(m):
                s += A[k, i] * A[k, j]
            L[i, j] = s
    dmin = math.inf
    dmax = 0.0
    for j in range(n):
        s = L[j, j]
        for p in range(j):
            s -= L[j, p] * L[j, p]
        if not s > 0.0:
            return False
        d = math.sqrt(s)
        L[j, j] = d
        inv = 1.0 / d
        for i in range(j + 1, n):
            s = L[i, j]
            for p in range(j):
                s -= L[i, p] * L[j, p]
            L[i, j] = s * inv
        dmin = min(dmin, d)
        dmax = max(dmax, d)
    return dmin * dmin * max_cond > dmax * dmax


@njit(cache=True, inline="always")
def solve_factored(A, L, b, out):
    """``out = (A^T A)^-1 A^T b`` with ``L`` from :func:`factor_normal`."""
    m, n = A.shape
    if m == 8 and n == 6:
        _solve_factored(A, L, b, out, 8, 6)
    else:
        _solve_factored(A, L, b, out, m, n)


@njit(cache=True, inline="always")
def _solve_factored(A, L, b, out, m, n):
    for i in range(n):
        s = 0.0
        for k in range(m):
            s += A[k, i] * b[k]
        out[i] = s
    _chol_solve(L, out, n)


@njit(cache=True, inline="always")
def chol_solve(L, y):
    """``y <- (L L^T)^-1 y`` in place (``L`` lower triangular, from :func:`factor_normal`)."""
    if L.shape[0] == 6:
        _chol_solve(L, y, 6)
    else:
        _chol_solve(L, y, L.shape[0])


@njit(cache=True, inline="always")
def _chol_solve(L, y, n):
    for i in range(n):
        s = y[i]
        for p in range(i):
            s -= L[i, p] * y[p]
        y[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):
        s = y[i]
        for p in range(i + 1, n):
            s -= L[p, i] * y[p]
        y[i] = s / L[i, i]


# Compiled eagerly, with reference counting (it allocates): the kernels without it (law_into and the
# closed loops, ``NO_NRT``) can call a compiled function, but numba cannot compile one for them.
@njit("void(float64[:, ::1], float64[::1], float64[::1])", cache=True)
def _pinv_svd(A, b, out):
    out[:] = np.linalg.pinv(A) @ b


@njit(cache=True, inline="always")
def pinv_apply(A, L, b, out, max_cond):
    """``out = A^+ b``; returns 1 if the SVD fallback was used, else 0."""
    if factor_normal(A, L, max_cond):
        solve_factored(A, L, b, out)
        return 0
    _pinv_svd(A, b, out)
    return 1


@njit(cache=True, inline="always")
def matmul_into(T, J, A):
    """``A = T J`` for ``T`` (8, 8) and ``J`` (8, n)."""
    if J.shape[1] == 6:
        _matmul_into(T, J, A, 6)
    else:
        _matmul_into(T, J, A, J.shape[1])


@njit(cache=True, inline="always")
def _matmul_into(T, J, A, n):
    for i in range(8):
        for j in range(n):
            s = 0.0
            for k in range(8):
                s += T[i, k] * J[k, j]
            A[i, j] = s


@njit(**NO_NRT)
def law_into(x, J, x_d, T, KT, A, L, v, out, max_cond):
    """``out = (T J)^+ K T (x_d - x)`` (``KT = K @ T``); returns the SVD-fallback count (0 or 1)."""
    for i in range(8):
        s = 0.0
        for k in range(8):
            s += KT[i, k] * (x_d[k] - x[k])
        v[i] = s
    matmul_into(T, J, A)
    return pinv_apply(A, L, v, out, max_cond)


@njit(cache=True)
def law_one(x, J, x_d, T, K):
    """The law at one state: ``theta' (n,)`` and the fallback count."""
    n = J.shape[1]
    out = np.empty(n)
    A = np.empty((8, n))
    L = np.empty((n, n))
    v = np.empty(8)
    used = law_into(x, J, x_d, T, K @ T, A, L, v, out, MAX_NORMAL_COND)
    return out, used


@njit(cache=True)
def law_many(x, J, x_d, T, K):
    """The law at many states ``x (B, 8)``, ``J (B, 8, n)``: ``theta' (B, n)`` and the fallback count."""
    nb = x.shape[0]
    n = J.shape[2]
    out = np.empty((nb, n))
    A = np.empty((8, n))
    L = np.empty((n, n))
    v = np.empty(8)
    KT = K @ T
    used = 0
    for i in range(nb):
        used += law_into(x[i], np.ascontiguousarray(J[i]), x_d, T, KT, A, L, v, out[i], MAX_NORMAL_COND)
    return out, used


@njit(cache=True)
def law_jacobian(J_c, J_t, T, K):
    """``-(T J_c)^+ K T J_t``: the dominant (stiff) part of ``d theta'/dq`` (``d(x_d - x)/dq = -J_t``)."""
    n = J_c.shape[1]
    A = np.empty((8, n))
    matmul_into(T, J_c, A)
    R = K @ (T @ J_t)
    out = np.empty((n, n))
    L = np.empty((n, n))
    col = np.empty(n)
    if factor_normal(A, L, MAX_NORMAL_COND):
        for j in range(n):
            solve_factored(A, L, np.ascontiguousarray(R[:, j]), col)
            out[:, j] = -col
    else:
        out[:, :] = -(np.linalg.pinv(A) @ R)
    return out
