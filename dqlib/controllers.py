"""Kinematic control laws: the H-infinity law of Section IV and the baseline [11], one protocol.

Every controller is a :class:`KinematicController` (as DQ Robotics has one
``DQ_KinematicController`` base for its ``DQ_PseudoinverseController``):

- ``compute_setpoint_control_signal(x_m, J, x_d) -> theta_dot (n,)``: the
  per-step call (``controller(x_m, J, x_d)`` is the same);
- ``compute_many(x_m, J, x_d) -> theta_dot (B, n)``: the same over a batch;
- ``law_matrices(x_d) -> (T, K)`` with ``theta' = (T J)^+ K T (x_d - x_m)``
  (``T = H-(x_d) C8`` for the H-infinity law; ``T = I``, ``K = k I`` for the
  baseline): all a compiled simulator needs;
- ``error(x_m, x_d)``: the error it drives to zero;
- ``error_model_gain``: the ``8 x 8`` gain of its error model
  ``vec e' = -K vec e - B_w omega`` (the closed loop with ``N N^+ = I``).

One implementation of the law: the numba kernel of
:mod:`dqlib._control_kernels` (normal equations by Cholesky; the SVD
pseudo-inverse when ``(T J)^T (T J)`` is singular or its condition number
exceeds ``1e8``).  A plain-NumPy reference lives in the tests.

:func:`as_controller` is the one place that decides what "a design, a
controller or a matrix" is.
"""

import numpy as np

from . import algebra
from ._control_kernels import law_many, law_one
from ._validation import as_array, as_dual_quaternion, as_unit_dual_quaternion
from .error import invariant_error

__all__ = ["KinematicController", "HInfController", "BaselineController", "as_controller"]



def _check_J(J, n=None):
    J = as_array(J, "J", ndim_min=2)
    if J.shape[-2] != 8 or (n is not None and J.shape[-1] != n):
        raise ValueError(f"J must have shape (8, n), got {J.shape}")
    return J


def _check_x_d(x_d):
    x_d = as_unit_dual_quaternion(x_d, "x_d")
    if x_d.shape != (8,):
        raise ValueError(f"x_d must have shape (8,), got {x_d.shape}")
    return x_d


def hinf_T(x_d):
    """``T = H-(x_d) C8``: ``vec e = T vec(x_d - x_m)`` (eq. (6)) and ``N = T J`` (eq. (7)).

    Parameters
    ----------
    x_d : array_like, shape (8,)
        The desired pose.
    """
    return np.ascontiguousarray(algebra.haminus8(x_d) * algebra.C8_DIAG[None, :])


class KinematicController:
    """Base of the kinematic controllers: ``theta' = (T J)^+ K T (x_d - x_m)``.

    Subclasses define :meth:`law_matrices`, :meth:`error` and
    :attr:`error_model_gain`; the per-step call and its batch form are shared
    and run the compiled kernel.
    """

    name = "kinematic controller"

    def law_matrices(self, x_d):
        """``(T, K)``, both ``(8, 8)``, with ``theta' = (T J)^+ K T (x_d - x_m)``.

        Parameters
        ----------
        x_d : array_like, shape (8,)
            The desired pose.
        """
        raise NotImplementedError

    @property
    def error_model_gain(self):
        """The ``(8, 8)`` gain of the error model ``vec e' = -K vec e - B_w omega``."""
        raise NotImplementedError

    def error(self, x_m, x_d):
        """The error the law drives to zero.

        Parameters
        ----------
        x_m, x_d : array_like, shape (8,)
            The measured and the desired pose.
        """
        raise NotImplementedError

    def compute_setpoint_control_signal(self, x_m, J, x_d):
        """Joint velocity ``theta' (n,)`` at the measured pose ``x_m`` (8,) and Jacobian ``J`` (8, n).

        Parameters
        ----------
        x_m : array_like, shape (8,)
        J : array_like, shape (8, n)
        x_d : array_like, shape (8,)
            The desired pose (a unit dual quaternion).

        Returns
        -------
        numpy.ndarray, shape (n,)
        """
        x_d = _check_x_d(x_d)
        x_m = as_dual_quaternion(x_m, "x_m")
        if x_m.shape != (8,):
            raise ValueError(f"x_m must have shape (8,), got {x_m.shape}")
        J = _check_J(J)
        if J.ndim != 2:
            raise ValueError(f"J must have shape (8, n), got {J.shape}")
        T, K = self.law_matrices(x_d)
        out, _ = law_one(np.ascontiguousarray(x_m), np.ascontiguousarray(J), x_d, T, K)
        return out

    def __call__(self, x_m, J, x_d):
        """Same as :meth:`compute_setpoint_control_signal`.

        Parameters
        ----------
        x_m, J, x_d
            As for :meth:`compute_setpoint_control_signal`.
        """
        return self.compute_setpoint_control_signal(x_m, J, x_d)

    def compute_many(self, x_m, J, x_d):
        """The law at many states: ``x_m`` (B, 8), ``J`` (B, 8, n) -> ``theta'`` (B, n).

        Parameters
        ----------
        x_m : array_like, shape (B, 8)
        J : array_like, shape (B, 8, n)
        x_d : array_like, shape (8,)
            The desired pose.
        """
        x_d = _check_x_d(x_d)
        x_m = as_dual_quaternion(x_m, "x_m")
        J = _check_J(J)
        if x_m.ndim != 2 or J.ndim != 3 or J.shape[0] != x_m.shape[0]:
            raise ValueError(f"x_m (B, 8) and J (B, 8, n) must match, got {x_m.shape} and {J.shape}")
        T, K = self.law_matrices(x_d)
        out, _ = law_many(np.ascontiguousarray(x_m), np.ascontiguousarray(J), x_d, T, K)
        return out


