"""Dual-quaternion algebra on NumPy arrays (Section II of the paper).

A dual quaternion ``x = P + eps D`` is stored as a float array whose last axis
holds the eight coefficients in the paper's ``vec`` order (eq. (1)), which is
also DQ Robotics' ``vec8`` order::

    [P.w, P.i, P.j, P.k, D.w, D.i, D.j, D.k]

Every function broadcasts over leading axes, so one pose ``(8,)`` and a
trajectory ``(T, 8)`` go through the same code.  Quaternions are ``(..., 4)``
arrays ``[w, i, j, k]`` and translations ``(..., 3)`` arrays ``[x, y, z]``.

The public functions validate their input (see :mod:`dqlib._validation`);
the underscore-prefixed versions skip the checks and are what the rest of the
package calls in inner loops.
"""

import numpy as np

from ._kernels import dq_mul_many
from ._validation import (
    UNIT_TOLERANCE,
    as_array,
    as_broadcast_shape,
    as_dual_quaternion,
    as_positive_scalar,
    as_quaternion,
    as_unit_dual_quaternion,
    unit_residual,
)

__all__ = [
    "C8",
    "C8_DIAG",
    "conj",
    "mul",
    "norm",
    "hamiplus4",
    "haminus4",
    "hamiplus8",
    "haminus8",
    "translation",
    "rotation",
    "is_unit",
    "normalize",
    "quaternion_from_axis_angle",
    "from_rotation_translation",
    "random_unit",
    "log",
    "exp",
    "UNIT_TOLERANCE",
]


def _hamiplus4_basis():
    # H+4(q) = sum_k q_k T[k]; rows of H+4(q) as in DQ Robotics' hamiplus4.
    t = np.zeros((4, 4, 4))
    rows = [[(0, 1), (1, -1), (2, -1), (3, -1)],
            [(1, 1), (0, 1), (3, -1), (2, 1)],
            [(2, 1), (3, 1), (0, 1), (1, -1)],
            [(3, 1), (2, -1), (1, 1), (0, 1)]]
    for i, row in enumerate(rows):
        for j, (k, sign) in enumerate(row):
            t[k, i, j] = sign
    return t


def _haminus4_basis():
    t = np.zeros((4, 4, 4))
    rows = [[(0, 1), (1, -1), (2, -1), (3, -1)],
            [(1, 1), (0, 1), (3, 1), (2, -1)],
            [(2, 1), (3, -1), (0, 1), (1, 1)],
            [(3, 1), (2, 1), (1, -1), (0, 1)]]
    for i, row in enumerate(rows):
        for j, (k, sign) in enumerate(row):
            t[k, i, j] = sign
    return t


def _block8(basis4):
    # H8(x) = [[H4(P), 0], [H4(D), H4(P)]] as a linear map of x, shape (8, 8, 8).
    t = np.zeros((8, 8, 8))
    t[:4, :4, :4] = basis4
    t[:4, 4:, 4:] = basis4
    t[4:, 4:, :4] = basis4
    return t


_T_PLUS4 = _hamiplus4_basis().reshape(4, 16)
_T_MINUS4 = _haminus4_basis().reshape(4, 16)
_T_PLUS8 = _block8(_hamiplus4_basis()).reshape(8, 64)
_T_MINUS8 = _block8(_haminus4_basis()).reshape(8, 64)
#: The diagonal of ``C8``, ``(1, -1, -1, -1, 1, -1, -1, -1)``: ``vec(x*) = C8_DIAG * vec(x)``.
#: The only copy in dqlib (read-only).
C8_DIAG = np.array([1.0, -1.0, -1.0, -1.0, 1.0, -1.0, -1.0, -1.0])
C8_DIAG.flags.writeable = False
_C4_DIAG = C8_DIAG[:4]
_FLOAT = np.dtype(np.float64)


# --- unchecked kernels (internal) -------------------------------------------

def _hamiplus8(x):
    return (x @ _T_PLUS8).reshape(x.shape[:-1] + (8, 8))


def _haminus8(x):
    return (x @ _T_MINUS8).reshape(x.shape[:-1] + (8, 8))


