"""The error model run by a digital controller: sampling, delay and the gain that ``gamma`` demands.

The theorems of Section IV analyse the continuous loop ``e' = -K e - B_w omega``
(eq. (8) closed by ``theta' = N^+ K e`` with ``N N^+ = I``).  A real controller
measures the pose every ``h`` seconds and holds the command until the next
sample.  Because the plant is an integrator (``e' = -N theta'``), holding the
command ``theta'_k = N^+ K e_k`` over one period moves the error by exactly
``-h K e_k``:

.. math::

    e_{k+1} = (I - hK)\\,e_k - \\Gamma_k, \\qquad
    \\Gamma_k = \\begin{cases} h B_w \\omega(t_k) & \\text{Euler} \\\\
                 B_w \\int_{t_k}^{t_k + h} \\omega(t)\\,dt & \\text{zero-order hold, exact plant} \\end{cases}

(the two variants differ only in how the disturbance is integrated).  Every
function here is pure linear algebra on ``K`` and ``B_w``; nothing depends on
the robot.

Stability.  An eigenvalue ``lambda`` of ``K`` becomes ``1 - h lambda``; it lies
inside the unit circle iff ``h < 2 Re(lambda) / |lambda|^2``, which is
``2 / lambda`` for a real ``lambda`` (all the paper's designs: their ``K`` is
similar to a symmetric positive definite matrix).  So
``h* = min 2 Re(lambda) / |lambda|^2 = 2 / lambda_max(K)``.  With
``h lambda_max <= 1`` every mode decays without changing sign (no ringing): the
"non-oscillating" criterion.

Delay.  A continuous pure delay ``tau`` turns each real mode into
``e' = -lambda e(t - tau)``, stable iff ``lambda tau < pi/2``; a delay of ``d``
periods in the sampled loop gives ``e_{k+1} = e_k - h lambda e_{k-d}`` with the
characteristic polynomial ``z^{d+1} - z^d + h lambda``, stable iff
``h lambda < 2 sin(pi / (2 (2d + 1)))`` (1 for ``d = 1``, 0.618 for ``d = 2``).

The gain ``gamma`` needs.  The H-infinity norm of ``(sI + K)^-1 B_w`` is at
least its value at ``s = 0``, ``||K^-1 B_w||``; for ``K = kI`` this gives
``k >= ||B_w|| / gamma``, and the smallest largest eigenvalue over every gain
Theorem 1 certifies is the same number (``lmi_gain``'s minimum-eigenvalue
objective attains it).  Sampling caps ``lambda_max`` at ``2/h``, hence the
longest period at which ``gamma`` is attainable at all, ``h < 2 gamma /
||B_w||``, and the best ``gamma`` at a given period, ``gamma > h ||B_w|| / 2``.
The sampled loop's own H-infinity norm (on the unit circle) is larger: for
``K = kI`` it is ``max(||B_w|| / k, h ||B_w|| / (2 - h k))``, smallest at
``h k = 1``, where it equals ``h ||B_w||`` — so with the non-oscillating
criterion the best attainable ``gamma`` is ``h ||B_w||``.
"""

import math
from numbers import Integral

import numpy as np
from numba import njit

from ._validation import (as_array, as_delay, as_disturbance_matrix, as_noise_sizes, as_positive_scalar,
                          as_speed_limits)

__all__ = [
    "check_period", "check_delay", "check_joint_speed_limits", "check_noise_size",
    "euler_matrices", "simulate_sampled_error", "simulate_sampled_error_exact_check",
    "stability_limit", "non_oscillation_limit", "spectral_radius", "delayed_loop_matrix",
    "discrete_delay_limit", "discrete_delay_limit_numeric", "delay_margin", "sampled_delay_limit",
    "stability_limit_numeric", "dc_gain", "minimum_gain", "longest_period", "attainable_gamma",
    "discrete_hinf_norm", "continuous_hinf_norm", "gain_bound_excess", "CRITERIA",
]

