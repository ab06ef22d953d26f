"""Input checks used at the public boundary of :mod:`dqlib`: the only copy of each.

Every public function converts its arguments with these checkers, so a caller
who passes a wrong shape, a ragged list, a non-finite value or a non-unit pose
gets a ``ValueError`` (or a ``TypeError`` for a value of the wrong kind) whose
message names the argument and says what is expected, never an ``IndexError``
or a broadcasting error from deep inside NumPy, SciPy or numba.

The checkers are plain NumPy (``np.isfinite(x).all()`` costs about a
microsecond on a short vector, well inside the per-call budget of the
kinematics).

===============================  ===============================================
checker                          returns
===============================  ===============================================
:func:`as_array`                 float array, finite, optional trailing size
:func:`check_shape`              float array of a given shape (``None`` = any)
:func:`as_dual_quaternion`       ``(..., 8)`` float array
:func:`as_quaternion`            ``(..., 4)`` float array
:func:`as_unit_dual_quaternion`  ``(..., 8)`` unit dual quaternions
:func:`as_disturbance_matrix`    ``(rows, m)`` from ``(rows,)`` or ``(rows, m)``
:func:`as_gain_matrix`           a new ``(n, n)`` float array
:func:`as_times`                 strictly increasing finite 1-D time grid
:func:`as_positive_scalar`       a finite Python float ``> lower``
:func:`as_broadcast_shape`       the common leading shape of several arrays
===============================  ===============================================
"""

import math
import numbers

import numpy as np

__all__ = [
    "UNIT_TOLERANCE",
    "as_array",
    "check_shape",
    "as_dual_quaternion",
    "as_quaternion",
    "as_unit_dual_quaternion",
    "unit_residual",
    "as_disturbance_matrix",
    "as_gain_matrix",
    "as_times",
    "as_positive_scalar",
    "as_broadcast_shape",
    "as_delay",
    "as_speed_limits",
    "as_noise_sizes",
]

#: Tolerance for "unit" dual quaternions: ``2**20`` machine epsilons
#: (about 2.3e-10), relative to the size of the pose.  A product of ``m`` unit
#: dual quaternions drifts from the unit manifold by roughly ``m`` epsilons
#: (times the size of the dual part, half the translation, for the dual
#: condition ``P . D = 0``), so this admits chains of about a million products
#: (long simulations) and poses with large translations built by dqlib itself,
#: while still rejecting poses typed in with a few decimals (the paper prints 3,
#: an error of ~1e-3).
UNIT_TOLERANCE = 2.0**20 * np.finfo(float).eps

_FLOAT = np.dtype(np.float64)


def as_array(x, name, last_dim=None, ndim_min=1):
    """Return ``x`` as a finite float array, checking its trailing dimension.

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

    Returns
    -------
    numpy.ndarray
        ``x`` converted to ``float64`` (not copied if it already is).

    Raises
    ------
    ValueError
        If ``x`` is None, a string, complex or otherwise not real numeric, is
        ragged, has too few dimensions or the wrong trailing dimension, or holds
        NaN or infinite entries (one exception type for every bad array, as
        before; ``TypeError`` is kept for arguments of the wrong kind that are
        not arrays, such as ``rng``).
    """
    if type(x) is np.ndarray and x.dtype == _FLOAT:
        arr = x                                            # the common case, checked below
    else:
        arr = _convert(x, name)
    if arr.ndim < ndim_min:
        raise ValueError(f"{name} must have at least {ndim_min} dimension(s), got shape {arr.shape}")
    if last_dim is not None and (arr.ndim == 0 or arr.shape[-1] != last_dim):
        raise ValueError(f"{name} must have shape (..., {last_dim}), got shape {arr.shape}")
    if not _all_finite(arr):
        raise ValueError(f"{name} contains non-finite values (NaN or inf)")
    return arr


def _all_finite(arr):
    # Plain Python for short arrays (a pose, a configuration: ~0.4 us against ~1 us for
    # np.isfinite(arr).all()), NumPy for the rest.
    if arr.size <= 32:
        return all(map(math.isfinite, arr.ravel().tolist()))
    return bool(np.isfinite(arr).all())


