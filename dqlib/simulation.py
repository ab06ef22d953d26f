"""Closed-loop simulation: the error model and the robot model.

*Error model* (what the theorems analyse): eq. (8) closed by
``theta' = N^+ K vec e`` with ``N N^+ = I``,

.. math::  \\dot e = -K e - B_w \\omega(t),

linear, solved exactly: for ``omega = a cos(w t)`` (a
:class:`~dqlib.experiment.CosineDisturbance`) the particular solution is
``Re(c exp(i w t))`` with ``(K + i w I) c = -B_w a``, and
``e(t) = e_p(t) + exp(-K t) (e0 - e_p(0))`` with the matrix exponential from
the eigendecomposition of ``K`` (the designs' ``K`` are similar to symmetric
positive definite matrices, so diagonalisable with real eigenvalues); for any
other ``omega`` scipy's Radau with the exact Jacobian ``-K``.

*Robot model*: the joint angles are integrated, ``x_m = fkm(theta)``, the
command ``theta'_c = controller(x_m, J, x_d)`` uses the real ``N^+`` (or
``J^+``), and the disturbance enters as the joint velocity ``J^+ B omega(t)``:
the part of ``B omega`` in eq. (3) that a six-joint arm can realise (all of
``B omega`` is projected, through ``J^+``, onto the six-dimensional joint
space; ``J J^+ B omega`` is what reaches ``x_m``).  Integrated with scipy's
``solve_ivp`` (LSODA by default) with the dominant part of the Jacobian
(``-N^+ K N``) supplied analytically.
"""

from dataclasses import dataclass, field
import time

import numpy as np

from . import algebra
from ._validation import as_array, as_unit_dual_quaternion
from .error import invariant_error

__all__ = ["Trajectory", "simulate_error_model", "simulate_robot", "error_model_exact"]