#: ``"stability"``: ``h lambda_max < 2`` (the loop converges); ``"non-oscillating"``:
#: ``h lambda_max <= 1`` (every mode decays without sign changes; for ``K = kI``
#: this is also the gain that minimises the sampled loop's H-infinity norm).
CRITERIA = {"stability": 2.0, "non-oscillating": 1.0}

#: A sampled error beyond this size counts as diverged: the run stops and the rest of ``e`` is ``inf``.
_DIVERGED = 1e100


# --- input checks ---------------------------------------------------------------------------

def check_period(h, name="h"):
    """Return the control period ``h`` as a float: :func:`dqlib._validation.as_positive_scalar` (finite, > 0).

    Parameters
    ----------
    h : float
        The value to check.
    name : str
        Its name in the error message.
    """
    return as_positive_scalar(h, name, hint="a period in seconds")


def check_delay(d, name="delay"):
    """Return a delay in periods as an int, or raise ``ValueError`` unless it is a non-negative integer.

    The same rule as every sampled loop of dqlib (:func:`dqlib._validation.as_delay`).

    Parameters
    ----------
    d : int
        Delay in periods.
    name : str
        Its name in the error message.
    """
    return as_delay(d, name)


def check_joint_speed_limits(limits, n=None, name="joint_speed_limit"):
    """Return per-joint speed limits (rad/s) as a float array, or raise ``ValueError``.

    A scalar is broadcast to ``n`` joints; every limit must be > 0, ``inf`` meaning none
    (the rule of :func:`dqlib._validation.as_speed_limits`).

    Parameters
    ----------
    limits : float or array_like, shape (n,)
        Speed limits (rad/s).
    n : int, optional
        Number of joints (by default the length of ``limits``).
    name : str
        Its name in the error message.
    """
    if n is None:
        n = int(np.size(limits)) if np.ndim(limits) == 1 else 1
    return as_speed_limits(limits, n, name)


def check_noise_size(size, name="encoder_noise"):
    """Return a noise or error size (standard deviation) as a float; finite and >= 0, else ``ValueError``.

    Parameters
    ----------
    size : float
        A standard deviation.
    name : str
        Its name in the error message.
    """
    return as_noise_sizes(size, name)


def _gain(K, name="K"):
    K = getattr(K, "error_model_gain", getattr(K, "K", K))
    K = as_array(K, name, ndim_min=2)
    if K.ndim != 2 or K.shape[0] != K.shape[1]:
        raise ValueError(f"{name} must be a square matrix, got shape {K.shape}")
    return K


def _eigenvalues(K):
    return np.linalg.eigvals(K)


def _check_stable(lam):
    if np.any(lam.real <= 0):
        raise ValueError("K has an eigenvalue with non-positive real part: the continuous loop "
                         f"e' = -K e is not asymptotically stable (min Re = {lam.real.min():.3e})")


# --- the sampled loop ------------------------------------------------------------------------

def euler_matrices(K, Bw, h):
    """Matrices of the sampled loop ``e_{k+1} = Phi e_k + Gamma omega_k`` (Euler).

    Parameters
    ----------
    K : array_like, shape (n, n), a Design or a controller
    Bw : array_like, shape (n,) or (n, m)
    h : float
        Control period in seconds, > 0.

    Returns
    -------
    Phi : numpy.ndarray, shape (n, n)
        ``I - h K``.
    Gamma : numpy.ndarray, shape (n, m)
        ``-h B_w``.
    """
    K = _gain(K)
    Bw = as_disturbance_matrix(Bw, "Bw", rows=K.shape[0])
    h = check_period(h)
    return np.eye(K.shape[0]) - h * K, -h * Bw


