"""Kinematic control laws: the H-infinity law of Section IV and the baseline [11].

A controller is a callable ``controller(x_m, J, x_d) -> theta_dot (n,)``.
Besides that public call, each controller offers what the simulator needs:

- ``error(x_m, x_d)``: the error it drives to zero;
- ``error_model_gain``: the ``8 x 8`` gain ``K`` of its error model
  ``vec e' = -K vec e - B_w omega`` (the closed loop with ``N N^+ = I``);
- ``law_matrices(x_d)``: ``(T, K)`` with ``theta' = (T J)^+ K T (x_d - x_m)``
  (``T = H-(x_d) C8`` for the H-infinity law, ``T = I``, ``K = k I`` for the
  baseline), and ``law(x_d)``: a fast closure built by :func:`make_law`.

The pseudo-inverse.  ``__call__`` uses :func:`numpy.linalg.pinv` (SVD).  The
fast closure applies the pseudo-inverse through the normal equations
``(N^T N)^-1 N^T``, which is the same matrix whenever ``N`` (8 x n, n <= 8) has
full column rank, and falls back to the SVD when ``N^T N`` is singular or
badly conditioned (condition estimate above ``1e8``); the tests check the two
agree.
"""

import numpy as np

from . import algebra
from ._validation import as_array, as_dual_quaternion, as_unit_dual_quaternion
from .error import invariant_error
from ._control_kernels import law_batch, law_jacobian_kernel, law_kernel

__all__ = ["HInfController", "BaselineController"]

_C8_DIAG = np.array([1.0, -1, -1, -1, 1, -1, -1, -1])
_MAX_NORMAL_COND = 1e8


def _check_J(J):
    J = as_array(J, "J", ndim_min=2)
    if J.ndim != 2 or J.shape[0] != 8:
        raise ValueError(f"J must have shape (8, n), got {J.shape}")
    return J


def _pinv_solve(A, b):
    """``pinv(A) @ b`` for a tall ``A`` (8 x n); ``b`` a vector or a matrix.

    Normal equations by Cholesky when the Cholesky pivots say ``A^T A`` is
    well conditioned (pivot ratio squared below ``1e8``), else the SVD.
    """
    AtA = A.T @ A
    try:
        L = np.linalg.cholesky(AtA)
    except np.linalg.LinAlgError:
        return np.linalg.pinv(A) @ b
    d = np.diag(L)
    if d.min() ** 2 * _MAX_NORMAL_COND <= d.max() ** 2:
        return np.linalg.pinv(A) @ b
    y = np.linalg.solve(L, A.T @ b)
    return np.linalg.solve(L.T, y)


class HInfController:
    """The H-infinity law ``theta' = N^+ K vec e`` (Theorems 1, 2, Corollary 1).

    ``vec e`` is the invariant error of eq. (6) and ``N = H-(x_d) C8 J`` the
    error Jacobian of eq. (7).

    Parameters
    ----------
    K : array_like, shape (8, 8), or a :class:`~dqlib.designs.Design`
        The ``R^8`` gain.
    name : str, optional
        Defaults to the design's name.
    """

    def __init__(self, K, name=None):
        design_name = getattr(K, "name", None)
        K = getattr(K, "K", K)
        K = as_array(K, "K", ndim_min=2)
        if K.shape != (8, 8):
            raise ValueError(f"K must have shape (8, 8), got {K.shape}")
        self.K = K
        self.name = name or design_name or "H-infinity"

    @property
    def error_model_gain(self):
        """``K`` itself: with ``N N^+ = I`` the loop is ``vec e' = -K vec e - B_w omega``."""
        return self.K

    def error(self, x_m, x_d):
        """The invariant error ``vec e`` of eq. (6)."""
        return invariant_error(x_m, x_d)

    def __call__(self, x_m, J, x_d):
        """``theta' = pinv(N) K vec e`` with ``N = error_jacobian(x_d, J)``."""
        x_d = as_unit_dual_quaternion(x_d, "x_d")
        J = _check_J(J)
        T = algebra._haminus8(x_d) * _C8_DIAG[None, :]
        e = T @ (x_d - as_dual_quaternion(x_m, "x_m"))
        return np.linalg.pinv(T @ J) @ (self.K @ e)

    def law_matrices(self, x_d):
        """``(T, K)`` with ``theta' = (T J)^+ K T (x_d - x_m)``: ``T = H-(x_d) C8``."""
        x_d = as_unit_dual_quaternion(x_d, "x_d")
        return algebra._haminus8(x_d) * _C8_DIAG[None, :], self.K

    def law(self, x_d):
        """Fast closure ``(x_m, J, w=0) -> theta'`` for the simulator; see :func:`make_law`."""
        return make_law(x_d, *self.law_matrices(x_d))


