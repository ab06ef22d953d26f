"""The invariant dual-quaternion error and its dynamics (Section IV-A).

With ``x_e = x_m* x_d`` (eq. (4)) the paper's error is ``e = 1 - x_e``
(eq. (5)); in ``R^8`` (eq. (6))::

    vec e = H-(x_d) C8 vec(x_d - x_m),

its time derivative along the kinematics (2) is ``vec e' = -N theta'`` with
``N = H-(x_d) C8 J`` (eq. (7)), and with the disturbed kinematics (3)
``vec e' = -N theta' - B_w omega`` with ``B_w = H-(x_d) C8 B`` (eq. (8)).

``H-`` is the right Hamilton operator, ``vec(a b) = H-(b) vec a`` (the paper
prints it as a barred ``H``).
"""

import numpy as np

from . import algebra
from ._validation import as_array, as_dual_quaternion, as_unit_dual_quaternion

__all__ = ["invariant_error", "error_jacobian", "disturbance_gain", "position_error"]

_C8_DIAG = np.array([1.0, -1, -1, -1, 1, -1, -1, -1])


def invariant_error(x_m, x_d):
    """Invariant error ``vec e = vec(1 - x_m* x_d)``, eqs. (4)--(6).

    Computed as ``H-(x_d) C8 vec(x_d - x_m)`` (eq. (6)), which equals the
    definition exactly in exact arithmetic for unit ``x_d`` (``x_d* x_d = 1``).

    Parameters
    ----------
    x_m, x_d : array_like, shape (..., 8)
        Measured and desired unit dual quaternions; they broadcast.

    Returns
    -------
    numpy.ndarray, shape (..., 8)

    Raises
    ------
    ValueError
        On a wrong shape, non-finite entries, or a non-unit ``x_d``.
    """
    x_m = as_dual_quaternion(x_m, "x_m")
    x_d = as_unit_dual_quaternion(x_d, "x_d")
    diff = (x_d - x_m) * _C8_DIAG
    return algebra._mul(diff, np.broadcast_to(x_d, diff.shape))


def error_jacobian(x_d, J):
    """Error Jacobian ``N = H-(x_d) C8 J`` of eq. (7), ``vec e' = -N theta'``.

    Parameters
    ----------
    x_d : array_like, shape (..., 8)
        Desired unit dual quaternion.
    J : array_like, shape (..., 8, n)
        Analytical Jacobian of eq. (2).

    Returns
    -------
    numpy.ndarray, shape (..., 8, n)
    """
    x_d = as_unit_dual_quaternion(x_d, "x_d")
    J = as_array(J, "J", ndim_min=2)
    if J.shape[-2] != 8:
        raise ValueError(f"J must have shape (..., 8, n), got {J.shape}")
    return algebra._haminus8(x_d) @ (_C8_DIAG[:, None] * J)


def disturbance_gain(x_d, B):
    """Disturbance matrix ``B_w = H-(x_d) C8 B`` of eq. (8).

    Parameters
    ----------
    x_d : array_like, shape (8,)
        Desired unit dual quaternion.
    B : array_like, shape (8,) or (8, m)
        Disturbance input matrix of eq. (3); a vector is read as one column.

    Returns
    -------
    numpy.ndarray, shape (8, m)
    """
    x_d = as_unit_dual_quaternion(x_d, "x_d")
    if x_d.ndim != 1:
        raise ValueError(f"x_d must have shape (8,), got {x_d.shape}")
    B = as_array(B, "B")
    if B.ndim == 1:
        B = B[:, None]
    if B.ndim != 2 or B.shape[0] != 8 or B.shape[1] < 1:
        raise ValueError(f"B must have shape (8,) or (8, m), got {B.shape}")
    return algebra._haminus8(x_d) @ (_C8_DIAG[:, None] * B)


def position_error(x_m, x_d):
    """Decoupled position error ``e_p = p_d - p_m`` of eq. (16) (not invariant).

    Parameters
    ----------
    x_m, x_d : array_like, shape (..., 8)
        Unit dual quaternions.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
    """
    x_m = as_unit_dual_quaternion(x_m, "x_m")
    x_d = as_unit_dual_quaternion(x_d, "x_d")
    return algebra._translation(x_d) - algebra._translation(x_m)