def _convert(x, name):
    if x is None or isinstance(x, (str, bytes)):
        raise ValueError(f"{name} must be a numeric array, got {type(x).__name__}")
    try:
        arr = x if type(x) is np.ndarray else np.asarray(x)
        if np.iscomplexobj(arr):
            raise ValueError(f"{name} must be real-valued, got a complex array")
        arr = np.asarray(arr, dtype=float)
    except (TypeError, ValueError) as exc:
        if "real-valued" in str(exc):
            raise
        if "inhomogeneous" in str(exc) or "setting an array element with a sequence" in str(exc):
            raise ValueError(f"{name} must be a rectangular numeric array; got a ragged nested list") from exc
        raise ValueError(f"{name} must be a numeric array, got {type(x).__name__} ({exc})") from exc
    return arr


def check_shape(x, name, shape):
    """Return ``x`` as a finite float array of the given shape.

    Parameters
    ----------
    x : array_like
        The value to check.
    name : str
        The argument's name, used in error messages.
    shape : tuple of (int or None)
        Required shape; a ``None`` entry admits any size along that axis.

    Returns
    -------
    numpy.ndarray

    Raises
    ------
    ValueError
        If ``x`` is not real numeric, the number of dimensions or a fixed size
        differs, or ``x`` is not finite.

    Examples
    --------
    >>> check_shape([[1, 2, 3]], "J", (None, 3)).shape
    (1, 3)
    """
    arr = as_array(x, name, ndim_min=0)
    want = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"
    if arr.ndim != len(shape) or any(s is not None and s != k for s, k in zip(shape, arr.shape)):
        raise ValueError(f"{name} must have shape {want}, got shape {arr.shape}")
    return arr


def as_dual_quaternion(x, name="x"):
    """Return ``x`` as an array of dual quaternions of shape ``(..., 8)``.

    Parameters
    ----------
    x : array_like
        The value to check.
    name : str, optional
        The argument's name, used in error messages.

    Returns
    -------
    numpy.ndarray, shape (..., 8)
    """
    return as_array(x, name, last_dim=8)


def as_quaternion(x, name="q"):
    """Return ``x`` as an array of quaternions of shape ``(..., 4)``.

    Parameters
    ----------
    x : array_like
        The value to check.
    name : str, optional
        The argument's name, used in error messages.

    Returns
    -------
    numpy.ndarray, shape (..., 4)
    """
    return as_array(x, name, last_dim=4)


def unit_residual(x):
    """Distance of dual quaternions ``x`` from the unit condition ``x* x = 1``.

    For ``x = P + eps D`` the condition is ``|P| = 1`` and ``P . D = 0``.  The
    residual is ``max(| |P|^2 - 1 |, 2 |P . D| / max(1, |D|))``: the primary
    condition absolutely, the dual one relative to the size of the dual part
    (``|D| = |p| / 2`` for a translation ``p``), because rounding leaves
    ``P . D`` an error of a few epsilons times ``|D|``.

    Parameters
    ----------
    x : numpy.ndarray, shape (..., 8)
        Dual quaternions (not checked).

    Returns
    -------
    numpy.ndarray, shape (...)
    """
    primary, dual = x[..., :4], x[..., 4:]
    dual_size = np.maximum(1.0, np.sqrt(np.sum(dual * dual, axis=-1)))
    return np.maximum(
        np.abs(np.sum(primary * primary, axis=-1) - 1.0),
        2.0 * np.abs(np.sum(primary * dual, axis=-1)) / dual_size,
    )


def as_unit_dual_quaternion(x, name="x", tol=UNIT_TOLERANCE):
    """Return ``x`` as an array of unit dual quaternions, or raise ``ValueError``.

    Parameters
    ----------
    x : array_like, shape (..., 8)
        The value to check.
    name : str, optional
        The argument's name, used in error messages.
    tol : float, optional
        Largest admitted :func:`unit_residual`.

    Returns
    -------
    numpy.ndarray, shape (..., 8)

    Raises
    ------
    ValueError
        If the :func:`unit_residual` of any entry exceeds ``tol``; the message
        gives the worst residual and the tolerance, and suggests
        :func:`dqlib.normalize`.
    """
    arr = as_dual_quaternion(x, name)
    residual = unit_residual(arr)
    worst = float(np.max(residual)) if residual.size else 0.0
    if worst > tol:
        raise ValueError(
            f"{name} must be a unit dual quaternion (x* x = 1): largest residual "
            f"{worst:.3e} exceeds the tolerance {tol:.3e}; use dqlib.normalize({name}) "
            "if the input was rounded"
        )
    return arr


