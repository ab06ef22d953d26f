"""Performance metrics: the paper's noise-to-error ratio, the L2 gain of
Definition 1, the H-infinity norm of the error-model closed loop, the control
effort, and a root finder that matches the baseline's gain to a target ratio.
"""

import numpy as np

from .controllers import KinematicController, as_controller
from ._validation import as_array, as_disturbance_matrix, as_gain_matrix, as_positive_scalar, as_times, check_shape

__all__ = ["noise_to_error_ratio", "noise_to_error_ratios", "l2_gain", "hinf_norm", "frequency_response", "control_effort",
           "match_baseline_gain"]


def _trapezoid(y, t):
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


def _check_series(t, e, omega):
    t = as_times(t, "t")
    e = as_array(e, "e")
    omega = as_array(omega, "omega")
    if e.ndim == 1:
        e = e[:, None]
    if omega.ndim == 1:
        omega = omega[:, None]
    if e.ndim != 2 or omega.ndim != 2 or e.shape[0] != t.size or omega.shape[0] != t.size:
        raise ValueError(f"e and omega must have shape (T,) or (T, k) with T = {t.size} rows (one per time "
                         f"in t), got e {e.shape} and omega {omega.shape}")
    if not np.any(omega):
        raise ValueError("omega is identically zero: the ratio is undefined")
    return t, e, omega


def noise_to_error_ratio(t, e, omega):
    """The paper's ratio ``int ||vec e|| dt / int ||omega|| dt`` (Section V), trapezoid rule.

    The paper reports 0.0013 for Corollary 1 with zero initial error,
    ``t_1 = 10 s`` (see :mod:`dqlib.experiment`).  It is an L1-type ratio, not
    the L2 ratio of Definition 1 (:func:`l2_gain`).

    Parameters
    ----------
    t : array_like, shape (T,)
        Strictly increasing times.
    e : array_like, shape (T,) or (T, 8)
        The error ``vec e`` at each time.
    omega : array_like, shape (T,) or (T, m)
        The disturbance at each time (not identically zero).

    Returns
    -------
    float
    """
    t, e, omega = _check_series(t, e, omega)
    return _trapezoid(np.linalg.norm(e, axis=1), t) / _trapezoid(np.linalg.norm(omega, axis=1), t)


def noise_to_error_ratios(t, e, omega):
    """:func:`noise_to_error_ratio` of many runs on one time grid, in one pass.

    Parameters
    ----------
    t : array_like, shape (T,)
        Strictly increasing times.
    e : array_like, shape (N, T, k)
        The error of each run; a run with a non-finite entry gets ``inf`` (it diverged).
    omega : array_like, shape (T, m) or (N, T, m)
        The disturbance, shared or one per run (not identically zero).

    Returns
    -------
    numpy.ndarray, shape (N,)
    """
    t = as_times(t, "t")
    e = np.asarray(e, dtype=float)
    omega = as_array(omega, "omega")
    if e.ndim != 3 or e.shape[1] != t.size:
        raise ValueError(f"e must have shape (N, T, k) with T = {t.size} (one row per time in t), got {e.shape}")
    if omega.ndim == 2:
        omega = omega[None]
    if omega.ndim != 3 or omega.shape[1] != t.size or omega.shape[0] not in (1, e.shape[0]):
        raise ValueError(f"omega must have shape (T, m) or (N, T, m) with T = {t.size} and N = {e.shape[0]}, "
                         f"got {omega.shape}")
    if not np.all(np.any(omega, axis=(1, 2))):
        raise ValueError("omega is identically zero (for some run): the ratio is undefined")
    w = 0.5 * np.diff(t)
    trap = lambda y: (y[:, 1:] + y[:, :-1]) @ w
    finite = np.all(np.isfinite(e), axis=(1, 2))
    num = trap(np.linalg.norm(np.where(finite[:, None, None], e, 0.0), axis=2))
    ratio = num / trap(np.linalg.norm(omega, axis=2))
    return np.where(finite, ratio, np.inf)


def l2_gain(t, e, omega):
    """``sqrt(int ||e||^2 dt) / sqrt(int ||omega||^2 dt)``: the ratio bounded by ``gamma`` in Definition 1.

    Parameters
    ----------
    t : array_like, shape (T,)
        Strictly increasing times.
    e : array_like, shape (T,) or (T, 8)
        The error ``vec e`` at each time.
    omega : array_like, shape (T,) or (T, m)
        The disturbance at each time (not identically zero).

    Returns
    -------
    float
    """
    t, e, omega = _check_series(t, e, omega)
    return np.sqrt(_trapezoid(np.sum(e**2, axis=1), t) / _trapezoid(np.sum(omega**2, axis=1), t))