def _mul(a, b):
    # The compiled product (dqlib._kernels.dq_mul_many): 10-20x faster than H+(a) vec(b) in NumPy
    # on a batch; the NumPy form is the reference in the tests.
    if a.ndim == 1 and b.ndim == 1 and a.dtype == _FLOAT and b.dtype == _FLOAT:
        # one product (already checked by the caller): (1, 8) views, no broadcasting or copies
        out = np.empty((1, 8))
        dq_mul_many(a.reshape(1, 8), b.reshape(1, 8), out)
        return out[0]
    if a.shape == b.shape:
        shape = a.shape[:-1]
    else:
        shape = np.broadcast_shapes(a.shape[:-1], b.shape[:-1])
        a, b = np.broadcast_to(a, shape + (8,)), np.broadcast_to(b, shape + (8,))
    a = np.ascontiguousarray(a, dtype=_FLOAT).reshape(-1, 8)
    b = np.ascontiguousarray(b, dtype=_FLOAT).reshape(-1, 8)
    out = np.empty(a.shape)
    dq_mul_many(a, b, out)
    return out.reshape(shape + (8,))


def _norm(v):
    # Euclidean norm over the last axis without overflow or underflow (scaled by the largest entry).
    top = np.max(np.abs(v), axis=-1, keepdims=True)
    safe = np.where(top > 0, top, 1.0)
    return (top * np.sqrt(np.sum((v / safe) ** 2, axis=-1, keepdims=True)))[..., 0]


def _qmul(a, b):
    h = (a @ _T_PLUS4).reshape(a.shape[:-1] + (4, 4))
    return np.matmul(h, b[..., None])[..., 0]


def _conj(x):
    return x * C8_DIAG


def _translation(x):
    primary, dual = x[..., :4], x[..., 4:]
    return 2.0 * _qmul(dual, primary * _C4_DIAG)[..., 1:]


def _from_rotation_translation(r, p):
    p4 = np.concatenate([np.zeros(p.shape[:-1] + (1,)), p], axis=-1)
    r, p4 = np.broadcast_arrays(r, p4)
    return np.concatenate([r, 0.5 * _qmul(p4, r)], axis=-1)


# --- public API ----------------------------------------------------------------

def C8():
    """Return the 8x8 conjugation matrix ``C8 = diag(1,-1,-1,-1,1,-1,-1,-1)``.

    It satisfies ``vec(x*) = C8 vec(x)`` (Section II, after eq. (1)).

    Returns
    -------
    numpy.ndarray
        A new ``(8, 8)`` array (safe to modify).

    Examples
    --------
    >>> import numpy as np, dqlib
    >>> x = np.arange(8.0)
    >>> bool(np.allclose(dqlib.C8() @ x, dqlib.conj(x)))
    True
    """
    return np.diag(C8_DIAG)


def conj(x):
    """Conjugate ``x* = P* + eps D*`` of dual quaternions.

    Parameters
    ----------
    x : array_like, shape (..., 8)

    Returns
    -------
    numpy.ndarray, shape (..., 8)
        ``C8 vec(x)``; for unit ``x`` this is the inverse, ``x* x = 1``.

    Raises
    ------
    ValueError
        On a wrong trailing dimension or non-finite entries.
    """
    return _conj(as_dual_quaternion(x, "x"))


def mul(a, b):
    """Dual-quaternion product ``a b``, broadcast over leading axes.

    Computed as ``vec(a b) = H+(a) vec(b)`` (Section II).

    Parameters
    ----------
    a, b : array_like, shape (..., 8)
        Leading shapes must broadcast against each other.

    Returns
    -------
    numpy.ndarray, shape (..., 8)

    Raises
    ------
    ValueError
        On a wrong trailing dimension, non-finite entries, or leading shapes
        that do not broadcast.

    Examples
    --------
    >>> import numpy as np, dqlib
    >>> i = np.array([0, 1, 0, 0, 0, 0, 0, 0.0])
    >>> j = np.array([0, 0, 1, 0, 0, 0, 0, 0.0])
    >>> dqlib.mul(i, j)[:4]          # i j = k
    array([0., 0., 0., 1.])
    """
    a = as_dual_quaternion(a, "a")
    b = as_dual_quaternion(b, "b")
    if a.shape != b.shape:
        as_broadcast_shape([a, b], ["a", "b"], core_dims=1)
    return _mul(a, b)