def _disturbance_increments(omega, t, h, m, hold):
    """``h omega(t_k)`` (Euler) or ``int_{t_k}^{t_k+h} omega`` (ZOH) for each sample time."""
    cosine = hasattr(omega, "amplitude") and hasattr(omega, "frequency")
    if hold == "euler":
        if cosine:
            w = np.outer(np.cos(float(omega.frequency) * t), np.atleast_1d(np.asarray(omega.amplitude, dtype=float)))
        else:
            w = np.array([np.atleast_1d(np.asarray(omega(ti), dtype=float)) for ti in t])
        return h * w, w
    if cosine:
        a = np.atleast_1d(np.asarray(omega.amplitude, dtype=float))
        f = float(omega.frequency)
        if f == 0:
            inc = h * np.outer(np.ones_like(t), a)
        else:
            inc = np.outer((np.sin(f * (t + h)) - np.sin(f * t)) / f, a)
        w = np.outer(np.cos(f * t), a)
        return inc, w
    # any other omega: 5-point Gauss-Legendre over each period
    nodes, weights = np.polynomial.legendre.leggauss(5)
    inc = np.zeros((t.size, m))
    for node, weight in zip(nodes, weights):
        ts = t + 0.5 * h * (node + 1.0)
        inc += 0.5 * h * weight * np.array([np.atleast_1d(np.asarray(omega(ti), dtype=float)) for ti in ts])
    w = np.array([np.atleast_1d(np.asarray(omega(ti), dtype=float)) for ti in t])
    return inc, w


def simulate_sampled_error(K, Bw, omega, *, h, t1, e0=None, delay=0, hold="euler"):
    """Run the sampled error model ``e_{k+1} = e_k - h K e_{k-d} - Gamma_k``.

    Parameters
    ----------
    K : array_like, shape (n, n), a Design or a controller
    Bw : array_like, shape (n,) or (n, m)
    omega : callable ``t -> (m,)`` or None
        The disturbance; ``None`` for none.  A cosine (attributes ``amplitude``
        and ``frequency``) is integrated exactly by the zero-order-hold variant.
    h : float
        Period, > 0.
    t1 : float
        Final time, > 0; ``floor(t1 / h + 1e-9)`` periods are run.
    e0 : array_like, shape (n,), optional
        Initial error (zero by default); the delayed samples before ``t = 0``
        equal ``e0``.
    delay : int
        Measurement-to-actuation delay in whole periods, >= 0: the command
        applied over period ``k`` uses ``e_{k-d}``.
    hold : {"euler", "zoh"}
        ``"euler"``: ``Gamma_k = h B_w omega(t_k)``; ``"zoh"``: the command is
        held and the disturbance integrated exactly over the period.

    Returns
    -------
    t : numpy.ndarray, shape (T,)
        Sample times ``0, h, ..., T h``.
    e : numpy.ndarray, shape (T, n)
        The error at the sample times; ``inf`` from the first sample at which
        an unstable run exceeds ``1e100`` on.
    w : numpy.ndarray, shape (T, m)
        ``omega(t_k)``.

    Raises
    ------
    ValueError
        On ``h <= 0``, ``t1 <= 0``, a negative or non-integer ``delay``, an
        unknown ``hold``, or malformed ``K``, ``Bw``, ``e0``.
    """
    K = _gain(K)
    n = K.shape[0]
    Bw = as_disturbance_matrix(Bw, "Bw", rows=n)
    h = check_period(h)
    t1 = check_period(t1, "t1")
    d = check_delay(delay)
    if hold not in ("euler", "zoh"):
        raise ValueError(f"hold must be 'euler' or 'zoh', got {hold!r}")
    steps = int(math.floor(t1 / h + 1e-9))
    if steps < 1:
        raise ValueError(f"t1 = {t1} is shorter than one period h = {h}")
    t = h * np.arange(steps + 1)
    e0 = np.zeros(n) if e0 is None else as_array(e0, "e0")
    if e0.shape != (n,):
        raise ValueError(f"e0 must have shape ({n},), got {e0.shape}")
    m = Bw.shape[1]
    if omega is None:
        inc, w = np.zeros((t.size, m)), np.zeros((t.size, m))
    else:
        if not callable(omega):
            raise ValueError("omega must be a callable t -> array of shape (m,) or None")
        inc, w = _disturbance_increments(omega, t, h, m, hold)
        if inc.shape != (t.size, m):
            raise ValueError(f"omega(t) must return an array of shape ({m},)")
    drive = np.ascontiguousarray(inc @ Bw.T)
    e = np.empty((t.size, n))
    _error_recursion(np.ascontiguousarray(h * K), drive, np.ascontiguousarray(e0, dtype=float), d, e)
    return t, e, w


