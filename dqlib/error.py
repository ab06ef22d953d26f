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


from . import algebra
from ._validation import (as_array, as_broadcast_shape, as_disturbance_matrix, as_dual_quaternion,
                          as_unit_dual_quaternion)
from .algebra import C8_DIAG

__all__ = ["invariant_error", "error_jacobian", "disturbance_gain", "position_error"]


def invariant_error(x_m, x_d):
    """Invariant error ``vec e = vec(1 - x_m* x_d)``, eqs. (4)--(6).

    Computed as ``H-(x_d) C8 vec(x_d - x_m)`` (eq. (6)), which equals the
    definition exactly in exact arithmetic for unit ``x_d`` (``x_d* x_d = 1``).

    Parameters
    ----------
    x_m : array_like, shape (..., 8)
        Measured dual quaternion (unit in use; not checked, so that the error
        of a drifted pose can still be computed).
    x_d : array_like, shape (..., 8)
        Desired unit dual quaternion; its leading shape broadcasts with
        ``x_m``'s.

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
    as_broadcast_shape([x_m, x_d], ["x_m", "x_d"], core_dims=1)
    diff = (x_d - x_m) * C8_DIAG
    return algebra._mul(diff, x_d)


def error_jacobian(x_d, J):
    """Error Jacobian ``N = H-(x_d) C8 J`` of eq. (7), ``vec e' = -N theta'``.

    Parameters
    ----------
    x_d : array_like, shape (..., 8)
        Desired unit dual quaternion.
    J : array_like, shape (..., 8, n)
        Analytical Jacobian of eq. (2).  The leading shapes of ``x_d`` and
        ``J`` broadcast.

    Returns
    -------
    numpy.ndarray, shape (..., 8, n)

    Raises
    ------
    ValueError
        On a wrong shape, non-finite entries, a non-unit ``x_d`` or leading
        shapes that do not broadcast.
    """
    x_d = as_unit_dual_quaternion(x_d, "x_d")
    J = as_array(J, "J", ndim_min=2)
    if J.shape[-2] != 8:
        raise ValueError(f"J must have shape (..., 8, n), got shape {J.shape}")
    as_broadcast_shape([x_d[..., None], J], ["x_d", "J"], core_dims=2)
    return algebra._haminus8(x_d) @ (C8_DIAG[:, None] * J)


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

    Raises
    ------
    ValueError
        On a wrong shape, non-finite entries or a non-unit ``x_d``.
    """
    x_d = as_unit_dual_quaternion(x_d, "x_d")
    if x_d.ndim != 1:
        raise ValueError(f"x_d must have shape (8,), got shape {x_d.shape}")
    B = as_disturbance_matrix(B, "B")
    return algebra._haminus8(x_d) @ (C8_DIAG[:, None] * B)


def position_error(x_m, x_d):
    """Decoupled position error ``e_p = p_d - p_m`` of eq. (16) (not invariant).

    Parameters
    ----------
    x_m : array_like, shape (..., 8)
        Measured unit dual quaternion.
    x_d : array_like, shape (..., 8)
        Desired unit dual quaternion.

    Returns
    -------
    numpy.ndarray, shape (..., 3)

    Raises
    ------
    ValueError
        On a wrong shape, non-unit poses or leading shapes that do not
        broadcast.
    """
    x_m = as_unit_dual_quaternion(x_m, "x_m")
    x_d = as_unit_dual_quaternion(x_d, "x_d")
    as_broadcast_shape([x_m, x_d], ["x_m", "x_d"], core_dims=1)
    return algebra._translation(x_d) - algebra._translation(x_m)