def _check_system(K, Bw):
    # A controller or a design gives its error-model gain (dqlib.controllers.as_controller, (8, 8)); anything
    # else is the gain matrix itself, of any size n (as_array names K if it is not one).
    if isinstance(K, KinematicController) or hasattr(K, "K"):
        K = as_controller(K).error_model_gain
    K = as_array(K, "K", ndim_min=2)
    K = as_gain_matrix(K, "K", n=K.shape[0])
    Bw = as_disturbance_matrix(Bw, "Bw", rows=K.shape[0])
    return K, Bw


def frequency_response(K, Bw, w):
    """Largest singular value of ``-(i w I + K)^-1 B_w`` at each frequency ``w`` (rad/s).

    Parameters
    ----------
    K : array_like, shape (n, n), a Design or a controller
        Gain of the error model ``vec e' = -K vec e - B_w omega``.
    Bw : array_like, shape (n,) or (n, m)
        Disturbance matrix.
    w : array_like
        Frequencies in rad/s (any shape).

    Returns
    -------
    numpy.ndarray, shape of ``w``

    Raises
    ------
    ValueError
        On wrong shapes, non-finite values, or a singular ``i w I + K``.
    """
    K, Bw = _check_system(K, Bw)
    w = as_array(w, "w", ndim_min=0)
    n = K.shape[0]
    flat = w.ravel()
    out = np.empty(flat.size)
    for start in range(0, flat.size, 4096):           # batched, in chunks to bound memory
        wi = flat[start:start + 4096]
        A = 1j * wi[:, None, None] * np.eye(n) + K
        try:
            X = np.linalg.solve(A, np.broadcast_to(Bw.astype(complex), (wi.size,) + Bw.shape))
        except np.linalg.LinAlgError as exc:
            raise ValueError("i w I + K is singular at one of the frequencies w (K has an eigenvalue on the "
                             "imaginary axis there)") from exc
        out[start:start + wi.size] = np.linalg.svd(X, compute_uv=False)[:, 0]
    return out.reshape(w.shape)


def hinf_norm(K, Bw, *, rtol=1e-10):
    """H-infinity norm of the error-model closed loop ``-(sI + K)^-1 B_w``.

    Bruinsma--Steinbuch iteration on the Hamiltonian matrix
    ``H(g) = [[-K, B_w B_w^T / g^2], [-I, K^T]]``: ``g`` is below the norm
    exactly when ``H(g)`` has eigenvalues on the imaginary axis, whose
    imaginary parts bracket the frequencies where the gain exceeds ``g``; the
    gain is evaluated at their midpoints and the lower bound raised until no
    imaginary eigenvalue remains at ``(1 + 2 rtol)`` times it.  Works for any
    ``K`` with ``-K`` Hurwitz (returns ``inf`` otherwise).

    For symmetric positive definite ``K`` the peak is at ``w = 0``:
    ``(-i w + K)^-1 (i w + K)^-1 = (w^2 I + K^2)^-1`` decreases in the Loewner
    order as ``|w|`` grows, so the norm is ``||K^-1 B_w||_2``; the tests check
    this and compare with a dense frequency sweep.

    Parameters
    ----------
    K : array_like, shape (n, n), a Design or a controller
        Gain of the error model.
    Bw : array_like, shape (n,) or (n, m)
        Disturbance matrix; a zero ``Bw`` gives the norm 0 (no input).
    rtol : float, optional
        Relative accuracy of the iteration, > 0.

    Returns
    -------
    float
        The norm, or ``inf`` if ``-K`` is not Hurwitz.

    Raises
    ------
    ValueError
        On wrong shapes, non-finite values or a bad ``rtol``.
    """
    K, Bw = _check_system(K, Bw)
    rtol = as_positive_scalar(rtol, "rtol", hint="relative accuracy of the H-infinity norm")
    n = K.shape[0]
    lam = np.linalg.eigvals(K)
    if np.any(lam.real <= 0):
        return np.inf
    # initial lower bound: gain at w = 0 and at the modes' natural frequencies
    candidates = np.concatenate([[0.0], np.abs(lam)])
    lower = float(np.max(frequency_response(K, Bw, candidates)))
    if lower == 0.0:
        return 0.0          # B_w = 0 (or numerically so): the disturbance does not reach the error
    BBt = Bw @ Bw.T
    I = np.eye(n)
    for _ in range(100):
        g = (1 + 2 * rtol) * lower
        H = np.block([[-K, BBt / g**2], [-I, K.T]])
        ev = np.linalg.eigvals(H)
        scale = np.abs(ev).max()
        imag = np.sort(ev.imag[(np.abs(ev.real) <= 1e-8 * scale) & (ev.imag >= 0)])
        if imag.size == 0:
            return lower
        if imag.size == 1:
            mids = imag
        else:
            mids = 0.5 * (imag[:-1] + imag[1:])
            mids = np.concatenate([mids, imag])
        new = float(np.max(frequency_response(K, Bw, mids)))
        if new <= lower:
            return lower
        lower = new
    return lower