@njit(cache=True)
def _error_recursion(hK, drive, e0, d, e):
    """``e_{k+1} = e_k - hK e_{k-d} - drive_k`` into ``e`` (``e_{j<0} = e0``); ``inf`` once past 1e100."""
    n = e0.shape[0]
    e[0] = e0
    for k in range(e.shape[0] - 1):
        past = e[k - d] if k >= d else e0
        big = 0.0
        for i in range(n):
            acc = e[k, i] - drive[k, i]
            for j in range(n):
                acc -= hK[i, j] * past[j]
            e[k + 1, i] = acc
            big = max(big, abs(acc)) if acc == acc else math.inf
        if not big < _DIVERGED:
            e[k + 1:] = np.inf            # an unstable run is stopped before it overflows
            return


def simulate_sampled_error_exact_check(K, Bw, amplitude, frequency, h, steps, e0):
    """Closed form of the Euler loop without delay under ``omega = a cos(f t)`` (for the tests).

    ``e_k = Phi^k (e0 - p_0) + p_k`` with the periodic particular solution
    ``p_k = Re(c z^k)``, ``z = exp(i f h)``, ``(z I - Phi) c = -h B_w a``.

    Parameters
    ----------
    K : array_like, shape (n, n), a Design or a controller
        The gain of ``e' = -K e - B_w omega``.
    Bw : array_like, shape (n,) or (n, m)
        Disturbance matrix of the error model.
    amplitude, frequency : float
        ``omega = amplitude cos(frequency t)``.
    h : float
        Period (s), > 0.
    steps : int
        Number of periods.
    e0 : array_like, shape (n,)
        Initial error.

    Returns
    -------
    numpy.ndarray, shape (steps + 1, n)
    """
    K = _gain(K)
    n = K.shape[0]
    Bw = as_disturbance_matrix(Bw, "Bw", rows=n)
    h = check_period(h)
    Phi = np.eye(n) - h * K
    a = np.atleast_1d(np.asarray(amplitude, dtype=float))
    z = np.exp(1j * frequency * h)
    c = np.linalg.solve(z * np.eye(n) - Phi, -h * (Bw @ a).astype(complex))
    k = np.arange(steps + 1)
    particular = (c[None, :] * (z ** k)[:, None]).real
    out = np.empty((steps + 1, n))
    hom = np.asarray(e0, dtype=float) - particular[0]
    for i in range(steps + 1):
        out[i] = hom + particular[i]
        hom = Phi @ hom
    return out


# --- stability limits ------------------------------------------------------------------------

def spectral_radius(A):
    """Largest eigenvalue modulus of a square matrix.

    Parameters
    ----------
    A : array_like, shape (n, n)
    """
    A = as_array(A, "A", ndim_min=2)
    return float(np.max(np.abs(np.linalg.eigvals(A))))


def stability_limit(K):
    """The longest period ``h*`` for which the Euler / ZOH loop is stable: ``min 2 Re(l) / |l|^2``.

    ``1 - h lambda`` is inside the unit circle iff ``|1 - h lambda|^2 =
    1 - 2 h Re(lambda) + h^2 |lambda|^2 < 1``, i.e. ``h < 2 Re(lambda) /
    |lambda|^2``; for real eigenvalues (every design of the paper) this is
    ``2 / lambda_max(K) = 2 / rho(K)``.

    Parameters
    ----------
    K : array_like, shape (n, n), a Design or a controller

    Returns
    -------
    float
        ``h*`` in seconds (the loop is stable for ``0 < h < h*``).

    Raises
    ------
    ValueError
        If an eigenvalue of ``K`` has a non-positive real part.
    """
    lam = _eigenvalues(_gain(K))
    _check_stable(lam)
    return float(np.min(2.0 * lam.real / np.abs(lam) ** 2))


