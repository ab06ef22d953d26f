"""Input checks used at the public boundary of :mod:`dqlib`.

Every public function converts its arguments with these helpers, so a caller
who passes a wrong shape, a non-finite value or a non-unit pose gets a
``ValueError`` that names the argument and the problem, never an
``IndexError`` from deep inside a computation.
"""

import numpy as np

from ._kernels import all_finite as _all_finite

#: Tolerance for "unit" dual quaternions: ``2**20`` machine epsilons
#: (about 2.3e-10).  A product of ``m`` unit dual quaternions drifts from the
#: unit manifold by roughly ``m`` epsilons, so this admits chains of about a
#: million products (long simulations) while still rejecting poses typed in
#: with a few decimals (the paper prints 3, an error of ~1e-3).
UNIT_TOLERANCE = 2.0**20 * np.finfo(float).eps


def as_array(x, name, last_dim=None, ndim_min=1, check_finite=True):
    """Return ``x`` as a float array, checking its trailing dimension and finiteness.

    Parameters
    ----------
    x : array_like
        The value to check.
    name : str
        The argument's name, used in error messages.
    last_dim : int, optional
        Required size of the last axis.
    ndim_min : int, optional
        Minimum number of dimensions.
    check_finite : bool, optional
        Whether to reject NaN and infinite entries here (callers that check
        finiteness in a compiled kernel pass ``False``).

    Returns
    -------
    numpy.ndarray
        ``x`` converted to ``float64`` (not copied if it already is).

    Raises
    ------
    ValueError
        If ``x`` is not real-valued numeric, has too few dimensions or the wrong
        trailing dimension, or holds NaN or infinite entries.
    """
    if np.iscomplexobj(x):
        raise ValueError(f"{name} must be real-valued, got a complex array")
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a numeric array, got {type(x).__name__}") from exc
    if arr.ndim < ndim_min:
        raise ValueError(f"{name} must have at least {ndim_min} dimension(s), got shape {arr.shape}")
    if last_dim is not None and arr.shape[-1] != last_dim:
        raise ValueError(
            f"{name} must have shape (..., {last_dim}), got shape {arr.shape}"
        )
    if check_finite and not all_finite(arr):
        raise ValueError(f"{name} contains non-finite values (NaN or inf)")
    return arr


def all_finite(arr):
    """Whether every entry of the float array ``arr`` is finite.

    A compiled loop (:func:`dqlib._kernels.all_finite`): ~0.5 us on a short
    vector, against ~3 us for NumPy's ``isfinite(arr).all()``.
    """
    return _all_finite(np.ascontiguousarray(arr).reshape(-1))


def as_dual_quaternion(x, name="x"):
    """Return ``x`` as an array of dual quaternions of shape ``(..., 8)``."""
    return as_array(x, name, last_dim=8)


def as_quaternion(x, name="q"):
    """Return ``x`` as an array of quaternions of shape ``(..., 4)``."""
    return as_array(x, name, last_dim=4)


def unit_residual(x):
    """Distance of dual quaternions ``x`` from the unit condition ``x* x = 1``.

    For ``x = P + eps D`` the condition is ``|P| = 1`` and ``P . D = 0``;
    the residual is ``max(| |P|^2 - 1 |, 2 |P . D|)``, the largest entry of
    ``x* x - 1``.
    """
    primary, dual = x[..., :4], x[..., 4:]
    return np.maximum(
        np.abs(np.sum(primary * primary, axis=-1) - 1.0),
        2.0 * np.abs(np.sum(primary * dual, axis=-1)),
    )


def as_unit_dual_quaternion(x, name="x", tol=UNIT_TOLERANCE):
    """Return ``x`` as an array of unit dual quaternions, or raise ``ValueError``.

    Raises
    ------
    ValueError
        If any entry of ``x* x - 1`` exceeds ``tol`` in magnitude; the message
        gives the worst residual and the tolerance, and suggests
        :func:`dqlib.normalize`.
    """
    arr = as_dual_quaternion(x, name)
    residual = unit_residual(arr)
    worst = float(np.max(residual)) if residual.size else 0.0
    if worst > tol:
        raise ValueError(
            f"{name} must be a unit dual quaternion (x* x = 1): largest residual "
            f"{worst:.3e} exceeds the tolerance {tol:.3e}; use dqlib.normalize(x) "
            "if the input was rounded"
        )
    return arr