def norm(x):
    """Dual-quaternion norm ``||x|| = sqrt(x* x)``, returned as a dual number.

    As in DQ Robotics, the result is a dual quaternion ``a + eps b`` with only
    real parts: ``a = |P|`` and ``b = (P . D) / |P|``.  A unit dual quaternion
    has norm ``1`` (``[1, 0, 0, 0, 0, 0, 0, 0]``).

    Parameters
    ----------
    x : array_like, shape (..., 8)

    Returns
    -------
    numpy.ndarray, shape (..., 8)

    Raises
    ------
    ValueError
        On a wrong trailing dimension, non-finite entries, or a zero primary part.
    """
    x = as_dual_quaternion(x, "x")
    primary_norm = _norm(x[..., :4])
    if np.any(primary_norm == 0.0):
        raise ValueError("x has a zero primary part; its norm is not a dual number sqrt(x* x)")
    out = np.zeros_like(x)
    out[..., 0] = primary_norm
    out[..., 4] = np.sum((x[..., :4] / primary_norm[..., None]) * x[..., 4:], axis=-1)
    return out


def hamiplus4(q):
    """Left Hamilton operator of quaternions: ``vec4(q p) = H+4(q) vec4(p)``.

    Parameters
    ----------
    q : array_like, shape (..., 4)

    Returns
    -------
    numpy.ndarray, shape (..., 4, 4)
    """
    q = as_quaternion(q, "q")
    return (q @ _T_PLUS4).reshape(q.shape[:-1] + (4, 4))


def haminus4(q):
    """Right Hamilton operator of quaternions: ``vec4(p q) = H-4(q) vec4(p)``.

    Parameters
    ----------
    q : array_like, shape (..., 4)

    Returns
    -------
    numpy.ndarray, shape (..., 4, 4)
    """
    q = as_quaternion(q, "q")
    return (q @ _T_MINUS4).reshape(q.shape[:-1] + (4, 4))


def hamiplus8(x):
    """Left Hamilton operator: ``vec(x y) = H+(x) vec(y)`` (Section II, [17]).

    ``H+(x) = [[H+4(P), 0], [H+4(D), H+4(P)]]`` for ``x = P + eps D``.

    Parameters
    ----------
    x : array_like, shape (..., 8)

    Returns
    -------
    numpy.ndarray, shape (..., 8, 8)
    """
    return _hamiplus8(as_dual_quaternion(x, "x"))


def haminus8(x):
    """Right Hamilton operator: ``vec(y x) = H-(x) vec(y)`` (Section II, [17]).

    ``H-(x) = [[H-4(P), 0], [H-4(D), H-4(P)]]`` for ``x = P + eps D``; the
    paper writes it with a bar, as in eq. (6).

    Parameters
    ----------
    x : array_like, shape (..., 8)

    Returns
    -------
    numpy.ndarray, shape (..., 8, 8)
    """
    return _haminus8(as_dual_quaternion(x, "x"))


def translation(x):
    """Translation ``p = 2 D P*`` of unit dual quaternions ``x = r + eps (1/2) p r``.

    Parameters
    ----------
    x : array_like, shape (..., 8)
        Unit dual quaternions.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        The vector part ``[x, y, z]`` of the pure quaternion ``p``.

    Raises
    ------
    ValueError
        If ``x`` is not a unit dual quaternion (within :data:`UNIT_TOLERANCE`).
    """
    return _translation(as_unit_dual_quaternion(x, "x"))


def rotation(x):
    """Rotation ``r = P(x)`` of unit dual quaternions, shape ``(..., 4)``.

    Parameters
    ----------
    x : array_like, shape (..., 8)
        Unit dual quaternions.

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        The primary part, a unit quaternion.

    Raises
    ------
    ValueError
        If ``x`` is not a unit dual quaternion (within :data:`UNIT_TOLERANCE`).
    """
    return as_unit_dual_quaternion(x, "x")[..., :4].copy()