def non_oscillation_limit(K):
    """The longest period with ``h lambda_max <= 1`` (every real mode of ``I - hK`` in ``[0, 1)``).

    For complex eigenvalues the value ``min Re(l) / |l|^2`` is returned (half
    the stability limit), the same "half the limit" margin.

    Parameters
    ----------
    K : array_like, shape (n, n), a Design or a controller
        The gain of ``e' = -K e - B_w omega``.
    """
    return 0.5 * stability_limit(K)


def delayed_loop_matrix(K, h, d):
    """State matrix of ``e_{k+1} = e_k - h K e_{k-d}`` on the stacked state ``(e_k, ..., e_{k-d})``.

    Parameters
    ----------
    K : array_like, shape (n, n), a Design or a controller
        The gain of ``e' = -K e - B_w omega``.
    h : float
        Period (s), > 0.
    d : int
        Delay in periods, >= 0.

    Returns
    -------
    numpy.ndarray, shape (n (d+1), n (d+1))
    """
    K = _gain(K)
    h = check_period(h)
    d = check_delay(d)
    n = K.shape[0]
    A = np.zeros((n * (d + 1), n * (d + 1)))
    A[:n, :n] = np.eye(n)
    A[:n, n * d:n * (d + 1)] -= h * K
    for i in range(d):
        A[n * (i + 1):n * (i + 2), n * i:n * (i + 1)] = np.eye(n)
    return A


def discrete_delay_limit(d):
    """Largest ``a = h lambda`` for which ``z^{d+1} - z^d + a`` has all roots inside the unit circle.

    At the limit a root crosses the circle at ``z = exp(i phi)``: ``|z - 1| =
    a`` gives ``a = 2 sin(phi / 2)`` and the phase condition ``d phi + (pi +
    phi) / 2 = pi`` gives ``phi = pi / (2d + 1)``.  So
    ``a* = 2 sin(pi / (2 (2d + 1)))``: 2, 1, 0.618 for ``d = 0, 1, 2``.

    Parameters
    ----------
    d : int
        Delay in periods, >= 0.

    Returns
    -------
    float
    """
    d = check_delay(d)
    return 2.0 * math.sin(math.pi / (2 * (2 * d + 1)))


def _max_root(a, d):
    coeffs = np.zeros(d + 2)
    coeffs[0], coeffs[1], coeffs[-1] = 1.0, -1.0, a
    if d == 0:
        coeffs = np.array([1.0, -1.0 + a])
    return float(np.max(np.abs(np.roots(coeffs))))


def discrete_delay_limit_numeric(d, *, tol=1e-12):
    """:func:`discrete_delay_limit` found numerically: bisection on the roots of ``z^{d+1} - z^d + a``.

    Parameters
    ----------
    d : int
        Delay in periods, >= 0.
    tol : float
        Absolute tolerance of the bisection on ``a``.
    """
    d = check_delay(d)
    lo, hi = 0.0, 2.0 + 1e-9
    if _max_root(hi, d) < 1:
        return hi
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if _max_root(mid, d) < 1:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def delay_margin(K):
    """Largest pure delay ``tau`` (seconds) that ``e' = -K e(t - tau)`` tolerates.

    For an eigenvalue ``lambda = |lambda| exp(i phi)`` the mode
    ``e' = -lambda e(t - tau)`` first has a root ``s = i w`` when ``|w| =
    |lambda|`` and ``w tau = pi/2 - |phi|``; so ``tau* = min (pi/2 - |phi|) /
    |lambda|``, which is ``pi / (2 lambda_max)`` for real eigenvalues.

    Parameters
    ----------
    K : array_like, shape (n, n), a Design or a controller
        The gain of ``e' = -K e - B_w omega``.

    Raises
    ------
    ValueError
        If an eigenvalue has a non-positive real part.
    """
    lam = _eigenvalues(_gain(K))
    _check_stable(lam)
    return float(np.min((0.5 * np.pi - np.abs(np.angle(lam))) / np.abs(lam)))