def as_disturbance_matrix(B, name="B", rows=8):
    """Return a disturbance matrix of shape ``(rows, m)``; a vector is one column.

    Parameters
    ----------
    B : array_like, shape (rows,) or (rows, m)
        The disturbance input matrix (``B`` of eq. (3), ``B_w`` of eq. (8)).
    name : str, optional
        The argument's name, used in error messages.
    rows : int, optional
        Required number of rows.

    Returns
    -------
    numpy.ndarray, shape (rows, m)

    Raises
    ------
    ValueError
        On another shape, zero columns or non-finite entries.

    Examples
    --------
    >>> as_disturbance_matrix([1.0] * 8).shape
    (8, 1)
    """
    arr = as_array(B, name)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2 or arr.shape[0] != rows or arr.shape[1] < 1:
        raise ValueError(f"{name} must have shape ({rows},) or ({rows}, m) with m >= 1, got shape {np.shape(B)}")
    return arr


def as_gain_matrix(K, name="K", n=8):
    """Return a new ``(n, n)`` float copy of the gain matrix ``K``.

    The copy means a caller who edits their array afterwards does not change
    whatever stored the gain.

    Parameters
    ----------
    K : array_like, shape (n, n)
        The gain.
    name : str, optional
        The argument's name, used in error messages.
    n : int, optional
        Required size.

    Returns
    -------
    numpy.ndarray, shape (n, n)

    Raises
    ------
    ValueError
        If ``K`` is not real numeric, has another shape or non-finite entries.
    """
    return check_shape(K, name, (n, n)).copy()


def as_times(t, name="t_eval"):
    """Return a strictly increasing, finite 1-D time grid with at least two times.

    Parameters
    ----------
    t : array_like, shape (T,)
        Times in seconds.
    name : str, optional
        The argument's name, used in error messages.

    Returns
    -------
    numpy.ndarray, shape (T,)

    Raises
    ------
    ValueError
        If ``t`` is not 1-D, has fewer than two entries, is not finite or not
        strictly increasing.
    """
    arr = as_array(t, name, ndim_min=0)
    if arr.ndim != 1 or arr.size < 2:
        raise ValueError(f"{name} must be a 1-D array of at least 2 times, got shape {arr.shape}")
    steps = np.diff(arr)
    if not np.all(steps > 0):
        k = int(np.argmin(steps > 0))
        raise ValueError(f"{name} must be strictly increasing: {name}[{k + 1}] = {arr[k + 1]!r} "
                         f"does not exceed {name}[{k}] = {arr[k]!r}")
    return arr


def as_positive_scalar(x, name, *, lower=0.0, inclusive=False, hint=""):
    """Return ``x`` as a finite Python float greater than ``lower``.

    Parameters
    ----------
    x : float
        The value to check: a real number (a 0-d array is accepted).
    name : str
        The argument's name, used in error messages.
    lower : float, optional
        Lower bound (``0`` by default: ``x > 0``).
    inclusive : bool, optional
        Whether ``x == lower`` is admitted (``x >= lower``).
    hint : str, optional
        Appended to the error message (for instance which equation needs it).

    Returns
    -------
    float

    Raises
    ------
    TypeError
        If ``x`` is not a real number (a string, None, complex, a bool).
    ValueError
        If ``x`` is an array of more than one entry, not finite, or
        ``x <= lower`` (``x < lower`` if ``inclusive``).

    Examples
    --------
    >>> as_positive_scalar(0.002, "gamma")
    0.002
    """
    if isinstance(x, (bool, np.bool_)) or x is None or isinstance(x, (str, bytes, complex, np.complexfloating)):
        raise TypeError(f"{name} must be a real number, got {type(x).__name__}")
    if not isinstance(x, numbers.Real):
        arr = np.asarray(x) if isinstance(x, (np.ndarray, list, tuple)) else None
        if arr is None:
            raise TypeError(f"{name} must be a real number, got {type(x).__name__}")
        if arr.size != 1 or arr.ndim > 0:
            raise ValueError(f"{name} must be a scalar, got an array of shape {arr.shape}")
        if not np.issubdtype(arr.dtype, np.number) or np.iscomplexobj(arr):
            raise TypeError(f"{name} must be a real number, got dtype {arr.dtype}")
        x = arr[()]
    value = float(x)
    suffix = f" ({hint})" if hint else ""
    if not np.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value}{suffix}")
    if not (value >= lower if inclusive else value > lower):
        raise ValueError(f"{name} must be {'>=' if inclusive else '>'} {lower:g}, got {value:g}{suffix}")
    return value