class HInfController(KinematicController):
    """The H-infinity law ``theta' = N^+ K vec e`` (Theorems 1, 2, Corollary 1).

    ``vec e`` is the invariant error of eq. (6) and ``N = H-(x_d) C8 J`` the
    error Jacobian of eq. (7).

    Parameters
    ----------
    K : array_like, shape (8, 8), or a :class:`~dqlib.designs.Design`
        The ``R^8`` gain (copied: later changes to the caller's array do not
        change the controller).
    name : str, optional
        Defaults to the design's name.
    """

    def __init__(self, K, name=None):
        design_name = getattr(K, "name", None)
        K = getattr(K, "K", K)
        K = as_array(K, "K", ndim_min=2)
        if K.shape != (8, 8):
            raise ValueError(f"K must have shape (8, 8), got {K.shape}")
        self._K = np.array(K, dtype=float, order="C")
        self._K.flags.writeable = False
        self.name = name or design_name or "H-infinity"

    @property
    def K(self):
        """The gain (a read-only copy of the one given)."""
        return self._K

    @property
    def error_model_gain(self):
        """``K`` itself: with ``N N^+ = I`` the loop is ``vec e' = -K vec e - B_w omega``."""
        return self._K

    def error(self, x_m, x_d):
        """The invariant error ``vec e = H-(x_d) C8 vec(x_d - x_m)`` of eq. (6)."""
        return invariant_error(x_m, x_d)

    def law_matrices(self, x_d):
        """``(T, K)`` with ``theta' = (T J)^+ K T (x_d - x_m)``: ``T = H-(x_d) C8``."""
        return hinf_T(_check_x_d(x_d)), self._K


class BaselineController(KinematicController):
    """The baseline of Adorno et al. [11]: ``theta' = J^+ k vec(x_d - x_m)``.

    The error is the plain ``R^8`` difference, not invariant under a change of
    base frame (DQ Robotics' ``DQ_PseudoinverseController``).

    Parameters
    ----------
    k : float
        Scalar gain, > 0.
    name : str, optional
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

    def law_matrices(self, x_d):
        """``(T, K) = (I, k I)``: ``theta' = J^+ k (x_d - x_m)``."""
        _check_x_d(x_d)
        return np.eye(8), self.k * np.eye(8)


def as_controller(obj):
    """A :class:`KinematicController` from a controller, a design or an ``(8, 8)`` gain.

    - a :class:`KinematicController` is returned as is;
    - an object with a ``K`` attribute (a :class:`~dqlib.designs.Design`) gives
      ``HInfController(obj)``;
    - an ``(8, 8)`` array gives ``HInfController(array)`` (the error model of
      any gain matrix is that of the H-infinity law with that gain).

    Parameters
    ----------
    obj : KinematicController, Design or array_like (8, 8)

    Raises
    ------
    ValueError
        For an array that is not ``(8, 8)``.
    TypeError
        For anything else (e.g. a scalar: use ``BaselineController(k)``).
    """
    if isinstance(obj, KinematicController):
        return obj
    if hasattr(obj, "K"):
        return HInfController(obj)
    if isinstance(obj, (np.ndarray, list, tuple)):
        return HInfController(obj)       # ValueError naming K unless (8, 8)
    raise TypeError(f"expected a KinematicController, a Design or an (8, 8) gain, got {type(obj).__name__} "
                    "(for the baseline [11] with gain k, pass BaselineController(k))")
