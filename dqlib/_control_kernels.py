"""numba kernels of the control laws (internal; used by the simulator).

``law_kernel`` computes ``theta' = A^+ K T (x_d - x) + J^+ w`` with
``A = T J``: the H-infinity law has ``T = H-(x_d) C8``, the baseline [11]
``T = I``, ``K = k I``.  The pseudo-inverses are applied through the normal
equations with a Cholesky factorisation, valid when ``A`` and ``J`` have full
column rank; the kernel reports failure (returns False) when a Cholesky pivot
ratio squared falls below ``1 / max_cond`` so the caller can fall back to the
SVD.
"""

import numpy as np
from numba import njit


@njit(cache=True)
def _cholesky_solve(A, rhs, max_cond):
    """Solve ``(A^T A) X = A^T rhs`` in place of ``rhs``'s shape; returns (X, ok)."""
    n = A.shape[1]
    k = rhs.shape[1]
    M = A.T @ A
    L = np.zeros((n, n))
    for j in range(n):
        s = M[j, j]
        for p in range(j):
            s -= L[j, p] * L[j, p]
        if s <= 0.0:
            return np.zeros((n, k)), False
        L[j, j] = np.sqrt(s)
        for i in range(j + 1, n):
            s = M[i, j]
            for p in range(j):
                s -= L[i, p] * L[j, p]
            L[i, j] = s / L[j, j]
    dmin = L[0, 0]
    dmax = L[0, 0]
    for j in range(n):
        dmin = min(dmin, L[j, j])
        dmax = max(dmax, L[j, j])
    if dmin * dmin * max_cond <= dmax * dmax:
        return np.zeros((n, k)), False
    Y = A.T @ rhs
    for c in range(k):
        for i in range(n):
            s = Y[i, c]
            for p in range(i):
                s -= L[i, p] * Y[p, c]
            Y[i, c] = s / L[i, i]
        for i in range(n - 1, -1, -1):
            s = Y[i, c]
            for p in range(i + 1, n):
                s -= L[p, i] * Y[p, c]
            Y[i, c] = s / L[i, i]
    return Y, True


@njit(cache=True)
def law_kernel(x, J, x_d, T, K, w, max_cond):
    """``(theta', ok)`` with ``theta' = (TJ)^+ K T (x_d - x) + J^+ w``."""
    A = T @ J
    v = K @ (T @ (x_d - x))
    sol, ok = _cholesky_solve(A, v.reshape(-1, 1), max_cond)
    if not ok:
        return sol[:, 0], False
    if np.any(w != 0.0):
        dist, ok2 = _cholesky_solve(J, w.reshape(-1, 1), max_cond)
        if not ok2:
            return sol[:, 0], False
        return sol[:, 0] + dist[:, 0], True
    return sol[:, 0], True


@njit(cache=True)
def law_jacobian_kernel(J, T, K, max_cond):
    """``(-(TJ)^+ K T J, ok)``: the dominant part of ``d theta'/dq`` (``d(x_d - x)/dq = -J``)."""
    A = T @ J
    sol, ok = _cholesky_solve(A, K @ A, max_cond)
    return -sol, ok


@njit(cache=True)
def law_batch(x, J, x_d, T, K, max_cond):
    """``law_kernel`` without disturbance over a batch; returns (theta' (B, n), ok (B,))."""
    nb = x.shape[0]
    n = J.shape[2]
    out = np.zeros((nb, n))
    ok = np.zeros(nb, dtype=np.bool_)
    zero = np.zeros(8)
    for i in range(nb):
        out[i], ok[i] = law_kernel(x[i], np.ascontiguousarray(J[i]), x_d, T, K, zero, max_cond)
    return out, ok