def as_broadcast_shape(arrays, names, core_dims=0):
    """The common broadcast shape of several arrays, or a ``ValueError`` naming them.

    Parameters
    ----------
    arrays : sequence of array_like
        The arrays to broadcast.
    names : sequence of str
        Their argument names, in the same order.
    core_dims : int, optional
        Number of trailing axes that are not broadcast (1 for ``(..., 8)``
        dual quaternions): only the leading shapes must agree.

    Returns
    -------
    tuple of int
        The broadcast leading shape.

    Raises
    ------
    ValueError
        If the shapes do not broadcast; the message lists every shape.

    Examples
    --------
    >>> as_broadcast_shape([np.zeros((2, 8)), np.zeros(8)], ["a", "b"], core_dims=1)
    (2,)
    """
    shapes = [np.shape(a) for a in arrays]
    cut = [s[:len(s) - core_dims] if core_dims else s for s in shapes]
    try:
        return np.broadcast_shapes(*cut)
    except ValueError as exc:
        listing = " and ".join(f"{n} {s}" for n, s in zip(names, shapes))
        what = "leading shapes" if core_dims else "shapes"
        raise ValueError(f"{what} of {listing} do not broadcast") from exc


def as_delay(d, name="delay"):
    """Return a delay in whole periods as an int; ``ValueError`` unless it is an integer >= 0.

    An integral float (``2.0``) is accepted; a bool, a string, ``1.5``, ``-1`` or NaN is not.

    Parameters
    ----------
    d : int
        Delay in periods.
    name : str
        The argument's name, used in error messages.
    """
    if isinstance(d, bool) or not isinstance(d, (numbers.Integral, float, np.floating)):
        raise ValueError(f"{name} must be a non-negative integer number of periods, got {d!r}")
    if not math.isfinite(d) or d < 0 or int(d) != d:
        raise ValueError(f"{name} must be a non-negative integer number of periods, got {d!r}")
    return int(d)


def _numbers(x, name, what):
    # a float array of any shape, infinities kept (the callers decide what they admit)
    if x is None or isinstance(x, (str, bytes, bool)):
        raise ValueError(f"{name} must be {what}, got {x!r}")
    try:
        return np.array(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be {what}, got {type(x).__name__}") from exc


def as_speed_limits(limits, n, name="joint_speed_limit", runs=None):
    """Return per-joint speed limits (rad/s) as a float array of shape (n,) or, with ``runs``, (runs, n).

    Every limit must be > 0; ``inf`` means no limit on that joint.  A scalar applies to
    every joint (and run); with ``runs`` an (n,) vector is shared by every run.

    Parameters
    ----------
    limits : float or array_like, shape (n,) or (runs, n)
        Speed limits (rad/s).
    n : int
        Number of joints.
    name : str
        The argument's name, used in error messages.
    runs : int, optional
        Number of runs of a batch.
    """
    lim = _numbers(limits, name, "numeric (rad/s per joint; inf for no limit)")
    if np.any(np.isnan(lim)) or np.any(lim <= 0):
        raise ValueError(f"{name} must be > 0 for every joint (rad/s; inf for no limit), got {lim.tolist()}")
    if lim.ndim == 0:
        lim = np.full(n, float(lim))
    if runs is None:
        if lim.shape != (n,):
            raise ValueError(f"{name} must be a scalar or have shape ({n},), got {lim.shape}")
        return lim
    if lim.shape == (n,):
        return np.array(np.broadcast_to(lim, (runs, n)), order="C")
    if lim.shape != (runs, n):
        raise ValueError(f"{name} must be a scalar, ({n},) or (N, {n}) = ({runs}, {n}), got {lim.shape}")
    return np.ascontiguousarray(lim)


def as_noise_sizes(size, name="encoder_noise", runs=None):
    """Return a noise (or error) standard deviation: a float, or with ``runs`` a (runs,) array; finite, >= 0.

    Parameters
    ----------
    size : float or array_like, shape (runs,)
        Standard deviation(s); one per run only when ``runs`` is given.
    name : str
        The argument's name, used in error messages.
    runs : int, optional
        Number of runs of a batch.
    """
    sigma = _numbers(size, name, "a number (a standard deviation)")
    if not np.all(np.isfinite(sigma)) or np.any(sigma < 0):
        raise ValueError(f"{name} must be finite and >= 0, got {sigma.tolist()}")
    if runs is None:
        if sigma.ndim != 0:
            raise ValueError(f"{name} must be a scalar, got shape {sigma.shape}")
        return float(sigma)
    if sigma.ndim == 0:
        return np.full(runs, float(sigma))
    if sigma.shape != (runs,):
        raise ValueError(f"{name} must be a scalar or one per run ({runs},), got {sigma.shape}")
    return np.ascontiguousarray(sigma)