def is_unit(x, tol=UNIT_TOLERANCE):
    """Whether ``x* x = 1`` holds to ``tol`` (see :func:`dqlib._validation.unit_residual`).

    The dual condition ``P . D = 0`` is measured relative to the size of the
    dual part (half the translation), so poses far from the origin built by
    dqlib itself pass.

    Parameters
    ----------
    x : array_like, shape (..., 8)
    tol : float, optional
        Default :data:`UNIT_TOLERANCE` (``2**20`` machine epsilons).

    Returns
    -------
    numpy.ndarray of bool, shape (...)
    """
    tol = as_positive_scalar(tol, "tol", inclusive=True, hint="a tolerance on the unit residual")
    return unit_residual(as_dual_quaternion(x, "x")) <= tol


def normalize(x):
    """Project dual quaternions onto the unit ones: ``x ||x||^-1``.

    The primary part is scaled to unit length and the component of the dual
    part along the primary part is removed, so ``P . D = 0``.

    Parameters
    ----------
    x : array_like, shape (..., 8)

    Returns
    -------
    numpy.ndarray, shape (..., 8)

    Raises
    ------
    ValueError
        On a zero primary part (no rotation can be recovered).
    """
    x = as_dual_quaternion(x, "x")
    primary_norm = _norm(x[..., :4])[..., None]          # scaled: no overflow at |P| ~ 1e200
    if np.any(primary_norm == 0.0):
        raise ValueError("x has a zero primary part and cannot be normalized")
    primary = x[..., :4] / primary_norm
    dual = x[..., 4:] / primary_norm
    dual = dual - primary * np.sum(primary * dual, axis=-1, keepdims=True)
    return np.concatenate([primary, dual], axis=-1)


def quaternion_from_axis_angle(axis, angle):
    """Unit quaternion ``r = cos(phi/2) + sin(phi/2) n`` (Section II).

    Parameters
    ----------
    axis : array_like, shape (..., 3)
        Rotation axis; normalized here, must be non-zero.
    angle : array_like, shape (...)
        Rotation angle ``phi`` in radians.

    Returns
    -------
    numpy.ndarray, shape (..., 4)
    """
    axis = as_array(axis, "axis", last_dim=3)
    angle = as_array(angle, "angle", ndim_min=0)
    length = _norm(axis)[..., None]                      # scaled: no overflow for a huge axis
    if np.any(length == 0.0):
        raise ValueError("axis must be non-zero (it gives the direction of the rotation)")
    shape = as_broadcast_shape([axis[..., 0], angle], ["axis (leading)", "angle"])
    half = np.broadcast_to(0.5 * angle[..., None], shape + (1,))
    vector = np.broadcast_to(np.sin(half) * axis / length, shape + (3,))
    return np.concatenate([np.cos(half), vector], axis=-1)


def from_rotation_translation(r, p):
    """Unit dual quaternion ``x = r + eps (1/2) p r`` (Section II).

    Parameters
    ----------
    r : array_like, shape (..., 4)
        Unit quaternion (rotation).
    p : array_like, shape (..., 3)
        Translation ``[x, y, z]``.

    Returns
    -------
    numpy.ndarray, shape (..., 8)

    Raises
    ------
    ValueError
        If ``r`` is not a unit quaternion within :data:`UNIT_TOLERANCE`.
    """
    r = as_quaternion(r, "r")
    p = as_array(p, "p", last_dim=3)
    worst = float(np.max(np.abs(np.sum(r * r, axis=-1) - 1.0), initial=0.0))
    if worst > UNIT_TOLERANCE:
        raise ValueError(
            f"r must be a unit quaternion: | |r|^2 - 1 | = {worst:.3e} exceeds "
            f"the tolerance {UNIT_TOLERANCE:.3e}"
        )
    as_broadcast_shape([r, p], ["r", "p"], core_dims=1)
    return _from_rotation_translation(r, p)