def sampled_delay_limit(K, delay):
    """Longest period ``h`` for which the loop with a delay of ``delay`` periods is stable.

    For real eigenvalues ``h* = discrete_delay_limit(d) / lambda_max``;
    otherwise found numerically (:func:`stability_limit_numeric`).

    Parameters
    ----------
    K : array_like, shape (n, n), a Design or a controller
        The gain of ``e' = -K e - B_w omega``.
    delay : int
        Delay in periods, >= 0.
    """
    K = _gain(K)
    d = check_delay(delay)
    lam = _eigenvalues(K)
    _check_stable(lam)
    if np.all(np.abs(lam.imag) <= 1e-9 * np.abs(lam)):
        return discrete_delay_limit(d) / float(lam.real.max())
    return stability_limit_numeric(K, delay=d)


def stability_limit_numeric(K, *, delay=0, rtol=1e-10):
    """The stability limit on ``h`` by bisection on the spectral radius of :func:`delayed_loop_matrix`.

    Parameters
    ----------
    K : array_like, shape (n, n), a Design or a controller
        The gain of ``e' = -K e - B_w omega``.
    delay : int
        Delay in periods, >= 0.
    rtol : float
        Relative accuracy of the bisection on ``h``.
    """
    K = _gain(K)
    d = check_delay(delay)
    lam = _eigenvalues(K)
    _check_stable(lam)
    lo, hi = 0.0, 4.0 / float(np.abs(lam).max())
    while spectral_radius(delayed_loop_matrix(K, hi, d)) < 1:
        lo, hi = hi, 2 * hi
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        if spectral_radius(delayed_loop_matrix(K, mid, d)) < 1:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


# --- the gain gamma needs, and the gamma a period allows ---------------------------------------

def dc_gain(K, Bw):
    """``||K^-1 B_w||_2``: the low-frequency gain of ``(sI + K)^-1 B_w``, a lower bound on its H-infinity norm.

    Parameters
    ----------
    K : array_like, shape (n, n), a Design or a controller
        The gain of ``e' = -K e - B_w omega``.
    Bw : array_like, shape (n,) or (n, m)
        Disturbance matrix of the error model.
    """
    K = _gain(K)
    Bw = as_disturbance_matrix(Bw, "Bw", rows=K.shape[0])
    return float(np.linalg.norm(np.linalg.solve(K, Bw), 2))


def minimum_gain(Bw, gamma):
    """``||B_w||_2 / gamma``: the smallest ``lambda_max(K)`` compatible with attenuation ``gamma``.

    For ``K = kI`` the DC gain ``||B_w|| / k <= gamma`` gives ``k >= ||B_w|| /
    gamma``; for a symmetric ``K``, ``||K^-1 B_w|| >= ||B_w|| / lambda_max``
    gives the same bound on ``lambda_max``; over the gains Theorem 1 certifies
    it is the infimum of ``lambda_max`` (``lmi_gain`` with the
    minimum-eigenvalue objective finds it).

    Parameters
    ----------
    Bw : array_like, shape (n,) or (n, m)
        Disturbance matrix of the error model.
    gamma : float
        Attenuation level, > 0.
    """
    gamma = check_period(gamma, "gamma")
    Bw = as_array(Bw, "Bw")
    return float(np.linalg.norm(Bw.reshape(Bw.shape[0], -1), 2)) / gamma


def _criterion(criterion):
    if criterion not in CRITERIA:
        raise ValueError(f"criterion must be one of {sorted(CRITERIA)}, got {criterion!r}")
    return CRITERIA[criterion]


