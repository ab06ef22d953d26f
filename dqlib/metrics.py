"""Performance metrics: the paper's noise-to-error ratio, the L2 gain of
Definition 1, the H-infinity norm of the error-model closed loop, the control
effort, and a root finder that matches the baseline's gain to a target ratio.
"""

import numpy as np

from ._validation import as_array

__all__ = ["noise_to_error_ratio", "l2_gain", "hinf_norm", "frequency_response", "control_effort",
           "match_baseline_gain"]


def _trapezoid(y, t):
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


def _check_series(t, e, omega):
    t = as_array(t, "t")
    e = as_array(e, "e")
    omega = as_array(omega, "omega")
    if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0):
        raise ValueError("t must be a strictly increasing 1-D array with at least 2 times")
    if e.ndim == 1:
        e = e[:, None]
    if omega.ndim == 1:
        omega = omega[:, None]
    if e.shape[0] != t.size or omega.shape[0] != t.size:
        raise ValueError(f"e and omega must have {t.size} rows (one per time), got {e.shape}, {omega.shape}")
    if not np.any(omega):
        raise ValueError("omega is identically zero: the ratio is undefined")
    return t, e, omega


def noise_to_error_ratio(t, e, omega):
    """The paper's ratio ``int ||vec e|| dt / int ||omega|| dt`` (Section V), trapezoid rule.

    The paper reports 0.0013 for Corollary 1 with zero initial error,
    ``t_1 = 10 s`` (see :mod:`dqlib.experiment`).  It is an L1-type ratio, not
    the L2 ratio of Definition 1 (:func:`l2_gain`).
    """
    t, e, omega = _check_series(t, e, omega)
    return _trapezoid(np.linalg.norm(e, axis=1), t) / _trapezoid(np.linalg.norm(omega, axis=1), t)


def l2_gain(t, e, omega):
    """``sqrt(int ||e||^2 dt) / sqrt(int ||omega||^2 dt)``: the ratio bounded by ``gamma`` in Definition 1."""
    t, e, omega = _check_series(t, e, omega)
    return np.sqrt(_trapezoid(np.sum(e**2, axis=1), t) / _trapezoid(np.sum(omega**2, axis=1), t))


def _check_system(K, Bw):
    K = as_array(getattr(K, "K", K), "K", ndim_min=2)
    Bw = as_array(Bw, "Bw")
    if Bw.ndim == 1:
        Bw = Bw[:, None]
    n = K.shape[0]
    if K.shape != (n, n) or Bw.ndim != 2 or Bw.shape[0] != n:
        raise ValueError(f"K must be square and Bw have as many rows, got {K.shape}, {Bw.shape}")
    return K, Bw


def frequency_response(K, Bw, w):
    """Largest singular value of ``-(i w I + K)^-1 B_w`` at each frequency ``w`` (rad/s)."""
    K, Bw = _check_system(K, Bw)
    w = np.atleast_1d(as_array(w, "w", ndim_min=0))
    n = K.shape[0]
    flat = w.ravel()
    out = np.empty(flat.size)
    for start in range(0, flat.size, 4096):           # batched, in chunks to bound memory
        wi = flat[start:start + 4096]
        A = 1j * wi[:, None, None] * np.eye(n) + K
        X = np.linalg.solve(A, np.broadcast_to(Bw.astype(complex), (wi.size,) + Bw.shape))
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
    """
    K, Bw = _check_system(K, Bw)
    n = K.shape[0]
    lam = np.linalg.eigvals(K)
    if np.any(lam.real <= 0):
        return np.inf
    # initial lower bound: gain at w = 0 and at the modes' natural frequencies
    candidates = np.concatenate([[0.0], np.abs(lam)])
    lower = float(np.max(frequency_response(K, Bw, candidates)))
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
    """``||theta'(t)||_2`` at each time: shape (T,) from (T, n)."""
    theta_dot = as_array(theta_dot, "theta_dot")
    if theta_dot.ndim != 2:
        raise ValueError(f"theta_dot must have shape (T, n), got {theta_dot.shape}")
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

    Returns
    -------
    float

    Raises
    ------
    ValueError
        If the bracket is invalid or does not contain the target.
    """
    from scipy.optimize import brentq

    target = float(target_ratio)
    if not target > 0:
        raise ValueError(f"target_ratio must be > 0, got {target}")
    lo, hi = (float(v) for v in bracket)
    if not 0 < lo < hi:
        raise ValueError(f"bracket must satisfy 0 < k_lo < k_hi, got {bracket}")
    f_lo, f_hi = simulate_ratio(lo) - target, simulate_ratio(hi) - target
    if f_lo * f_hi > 0:
        raise ValueError(f"the bracket {bracket} does not contain the target ratio {target:.6g}: "
                         f"ratios {f_lo + target:.6g} and {f_hi + target:.6g}")
    return float(brentq(lambda k: simulate_ratio(k) - target, lo, hi, xtol=xtol, rtol=rtol))