def control_effort(theta_dot):
    """``||theta'(t)||_2`` at each time: shape (T,) from (T, n).

    Parameters
    ----------
    theta_dot : array_like, shape (T, n)
        Joint velocities at each time.

    Returns
    -------
    numpy.ndarray, shape (T,)
    """
    theta_dot = check_shape(theta_dot, "theta_dot", (None, None))
    return np.linalg.norm(theta_dot, axis=1)


def match_baseline_gain(target_ratio, simulate_ratio, bracket, *, xtol=1e-9, rtol=1e-10):
    """The baseline gain ``k`` at which ``simulate_ratio(k) == target_ratio`` (Brent's method).

    Parameters
    ----------
    target_ratio : float
        The ratio to match (for instance Corollary 1's noise-to-error ratio).
    simulate_ratio : callable ``k -> float``
        Runs the baseline with gain ``k`` and returns its ratio (decreasing in ``k``).
    bracket : (float, float)
        ``0 < k_lo < k_hi`` with the target between ``simulate_ratio(k_lo)`` and
        ``simulate_ratio(k_hi)``.
    xtol : float, optional
        Absolute tolerance on ``k`` (:func:`scipy.optimize.brentq`), > 0.
    rtol : float, optional
        Relative tolerance on ``k``, at least ``4 eps``.

    Returns
    -------
    float

    Raises
    ------
    TypeError
        If ``simulate_ratio`` is not callable.
    ValueError
        If the bracket is malformed or does not contain the target, a
        tolerance is out of range, or ``simulate_ratio`` returns a non-finite
        value.
    """
    from scipy.optimize import brentq

    target = as_positive_scalar(target_ratio, "target_ratio")
    if not callable(simulate_ratio):
        raise TypeError(f"simulate_ratio must be a callable k -> ratio, got {type(simulate_ratio).__name__}")
    try:
        lo, hi = bracket
    except (TypeError, ValueError) as exc:
        raise ValueError(f"bracket must be a pair (k_lo, k_hi), got {bracket!r}") from exc
    lo = as_positive_scalar(lo, "bracket[0] (k_lo)")
    hi = as_positive_scalar(hi, "bracket[1] (k_hi)")
    if not lo < hi:
        raise ValueError(f"bracket must satisfy 0 < k_lo < k_hi, got {bracket!r}")
    xtol = as_positive_scalar(xtol, "xtol")
    rtol = as_positive_scalar(rtol, "rtol")
    if rtol < 4 * np.finfo(float).eps:
        raise ValueError(f"rtol must be at least 4 eps = {4 * np.finfo(float).eps:.1e} (Brent's method), got {rtol:g}")

    def excess(k):
        value = simulate_ratio(k)
        try:
            value = float(value)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"simulate_ratio({k!r}) must return a number, got {type(value).__name__}") from exc
        if not np.isfinite(value):
            raise ValueError(f"simulate_ratio({k!r}) returned {value}; it must return a finite ratio")
        return value - target

    f_lo, f_hi = excess(lo), excess(hi)
    if f_lo * f_hi > 0:
        raise ValueError(f"the bracket {bracket} does not contain the target ratio {target:.6g}: "
                         f"ratios {f_lo + target:.6g} and {f_hi + target:.6g}")
    return float(brentq(excess, lo, hi, xtol=xtol, rtol=rtol))