def longest_period(Bw, gamma, criterion="stability"):
    """Longest period at which attenuation ``gamma`` is attainable: ``c gamma / ||B_w||``.

    ``c = 2`` (``"stability"``: ``h lambda_max < 2`` with ``lambda_max >=
    ||B_w|| / gamma``; a strict bound, not attained) or ``c = 1``
    (``"non-oscillating"``: ``h lambda_max <= 1``).

    Parameters
    ----------
    Bw : array_like, shape (n,) or (n, m)
        Disturbance matrix of the error model.
    gamma : float
        Attenuation level, > 0.
    criterion : {"stability", "non-oscillating"}
        See :data:`CRITERIA`.
    """
    return _criterion(criterion) / minimum_gain(Bw, gamma)


def attainable_gamma(Bw, h, criterion="stability"):
    """Best attenuation attainable at period ``h``: ``h ||B_w|| / c`` (``c`` as in :func:`longest_period`).

    ``h`` may be an array of periods.  With ``"non-oscillating"`` the value
    ``h ||B_w||`` is also the smallest H-infinity norm of the sampled loop over
    scalar gains ``K = kI`` (attained at ``h k = 1``; see
    :func:`discrete_hinf_norm`).

    Parameters
    ----------
    Bw : array_like, shape (n,) or (n, m)
        Disturbance matrix of the error model.
    h : float or array_like
        Period(s) in seconds, > 0.
    criterion : {"stability", "non-oscillating"}
        See :data:`CRITERIA`.
    """
    c = _criterion(criterion)
    h_arr = as_array(h, "h", ndim_min=0)
    if not np.all(h_arr > 0):
        raise ValueError(f"h must be > 0, got {h_arr.min()}")
    Bw = as_array(Bw, "Bw")
    beta = float(np.linalg.norm(Bw.reshape(Bw.shape[0], -1), 2))
    out = beta * h_arr / c
    return float(out) if out.ndim == 0 else out


def _modal(K, Bw):
    """``(lam, V, c)`` with ``K = V diag(lam) V^-1`` and ``c = V^-1 B_w``, or None if ``V`` is ill conditioned."""
    lam, V = np.linalg.eig(K)
    if np.linalg.cond(V) > 1e8:
        return None
    return lam, V, np.linalg.solve(V, Bw.astype(complex))


def _peak(values_of, grid):
    """Largest value of ``values_of`` (vectorised over a 1-D grid), refined by golden-section search."""
    values = values_of(grid)
    i = int(np.argmax(values))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
    g = 0.5 * (math.sqrt(5) - 1)
    for _ in range(60):
        a, b = hi - g * (hi - lo), lo + g * (hi - lo)
        va, vb = values_of(np.array([a, b]))
        if va > vb:
            hi = b
        else:
            lo = a
    return max(float(values.max()), float(values_of(np.array([0.5 * (lo + hi)]))[0]))


def _norms(V, c, diag):
    """``||V diag(d) c||_2`` (largest singular value) for each row ``d`` of ``diag`` (F, n)."""
    M = V[None, :, :] @ (diag[:, :, None] * c[None, :, :])
    if M.shape[2] == 1:
        return np.linalg.norm(M[:, :, 0], axis=1)
    return np.linalg.svd(M, compute_uv=False)[:, 0]


