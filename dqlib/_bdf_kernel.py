"""A compiled variable-order BDF integrator for the robot's closed loop (internal; see :mod:`dqlib.closedloop`).

The method is scipy's ``BDF`` (``scipy.integrate._ivp.bdf``), ported to numba line by line:
the numerical differentiation formulas of orders 1 to 5 with the quasi-constant step size of
Shampine & Reichelt (1997, "The MATLAB ODE suite"), the backward differences ``D`` as its
state, a simplified Newton iteration with a Jacobian kept across steps (re-evaluated only when
the iteration fails to converge), scipy's error estimate, order selection and dense output
(the interpolating polynomial of the differences).  The right-hand side and its Jacobian are
:func:`dqlib._loop_kernels._rhs` and :func:`~dqlib._loop_kernels._jacobian_at` (the closed form).

Where the Rosenbrock method of :func:`dqlib._loop_kernels.rodas` spends six right-hand sides and
one Jacobian on every step, this one spends one or two right-hand sides per step and a Jacobian
only when its Newton iteration stalls: on the Section V run (rtol 1e-9) 3382 right-hand sides and
35 Jacobians against Rodas4P2's 4208 and 677 (rtol 1e-8), two thirds of its time, at four times
its error.

Like :func:`~dqlib._loop_kernels.rodas_resume` it can stop after the step that fills a given
output point and continue later with the same steps (its whole state is in the ``state`` arrays),
which is what lets a second thread compute the outputs of the finished part of a run.
"""

import math

import numpy as np
from numba import njit

from ._loop_kernels import (MAX_STEPS, NOT_FINITE, OK, STEP_TOO_SMALL, _exact_workspace, _jacobian,
                            _jacobian_at, _lu, _lu_solve, _rhs, _workspace)

MAX_ORDER = 5
NEWTON_MAXITER = 4
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
_KAPPA = np.array([0.0, -0.1850, -1.0 / 9.0, -0.0823, -0.0415, 0.0])
_GAMMA = np.concatenate((np.zeros(1), np.cumsum(1.0 / np.arange(1, MAX_ORDER + 1))))
_ALPHA = (1.0 - _KAPPA) * _GAMMA
_ERROR_CONST = _KAPPA * _GAMMA + 1.0 / np.arange(1, MAX_ORDER + 2)
#: Length of the scalar part of the state (``t, h_abs, order, n_equal_steps, steps, rejected, nfev,
#: njev, fallbacks, next output, started, LU valid``).
HEAD = 12
_EPS = np.finfo(float).eps


def bdf_state(n):
    """The state arrays of :func:`bdf_resume` for ``n`` joints, set to "not started"."""
    return (np.zeros(HEAD), np.zeros((MAX_ORDER + 3, n)), np.zeros((n, n)), np.zeros((n, n)),
            np.zeros(n, dtype=np.int64))


@njit(cache=True)
def _compute_R(order, factor, R):
    # scipy's compute_R: M[0] = 1, M[i, j] = (i - 1 - factor j) / i, cumulative product down the rows
    for j in range(order + 1):
        R[0, j] = 1.0
    for i in range(1, order + 1):
        R[i, 0] = 0.0
        for j in range(1, order + 1):
            R[i, j] = R[i - 1, j] * ((i - 1 - factor * j) / i)


@njit(cache=True)
def _change_D(D, order, factor, R, U, RU, tmp):
    """``D[:order + 1] = (R U)^T D[:order + 1]`` (scipy's change_D: the same polynomial, a new step)."""
    _compute_R(order, factor, R)
    _compute_R(order, 1.0, U)
    n = D.shape[1]
    for i in range(order + 1):
        for j in range(order + 1):
            s = 0.0
            for k in range(order + 1):
                s += R[i, k] * U[k, j]
            RU[i, j] = s
    for j in range(order + 1):
        for c in range(n):
            s = 0.0
            for i in range(order + 1):
                s += RU[i, j] * D[i, c]
            tmp[j, c] = s
    for j in range(order + 1):
        for c in range(n):
            D[j, c] = tmp[j, c]


@njit(cache=True)
def _rms(v, scale):
    s = 0.0
    for i in range(v.shape[0]):
        r = v[i] / scale[i]
        s += r * r
    return math.sqrt(s / v.shape[0])