class BaselineController:
    """The baseline of Adorno et al. [11]: ``theta' = J^+ k vec(x_d - x_m)``.

    The error is the plain ``R^8`` difference, not invariant under a change of
    base frame (DQ Robotics' ``DQ_PseudoinverseController``).

    Parameters
    ----------
    k : float
        Scalar gain, > 0.
    """

    def __init__(self, k, name=None):
        k = float(as_array(k, "k", ndim_min=0))
        if not k > 0:
            raise ValueError(f"the baseline gain k must be > 0, got {k}")
        self.k = k
        self.name = name or f"baseline [11], k = {k:.6g}"

    @property
    def error_model_gain(self):
        """``k I``: with ``J J^+ = I``, ``vec(x_d - x_m)' = -k vec(x_d - x_m) - B omega``;
        multiplied by the constant ``H-(x_d) C8`` this is ``vec e' = -k vec e - B_w omega``."""
        return self.k * np.eye(8)

    def error(self, x_m, x_d):
        """The ``R^8`` error ``vec(x_d - x_m)``."""
        return as_dual_quaternion(x_d, "x_d") - as_dual_quaternion(x_m, "x_m")

    def __call__(self, x_m, J, x_d):
        """``theta' = pinv(J) k vec(x_d - x_m)``."""
        J = _check_J(J)
        return np.linalg.pinv(J) @ (self.k * self.error(x_m, x_d))

    def law_matrices(self, x_d):
        """``(T, K) = (I, k I)``: ``theta' = J^+ k (x_d - x_m)``."""
        return np.eye(8), self.k * np.eye(8)

    def law(self, x_d):
        """Fast closure ``(x_m, J, w=0) -> theta'`` for the simulator; see :func:`make_law`."""
        return make_law(as_unit_dual_quaternion(x_d, "x_d"), *self.law_matrices(x_d))


def make_law(x_d, T, K):
    """Closures for ``theta' = (T J)^+ K T (x_d - x_m) + J^+ w`` (numba, SVD fallback).

    Returns
    -------
    law : callable ``(x_m, J, w=None) -> theta'``
    jacobian : callable ``J -> -(T J)^+ K T J`` (the stiff part of ``d theta'/dq``)
    """
    x_d = np.ascontiguousarray(x_d, dtype=float)
    T = np.ascontiguousarray(T, dtype=float)
    K = np.ascontiguousarray(K, dtype=float)
    zero = np.zeros(8)

    def law(x_m, J, w=None):
        w = zero if w is None else w
        out, ok = law_kernel(x_m, J, x_d, T, K, w, _MAX_NORMAL_COND)
        if ok:
            return out
        return np.linalg.pinv(T @ J) @ (K @ (T @ (x_d - x_m))) + np.linalg.pinv(J) @ w

    def jacobian(J):
        out, ok = law_jacobian_kernel(J, T, K, _MAX_NORMAL_COND)
        if ok:
            return out
        A = T @ J
        return -np.linalg.pinv(A) @ K @ A

    def batch(x_m, J):
        out, ok = law_batch(np.ascontiguousarray(x_m), np.ascontiguousarray(J), x_d, T, K, _MAX_NORMAL_COND)
        for i in np.flatnonzero(~ok):
            out[i] = law(x_m[i], J[i])
        return out

    law.jacobian = jacobian
    law.batch = batch
    return law