def discrete_hinf_norm(K, Bw, h, *, delay=0, n_freq=4000):
    """H-infinity norm of the sampled loop ``omega_k -> e_k`` (Euler, delay ``d``), on the unit circle.

    ``G(z) = -h (z^{d+1} I - z^d I + h K)^-1 z^d B_w``, evaluated at ``z = exp(i theta)`` for ``theta = 0``
    and ``n_freq`` log-spaced values from ``1e-6`` to ``pi`` (Nyquist), through the eigendecomposition of
    ``K``; the peak is refined by a golden-section search.  Returns ``inf`` for an unstable loop.

    Parameters
    ----------
    K : array_like, shape (n, n), a Design or a controller
        The gain of ``e' = -K e - B_w omega``.
    Bw : array_like, shape (n,) or (n, m)
        Disturbance matrix of the error model.
    h : float
        Period (s), > 0.
    delay : int
        Delay in periods, >= 0.
    n_freq : int
        Number of frequencies of the sweep.
    """
    K = _gain(K)
    n = K.shape[0]
    Bw = as_disturbance_matrix(Bw, "Bw", rows=n)
    h = check_period(h)
    d = check_delay(delay)
    if spectral_radius(delayed_loop_matrix(K, h, d)) >= 1:
        return math.inf
    modal = _modal(K, Bw)
    if modal is None:                       # not diagonalisable in practice: one solve per frequency
        I = np.eye(n)

        def values_of(thetas):
            out = []
            for th in thetas:
                z = np.exp(1j * th)
                out.append(np.linalg.norm(np.linalg.solve(z ** (d + 1) * I - z ** d * I + h * K, h * Bw), 2))
            return np.array(out)
    else:
        lam, V, c = modal

        def values_of(thetas):
            z = np.exp(1j * np.asarray(thetas))[:, None]
            return h * _norms(V, c, 1.0 / (z ** (d + 1) - z ** d + h * lam[None, :]) * z ** d)

    return _peak(values_of, np.concatenate([[0.0], np.logspace(-6, np.log10(np.pi), n_freq)]))


def continuous_hinf_norm(K, Bw, *, n_freq=4000):
    """H-infinity norm of ``(sI + K)^-1 B_w`` (frequency sweep from 0 and ``1e-3`` to ``1e3 rho(K)`` rad/s).

    Parameters
    ----------
    K : array_like, shape (n, n), a Design or a controller
        The gain of ``e' = -K e - B_w omega``.
    Bw : array_like, shape (n,) or (n, m)
        Disturbance matrix of the error model.
    n_freq : int
        Number of frequencies of the sweep.
    """
    K = _gain(K)
    n = K.shape[0]
    Bw = as_disturbance_matrix(Bw, "Bw", rows=n)
    lam = _eigenvalues(K)
    _check_stable(lam)
    rho = float(np.abs(lam).max())
    grid = np.concatenate([[0.0], np.logspace(-3, np.log10(1e3 * rho), n_freq)])
    modal = _modal(K, Bw)
    if modal is None:
        I = np.eye(n)
        return float(max(np.linalg.norm(np.linalg.solve(1j * w * I + K, Bw), 2) for w in grid))
    lam, V, c = modal
    return _peak(lambda ws: _norms(V, c, 1.0 / (1j * np.asarray(ws)[:, None] + lam[None, :])), grid)


def gain_bound_excess(K, Bw, gamma):
    """How far a gain is above the minimum that ``gamma`` requires.

    Parameters
    ----------
    K : array_like, shape (n, n), a Design or a controller
        The gain of ``e' = -K e - B_w omega``.
    Bw : array_like, shape (n,) or (n, m)
        Disturbance matrix of the error model.
    gamma : float
        Attenuation level, > 0.

    Returns
    -------
    dict
        ``lambda_max`` and ``spectral_norm`` and ``frobenius_norm`` of ``K``,
        ``bound = ||B_w|| / gamma`` and the three ratios ``*_ratio``.  Over
        every stable ``K`` that meets ``gamma``, ``||K||_2 >= ||B_w|| /
        ||K^-1 B_w|| >= bound`` and ``||K||_F >= ||K||_2``; both infima are
        ``bound`` (``K = bound u u^T + eps I`` with ``u = B_w / ||B_w||``
        meets ``gamma`` exactly for one disturbance column, as ``eps -> 0``).
        For ``lambda_max`` the bound holds for symmetric ``K`` and over the
        gains Theorem 1 certifies.
    """
    K = _gain(K)
    bound = minimum_gain(Bw, gamma)
    lam_max = float(np.max(_eigenvalues(K).real))
    spec = float(np.linalg.norm(K, 2))
    frob = float(np.linalg.norm(K))
    return {"lambda_max": lam_max, "spectral_norm": spec, "frobenius_norm": frob, "bound": bound,
            "lambda_max_ratio": lam_max / bound, "spectral_norm_ratio": spec / bound,
            "frobenius_norm_ratio": frob / bound}