def log(x):
    """Logarithm of unit dual quaternions, as DQ Robotics' ``log``.

    For ``x = r + eps (1/2) p r`` with ``r = cos(phi/2) + sin(phi/2) n``,
    ``log x = (phi/2) n + eps (1/2) p``: a pure dual quaternion (zero real
    parts) with ``phi`` in ``[0, 2 pi]``.  :func:`exp` inverts it.  For
    ``r = -1`` (``phi = 2 pi``, axis undefined) the axis ``k`` is used.

    Parameters
    ----------
    x : array_like, shape (..., 8)
        Unit dual quaternions.

    Returns
    -------
    numpy.ndarray, shape (..., 8)

    Raises
    ------
    ValueError
        If ``x`` is not a unit dual quaternion (within :data:`UNIT_TOLERANCE`).
    """
    x = as_unit_dual_quaternion(x, "x")
    w, v = x[..., 0], x[..., 1:4]
    s = np.linalg.norm(v, axis=-1)
    half = np.arctan2(s, w)                       # phi / 2 in [0, pi]
    factor = np.divide(half, s, out=np.zeros_like(s), where=s > 0)
    primary = factor[..., None] * v
    primary[..., 2] = np.where((s == 0) & (w < 0), np.pi, primary[..., 2])
    out = np.zeros(x.shape)
    out[..., 1:4] = primary
    out[..., 5:8] = 0.5 * _translation(x)
    return out


def exp(y):
    """Exponential of pure dual quaternions, the inverse of :func:`log`.

    For ``y = a + eps b`` with pure quaternions ``a`` (``|a| = phi/2``) and
    ``b``, ``exp y = r + eps b r`` with ``r = cos|a| + (sin|a| / |a|) a``, a
    unit dual quaternion (DQ Robotics' ``exp``).

    Parameters
    ----------
    y : array_like, shape (..., 8)
        Pure dual quaternions: entries 0 and 4 must be zero.

    Returns
    -------
    numpy.ndarray, shape (..., 8)

    Raises
    ------
    ValueError
        If a real part (entry 0 or 4) of ``y`` is not zero.
    """
    y = as_dual_quaternion(y, "y")
    if np.any(y[..., 0] != 0.0) or np.any(y[..., 4] != 0.0):
        raise ValueError("y must be a pure dual quaternion: entries 0 and 4 (the real parts) must be zero")
    a = y[..., 1:4]
    phi_half = _norm(a)[..., None]                       # scaled: finite for a 1e200 angle
    # sin|a| / |a| as np.sinc(|a| / pi) near 0; directly (no division of a huge |a| by pi) elsewhere
    ratio = np.where(phi_half < 1.0, np.sinc(phi_half / np.pi), np.sin(phi_half) / np.where(phi_half < 1.0, 1.0, phi_half))
    r = np.concatenate([np.cos(phi_half), ratio * a], axis=-1)
    return np.concatenate([r, _qmul(y[..., 4:], r)], axis=-1)


def random_unit(rng, size=(), translation_scale=1.0):
    """Random unit dual quaternions: uniform rotations, Gaussian translations.

    Parameters
    ----------
    rng : numpy.random.Generator
        Source of randomness (pass a seeded ``np.random.default_rng(seed)``).
    size : int or tuple of int, optional
        Leading shape of the result.
    translation_scale : float, optional
        Standard deviation of each translation coordinate.

    Returns
    -------
    numpy.ndarray, shape (*size, 8)
    """
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator (np.random.default_rng(seed)), got {type(rng).__name__}")
    items = (size,) if np.isscalar(size) else size
    try:
        items = tuple(items)
    except TypeError as exc:
        raise TypeError(f"size must be an int or a tuple of ints, got {size!r}") from exc
    if not all(isinstance(k, (int, np.integer)) and not isinstance(k, bool) for k in items):
        raise TypeError(f"size must be an int or a tuple of ints, got {size!r}")
    size = tuple(int(k) for k in items)
    if any(k < 0 for k in size):
        raise ValueError(f"size must not be negative, got {size}")
    translation_scale = as_positive_scalar(translation_scale, "translation_scale", inclusive=True,
                                           hint="a standard deviation in metres")
    r = rng.standard_normal(size + (4,))
    r /= np.linalg.norm(r, axis=-1, keepdims=True)
    p = translation_scale * rng.standard_normal(size + (3,))
    return _from_rotation_translation(r, p)
