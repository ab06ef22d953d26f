"""A plain NumPy reference of the sampled arm, to check :func:`dqlib.closedloop.simulate_sampled_batch`.

``theta_{k+1} = theta_k + h (sat(theta'_c(k - d)) + W(theta_k) omega_k)``, vectorised over runs with NumPy
(no numba): a second, independent implementation of the compiled sampled loop, used by tests/test_studies.py.
"""

import math

import numpy as np

from dqlib import algebra, studies as st
from dqlib._validation import as_array, as_disturbance_matrix
from dqlib.controllers import as_controller
from dqlib.sampled_data import check_delay, check_joint_speed_limits, check_period


def _law_arrays(controllers, x_d, n_runs):
    """Stack ``(T, K)`` of each controller (``theta' = (T J)^+ K T (x_d - x)``) as (N, 8, 8) arrays."""
    if not isinstance(controllers, (list, tuple)):
        controllers = [controllers] * n_runs
    if len(controllers) != n_runs:
        raise ValueError(f"got {len(controllers)} controllers for {n_runs} runs")
    Ts, Ks = [], []
    for c in controllers:
        T, K = as_controller(c).law_matrices(x_d)
        Ts.append(T)
        Ks.append(K)
    return np.array(Ts), np.array(Ks)


def sampled_arm_reference(robot, controllers, q0, x_d, B, omega, *, h, t1=None, steps=None, delay=0,
                          injection="J+B", joint_speed_limit=None, n_runs=None):
    """The arm under a digital controller: ``theta_{k+1} = theta_k + h (sat(theta'_c(k - d)) + W(theta_k) omega_k)``.

    A plain NumPy reference of :func:`dqlib.closedloop.simulate_sampled_batch` (Euler hold, one true arm, no
    model error), for the tests; unlike it, ``h`` may differ per run (with ``omega=None``):
    the command computed from the pose measured at ``t_{k-d}`` is applied, clipped per joint to
    ``joint_speed_limit``, over ``[t_k, t_k + h)``; the disturbance's joint velocity ``W(theta_k) omega(t_k)``
    (:func:`dqlib.studies.injection_matrix`) is added.

    Parameters
    ----------
    robot : SerialManipulator
    controllers : controller, Design, (8, 8) gain, or a list of them (one per run)
    q0 : array_like, shape (n,) or (N, n)
    x_d : array_like, shape (8,)
    B : array_like
        As for :func:`dqlib.studies.injection_matrix`.
    omega : callable ``t -> (m,)`` or None
    h : float or array_like (N,)
        Period (s), > 0; one per run is allowed when ``omega`` is None.
    t1 : float, optional
        Final time (s), > 0; or give ``steps``, the number of periods.
    delay : int
        Delay in periods, >= 0.
    injection : str
    joint_speed_limit : array_like (n,) or float, optional
        Per-joint limits (rad/s), > 0.

    Returns
    -------
    t : (T,) or (N, T)   q : (N, T, n)   e : (N, T, 8)   theta_dot : (N, T, n) applied commands (after
    clipping)
    """
    if np.ndim(h) == 0:
        h = check_period(h)
    else:
        h = np.array([check_period(v) for v in np.asarray(h, dtype=float)])
        if omega is not None:
            raise ValueError("one period per run (h of shape (N,)) needs omega=None")
    if steps is None:
        if t1 is None:
            raise ValueError("give t1 or steps")
        steps = int(math.floor(check_period(t1, "t1") / np.max(h) + 1e-9))
    if not (isinstance(steps, (int, np.integer)) and steps >= 1):
        raise ValueError(f"steps must be a positive integer, got {steps!r}")
    d = check_delay(delay)
    st._check_injection(injection)
    n = robot.dof
    q0 = as_array(q0, "q0")
    if q0.ndim == 1:
        N_runs = n_runs or (len(controllers) if isinstance(controllers, (list, tuple)) else 1)
        q0 = np.tile(q0, (N_runs, 1))
    N_runs = q0.shape[0]
    h_col = np.broadcast_to(np.asarray(h, dtype=float), (N_runs,))[:, None]
    if joint_speed_limit is None:
        lim = None
    elif np.ndim(joint_speed_limit) == 2:
        lim = np.array([check_joint_speed_limits(row, n) for row in np.asarray(joint_speed_limit, dtype=float)])
        if lim.shape[0] != N_runs:
            raise ValueError(f"joint_speed_limit of shape (N, n) must have N = {N_runs} rows, got {lim.shape}")
    else:
        lim = check_joint_speed_limits(joint_speed_limit, n)
    x_d = np.asarray(x_d, dtype=float)
    T, K = _law_arrays(controllers, x_d, N_runs)
    t = h * np.arange(steps + 1) if np.ndim(h) == 0 else h[:, None] * np.arange(steps + 1)
    Bm = as_disturbance_matrix(B, rows=n if injection == "joint" else 8)
    q = np.empty((N_runs, steps + 1, n))
    e = np.empty((N_runs, steps + 1, 8))
    td = np.zeros((N_runs, steps + 1, n))
    q[:, 0] = q0
    history = []
    C8 = np.asarray(algebra.C8_DIAG)
    Tinv_e = algebra._haminus8(x_d) * C8[None, :]
    for k in range(steps + 1):
        x, J = robot.fkm_and_jacobian(q[:, k])
        e[:, k] = (x_d - x) @ Tinv_e.T
        if k == steps:
            break
        A = T @ J
        rhs = (K @ (T @ (x_d - x)[..., None]))
        At = np.swapaxes(A, 1, 2)
        cmd = np.linalg.solve(At @ A, At @ rhs)[..., 0]
        history.append(cmd)
        applied = history[k - d] if k >= d else np.zeros_like(cmd)
        if lim is not None:
            applied = np.clip(applied, -lim, lim)
        td[:, k] = applied
        w = np.zeros(Bm.shape[1]) if omega is None else np.atleast_1d(np.asarray(omega(k * h), dtype=float))
        if injection == "joint":
            dist = np.broadcast_to(Bm @ w, (N_runs, n))
        else:
            v = Bm @ w
            if injection == "J+B":
                rhs_w = np.broadcast_to(v, (N_runs, 8))
            elif injection == "N+Bw":
                Nmat = Tinv_e @ J
                Bw = Tinv_e @ v
                Nt = np.swapaxes(Nmat, 1, 2)
                dist = np.linalg.solve(Nt @ Nmat, Nt @ np.broadcast_to(Bw, (N_runs, 8))[..., None])[..., 0]
            elif injection == "twist-base":
                rhs_w = 0.5 * algebra._mul(np.broadcast_to(v, x.shape), x)
            else:
                rhs_w = 0.5 * algebra._mul(x, np.broadcast_to(v, x.shape))
            if injection != "N+Bw":
                Jt = np.swapaxes(J, 1, 2)
                dist = np.linalg.solve(Jt @ J, Jt @ rhs_w[..., None])[..., 0]
        q[:, k + 1] = q[:, k] + h_col * (applied + dist)
        if not np.all(np.isfinite(q[:, k + 1])):
            q[:, k + 1:] = np.nan
            e[:, k + 1:] = np.nan
            break
    return t, q, e, td