@njit(cache=True)
def _new_jacobian(t, y, p, w, ew, Jm, f, dirv, cmd, jac_mode):
    """``d f / d q`` at ``(t, y)`` (closed form, else forward differences); returns (finite, fallbacks, nfev)."""
    ok, used = _rhs(t, y, p, w, f, dirv, cmd)
    if not ok:
        return False, used, 1
    if jac_mode == 2 and used == 0 and _jacobian_at(t, p, Jm, ew, w, cmd, dirv):
        return True, used, 1
    used += _jacobian(t, y, f, p, w, Jm, 1 if jac_mode == 1 else 0)
    return True, used, 1 if jac_mode == 1 else 1 + y.shape[0]


@njit(cache=True, nogil=True)
def bdf_resume(q0, t_eval, p, rtol, atol, h0, max_step, max_steps, jac_mode, Q, k_stop, state):
    """Integrate ``q' = f(t, q)`` with scipy's BDF; ``Q[k] = q(t_eval[k])`` by the dense output.

    Stops after the first accepted step that fills ``Q[k_stop - 1]`` (``k_stop = len(t_eval)``: the
    whole run); ``state`` (:func:`bdf_state`) carries everything to the next call, which continues
    with the same steps.  Returns ``(status, steps, rejected, nfev, njev, fallbacks, t_reached)``.
    """
    hdr, D, J, LU, piv = state
    n = q0.shape[0]
    T = t_eval.shape[0]
    t_end = t_eval[T - 1]
    w = _workspace(n)
    ew = _exact_workspace(n)
    f = np.empty(n)
    dirv = np.empty(n)
    cmd = np.empty(n)
    y_pred = np.empty(n)
    y = np.empty(n)
    d = np.empty(n)
    dy = np.empty(n)
    psi = np.empty(n)
    scale = np.empty(n)
    err = np.empty(n)
    R = np.empty((MAX_ORDER + 1, MAX_ORDER + 1))
    U = np.empty((MAX_ORDER + 1, MAX_ORDER + 1))
    RU = np.empty((MAX_ORDER + 1, MAX_ORDER + 1))
    tmp = np.empty((MAX_ORDER + 1, n))
    newton_tol = max(10.0 * _EPS / rtol, min(0.03, rtol ** 0.5))
    if hdr[10] == 0.0:
        t = t_eval[0]
        for i in range(n):
            Q[0, i] = q0[i]
        ok, used, nf = _new_jacobian(t, q0, p, w, ew, J, f, dirv, cmd, jac_mode)
        if not ok:
            return NOT_FINITE, 0, 0, nf, 1, used, t
        h_abs = min(h0, max_step, t_end - t)
        for i in range(n):
            D[0, i] = q0[i]
            D[1, i] = f[i] * h_abs
        order, n_equal, steps, rejected, nfev, njev, out_k, lu_ok = 1, 0, 0, 0, nf, 1, 1, False
    else:
        t, h_abs = hdr[0], hdr[1]
        order, n_equal, steps, rejected = int(hdr[2]), int(hdr[3]), int(hdr[4]), int(hdr[5])
        nfev, njev, used, out_k, lu_ok = int(hdr[6]), int(hdr[7]), int(hdr[8]), int(hdr[9]), hdr[11] != 0.0
    status = OK
    while t < t_end and out_k < k_stop:
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        if h_abs > max_step:
            _change_D(D, order, max_step / h_abs, R, U, RU, tmp)
            h_abs = max_step
            n_equal = 0
        elif h_abs < min_step:
            _change_D(D, order, min_step / h_abs, R, U, RU, tmp)
            h_abs = min_step
            n_equal = 0
        current_jac = False
        accepted = False
        n_iter = 0
        t_new = t
        while not accepted:
            if h_abs < min_step:
                status = STEP_TOO_SMALL
                break
            if steps + rejected >= max_steps:
                status = MAX_STEPS
                break
            t_new = t + h_abs
            if t_new > t_end:
                t_new = t_end
                _change_D(D, order, abs(t_new - t) / h_abs, R, U, RU, tmp)
                n_equal = 0
                lu_ok = False
            h = t_new - t
            h_abs = abs(h)
            for i in range(n):
                s = 0.0
                for k in range(order + 1):
                    s += D[k, i]
                y_pred[i] = s
                scale[i] = atol + rtol * abs(s)
            for i in range(n):
                s = 0.0
                for k in range(1, order + 1):
                    s += D[k, i] * _GAMMA[k]
                psi[i] = s / _ALPHA[order]
            c = h / _ALPHA[order]
            converged = False
            while not converged:
                if not lu_ok:
                    for i in range(n):
                        for j in range(n):
                            LU[i, j] = -c * J[i, j]
                        LU[i, i] += 1.0
                    lu_ok = _lu(LU, piv)
                    if not lu_ok:
                        break
                # solve_bdf_system: simplified Newton from the prediction
                for i in range(n):
                    y[i] = y_pred[i]
                    d[i] = 0.0
                dy_norm_old = -1.0
                converged = False
                for k in range(NEWTON_MAXITER):
                    n_iter = k + 1
                    ok, uu = _rhs(t_new, y, p, w, f, dirv, cmd)
                    nfev += 1
                    used += uu
                    if not ok:
                        break
                    for i in range(n):
                        dy[i] = c * f[i] - psi[i] - d[i]
                    _lu_solve(LU, piv, dy)
                    dy_norm = _rms(dy, scale)
                    rate = dy_norm / dy_norm_old if dy_norm_old >= 0.0 else -1.0
                    if rate >= 0.0 and (rate >= 1.0 or
                                        rate ** (NEWTON_MAXITER - k) / (1.0 - rate) * dy_norm > newton_tol):
                        break
                    for i in range(n):
                        y[i] += dy[i]
                        d[i] += dy[i]
                    if dy_norm == 0.0 or (rate >= 0.0 and rate / (1.0 - rate) * dy_norm < newton_tol):
                        converged = True
                        break
                    dy_norm_old = dy_norm
                if not converged:
                    if current_jac:
                        break
                    ok, uu, nf = _new_jacobian(t_new, y_pred, p, w, ew, J, f, dirv, cmd, jac_mode)
                    nfev += nf
                    njev += 1
                    used += uu
                    if not ok:
                        break
                    lu_ok = False
                    current_jac = True
            if not converged:
                h_abs *= 0.5
                _change_D(D, order, 0.5, R, U, RU, tmp)
                n_equal = 0
                lu_ok = False
                rejected += 1
                continue
            safety = 0.9 * (2 * NEWTON_MAXITER + 1) / (2 * NEWTON_MAXITER + n_iter)
            for i in range(n):
                scale[i] = atol + rtol * abs(y[i])
                err[i] = _ERROR_CONST[order] * d[i]
            error_norm = _rms(err, scale)
            if error_norm > 1.0:
                factor = max(MIN_FACTOR, safety * error_norm ** (-1.0 / (order + 1)))
                h_abs *= factor
                _change_D(D, order, factor, R, U, RU, tmp)
                n_equal = 0
                rejected += 1
            else:
                accepted = True
        if not accepted:
            if status == OK:
                status = NOT_FINITE
            break
        steps += 1
        n_equal += 1
        h_step = t_new - t
        for i in range(n):
            D[order + 2, i] = d[i] - D[order + 1, i]
            D[order + 1, i] = d[i]
        for k in range(order, -1, -1):
            for i in range(n):
                D[k, i] += D[k + 1, i]
        # dense output onto the grid points in (t, t_new]: the polynomial of the differences
        while out_k < T and t_eval[out_k] <= t_new:
            tk = t_eval[out_k]
            for i in range(n):
                Q[out_k, i] = D[0, i]
            prod = 1.0
            for j in range(order):
                prod *= (tk - (t_new - h_step * j)) / (h_step * (1 + j))
                for i in range(n):
                    Q[out_k, i] += D[j + 1, i] * prod
            out_k += 1
        t = t_new
        if t >= t_end:
            break
        if n_equal < order + 1:
            continue
        # order selection
        if order > 1:
            for i in range(n):
                err[i] = _ERROR_CONST[order - 1] * D[order, i]
            e_m = _rms(err, scale)
        else:
            e_m = math.inf
        if order < MAX_ORDER:
            for i in range(n):
                err[i] = _ERROR_CONST[order + 1] * D[order + 2, i]
            e_p = _rms(err, scale)
        else:
            e_p = math.inf
        best = -1
        best_factor = -1.0
        for k, e in ((0, e_m), (1, error_norm), (2, e_p)):
            fac = math.inf if e == 0.0 else e ** (-1.0 / (order + k))
            if fac > best_factor:
                best_factor = fac
                best = k
        order += best - 1
        factor = min(MAX_FACTOR, safety * best_factor)
        h_abs *= factor
        _change_D(D, order, factor, R, U, RU, tmp)
        n_equal = 0
        lu_ok = False
    if status == OK and t >= t_end:
        for k in range(out_k, T):
            for i in range(n):
                Q[k, i] = D[0, i]
        out_k = T
    hdr[0], hdr[1], hdr[2], hdr[3], hdr[4], hdr[5] = t, h_abs, order, n_equal, steps, rejected
    hdr[6], hdr[7], hdr[8], hdr[9], hdr[10], hdr[11] = nfev, njev, used, out_k, 1.0, 1.0 if lu_ok else 0.0
    return status, steps, rejected, nfev, njev, used, t