#: Default tolerances of the robot model (joint angles in radians).  The
#: error ``e`` is about ``1e-3`` under the Section V disturbance, so an
#: absolute tolerance of 1e-10 rad keeps it to ~1e-7 relative; the tests
#: halve these and check the noise-to-error ratio agrees to 1e-6 relative.
ROBOT_RTOL = 1e-8
ROBOT_ATOL = 1e-10
#: Default tolerances of the error model when ``omega`` is not a cosine (Radau).
ERROR_RTOL = 1e-9
ERROR_ATOL = 1e-13


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A simulated run.

    Attributes
    ----------
    t : (T,) times;  e : (T, 8) invariant error ``vec e``;  omega : (T, m) disturbance;
    model : ``"error"`` or ``"robot"``;
    q, x : (T, n), (T, 8) joint angles and pose (robot model only, else None);
    theta_dot : (T, n) commanded joint velocity ``controller(x_m, J, x_d)``, the
        control effort (robot model only);
    u : (T, 8) the ``R^8`` input ``K e`` (error model only);
    info : dict  solver, tolerances, number of right-hand-side evaluations, wall time.
    """

    t: np.ndarray
    e: np.ndarray
    omega: np.ndarray
    model: str
    q: np.ndarray = None
    x: np.ndarray = None
    theta_dot: np.ndarray = None
    u: np.ndarray = None
    info: dict = field(default_factory=dict)


def _check_t(t_eval):
    t = as_array(t_eval, "t_eval")
    if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0):
        raise ValueError("t_eval must be a strictly increasing 1-D array with at least 2 times")
    return t


def _gain_of(K):
    K = getattr(K, "error_model_gain", getattr(K, "K", K))
    K = as_array(K, "K", ndim_min=2)
    if K.shape != (8, 8):
        raise ValueError(f"K must have shape (8, 8), got {K.shape}")
    return K


def _check_B(B, name):
    B = as_array(B, name)
    if B.ndim == 1:
        B = B[:, None]
    if B.ndim != 2 or B.shape[0] != 8:
        raise ValueError(f"{name} must have shape (8,) or (8, m), got {B.shape}")
    return B


def _omega_samples(omega, t, m):
    w = np.array([np.atleast_1d(np.asarray(omega(ti), dtype=float)) for ti in t])
    if w.shape != (t.size, m):
        raise ValueError(f"omega(t) must return an array of shape ({m},), got {w.shape[1:]}")
    return w


def error_model_exact(K, Bw, amplitude, frequency, t, e0):
    """Exact solution of ``e' = -K e - B_w a cos(w t)``, ``e(t[0]) = e0``.

    Returns
    -------
    numpy.ndarray, shape (T, 8)
    """
    n = K.shape[0]
    a = np.atleast_1d(np.asarray(amplitude, dtype=float))
    c = np.linalg.solve(K + 1j * frequency * np.eye(n), -(Bw @ a).astype(complex))
    particular = (c[None, :] * np.exp(1j * frequency * t)[:, None]).real
    lam, V = np.linalg.eig(K)
    if np.linalg.cond(V) > 1e8 or np.any(lam.real <= 0):
        from scipy.linalg import expm

        h0 = e0 - particular[0]
        hom = np.array([expm(-K * (ti - t[0])) @ h0 for ti in t])
    else:
        coeff = np.linalg.solve(V, (e0 - particular[0]).astype(complex))
        hom = (np.exp(-np.outer(t - t[0], lam)) * coeff[None, :]) @ V.T
        hom = hom.real
    return particular + hom


def simulate_error_model(K, Bw, omega, t_eval, e0=None, *, rtol=ERROR_RTOL, atol=ERROR_ATOL):
    """Error model: ``vec e' = -K vec e - B_w omega(t)`` (eq. (8) with ``N N^+ = I``).

    Parameters
    ----------
    K : array_like (8, 8), a Design, or a controller
        The ``R^8`` gain (a controller contributes its ``error_model_gain``:
        ``K`` for the H-infinity law, ``k I`` for the baseline).
    Bw : array_like, shape (8, m)
    omega : callable ``t -> (m,)``
        Exact closed form when it has ``amplitude`` and ``frequency``
        attributes (a cosine); otherwise Radau with ``rtol``, ``atol``.
    t_eval : array_like, shape (T,)
        Output times; the run starts at ``t_eval[0]``.
    e0 : array_like, shape (8,), optional
        Initial error; zero (the Definition 1 setting) by default.

    Returns
    -------
    Trajectory
        ``model = "error"``, ``u = K e``.
    """
    K = _gain_of(K)
    Bw = _check_B(Bw, "Bw")
    t = _check_t(t_eval)
    e0 = np.zeros(8) if e0 is None else as_array(e0, "e0", last_dim=8)
    if e0.shape != (8,):
        raise ValueError(f"e0 must have shape (8,), got {e0.shape}")
    if not callable(omega):
        raise ValueError("omega must be a callable t -> array of shape (m,)")
    w = _omega_samples(omega, t, Bw.shape[1])
    start = time.perf_counter()
    if hasattr(omega, "amplitude") and hasattr(omega, "frequency"):
        e = error_model_exact(K, Bw, omega.amplitude, omega.frequency, t, e0)
        info = {"method": "exact (matrix exponential + particular solution)"}
    else:
        from scipy.integrate import solve_ivp

        sol = solve_ivp(lambda ti, ei: -K @ ei - Bw @ np.atleast_1d(omega(ti)), (t[0], t[-1]), e0,
                        method="Radau", t_eval=t, jac=lambda ti, ei: -K, rtol=rtol, atol=atol)
        if not sol.success:
            raise ValueError(f"the integrator failed: {sol.message}")
        e = sol.y.T
        info = {"method": "Radau", "rtol": rtol, "atol": atol, "nfev": sol.nfev}
    info["wall_time"] = time.perf_counter() - start
    return Trajectory(t=t, e=e, omega=w, model="error", u=e @ K.T, info=info)


def simulate_robot(robot, controller, q0, x_d, B, omega, t_eval, *, method="LSODA",
                   rtol=ROBOT_RTOL, atol=ROBOT_ATOL, max_step=np.inf):
    """Robot model: the manipulator in the loop, disturbance as the joint velocity ``J^+ B omega``.

    ``q' = controller(x_m, J, x_d) + J^+ B omega(t)`` with
    ``x_m, J = robot.fkm_and_jacobian(q)``.

    Parameters
    ----------
    robot : SerialManipulator
    controller : HInfController or BaselineController (anything with ``law(x_d)``)
    q0 : array_like, shape (n,)
        Initial joint angles (``q_desired`` for zero initial error).
    x_d : array_like, shape (8,)
    B : array_like, shape (8, m)
        Disturbance matrix of eq. (3).
    omega : callable ``t -> (m,)``
    t_eval : array_like, shape (T,)
    method : {"LSODA", "Radau", "BDF"}
        ``solve_ivp`` method (all stiff-capable); the Jacobian's stiff part
        ``-N^+ K N`` is supplied analytically.  LSODA is the fastest here
        (about 0.3 s for the 10 s Section V run, Radau about 0.7 s).
    rtol, atol : float
        Integrator tolerances on ``q`` (radians).

    Returns
    -------
    Trajectory
        ``model = "robot"``; ``theta_dot`` is the controller's command (the
        control effort), ``info["theta_dot_disturbance"]`` the ``J^+ B omega``
        part.
    """
    from scipy.integrate import solve_ivp

    x_d = as_unit_dual_quaternion(x_d, "x_d")
    if x_d.shape != (8,):
        raise ValueError(f"x_d must have shape (8,), got {x_d.shape}")
    q0 = as_array(q0, "q0")
    if q0.shape != (robot.dof,):
        raise ValueError(f"q0 must have shape ({robot.dof},), got {q0.shape}")
    B = _check_B(B, "B")
    t = _check_t(t_eval)
    if not callable(omega):
        raise ValueError("omega must be a callable t -> array of shape (m,)")
    if method not in ("Radau", "LSODA", "BDF"):
        raise ValueError(f"method must be 'Radau', 'LSODA' or 'BDF' (the loop is stiff), got {method!r}")
    w = _omega_samples(omega, t, B.shape[1])
    law = controller.law(x_d)
    fkm_and_jacobian = robot.fkm_and_jacobian
    Bc = np.ascontiguousarray(B)

    def rhs(ti, q):
        x, J = fkm_and_jacobian(q)
        return law(x, J, Bc @ omega(ti))

    def jac(ti, q):
        return law.jacobian(fkm_and_jacobian(q)[1])

    start = time.perf_counter()
    sol = solve_ivp(rhs, (t[0], t[-1]), q0, method=method, t_eval=t, jac=jac, rtol=rtol, atol=atol,
                    max_step=max_step)
    wall = time.perf_counter() - start
    if not sol.success:
        raise ValueError(f"the integrator failed: {sol.message}")
    q = sol.y.T
    x, J = fkm_and_jacobian(q)
    e = invariant_error(x, x_d)
    theta_dot = law.batch(x, J)
    disturbance = np.linalg.solve(np.swapaxes(J, 1, 2) @ J, np.swapaxes(J, 1, 2) @ (w @ B.T)[:, :, None])[..., 0]
    info = {"method": method, "rtol": rtol, "atol": atol, "nfev": sol.nfev, "njev": sol.njev,
            "nlu": sol.nlu, "wall_time": wall, "theta_dot_disturbance": disturbance,
            "controller": getattr(controller, "name", None)}
    return Trajectory(t=t, e=e, omega=w, model="robot", q=q, x=x, theta_dot=theta_dot, info=info)
