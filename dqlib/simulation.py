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

*Robot model* (the reference path; :mod:`dqlib.closedloop` has the compiled one):
the joint angles are integrated, ``x_m = fkm(theta)``, the command
``theta'_c = controller(x_m, J, x_d)`` uses the real ``N^+`` (or ``J^+``; the
compiled law of :mod:`dqlib._control_kernels`), and by default the
disturbance enters as the joint velocity ``J^+ B omega(t)``: the part of
``B omega`` in eq. (3) that a six-joint arm can realise (``injection=``
offers the other choices, see :mod:`dqlib.closedloop`).  Integrated with
scipy's ``solve_ivp`` (LSODA by default) with the dominant part of the
Jacobian (``-N^+ K N``) supplied analytically.
"""

from dataclasses import dataclass, field
import time

import numpy as np

from . import algebra
from ._validation import as_array, as_unit_dual_quaternion
from ._control_kernels import law_jacobian, law_one
from .controllers import as_controller, hinf_T
from .error import invariant_error

__all__ = ["Trajectory", "simulate_error_model", "simulate_robot", "error_model_exact", "check_singular_start"]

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


def _check_B(B, name):
    B = as_array(B, name)
    if B.ndim == 1:
        B = B[:, None]
    if B.ndim != 2 or B.shape[0] != 8:
        raise ValueError(f"{name} must have shape (8,) or (8, m), got {B.shape}")
    return B


def _omega_samples(omega, t, m):
    if not callable(omega):
        raise ValueError(f"omega must be a callable t -> array of shape ({m},), got {type(omega).__name__}")
    rows = []
    for ti in t:
        value = omega(ti)
        try:
            row = np.atleast_1d(np.asarray(value, dtype=float))
        except (TypeError, ValueError):
            raise ValueError(f"omega(t) must return an array of shape ({m},), got {value!r} at t = {ti:g}") from None
        if row.shape != (m,):
            raise ValueError(f"omega(t) must return an array of shape ({m},), got shape {row.shape} at t = {ti:g}")
        if not np.all(np.isfinite(row)):
            raise ValueError(f"omega(t) returned a non-finite value {row} at t = {ti:g}")
        rows.append(row)
    return np.array(rows)


def check_singular_start(robot, q0, T, name="q0"):
    """Raise ``ValueError`` if ``J(q0)`` or ``N = T J(q0)`` is rank deficient (a singular start).

    Parameters
    ----------
    robot : SerialManipulator
    q0 : array_like, shape (n,)
        The initial joint angles.
    T : array_like, shape (8, 8)
        The law's ``T`` (``N = T J``).
    name : str
        The argument's name in the message.
    """
    J = robot.pose_jacobian(q0)
    # A unit dual quaternion's velocity lies in a 6-dimensional tangent space (x' x* is pure), so J has
    # rank at most 6: full rank is min(n, 6), and a redundant arm (n > 6) is not singular for having rank 6.
    full = min(J.shape[1], 6)
    for mat, what in ((J, "the pose Jacobian J"), (T @ J, "the error Jacobian N = T J")):
        sv = np.linalg.svd(mat, compute_uv=False)
        rank = int(np.sum(sv > sv[0] * max(mat.shape) * np.finfo(float).eps)) if sv[0] > 0 else 0
        if rank < full:
            raise ValueError(f"{name} is a singular configuration: {what} has rank {rank} < {full} "
                             f"(smallest singular value {sv[-1]:.3g}); start away from the singularity")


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
    K = as_controller(K).error_model_gain
    Bw = _check_B(Bw, "Bw")
    t = _check_t(t_eval)
    e0 = np.zeros(8) if e0 is None else as_array(e0, "e0", last_dim=8)
    if e0.shape != (8,):
        raise ValueError(f"e0 must have shape (8,), got {e0.shape}")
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


INJECTIONS = ("J+B", "N+Bw", "twist-base", "twist-tool", "joint")


def _injection_matrices(injection, x, J, x_d, b):
    """``(A, v)`` with ``theta'_w = A^+ v`` (plain NumPy; broadcasts over leading axes)."""
    if injection == "J+B":
        return J, b
    if injection == "N+Bw":
        T = hinf_T(x_d)
        return T @ J, b @ T.T
    if injection == "twist-base":
        return J, 0.5 * algebra._mul(np.broadcast_to(b, x.shape), x)
    if injection == "twist-tool":
        return J, 0.5 * algebra._mul(x, np.broadcast_to(b, x.shape))
    raise ValueError(f"injection must be one of {INJECTIONS}, got {injection!r}")


def _disturbance_velocity(injection, x, J, x_d, b):
    if injection == "joint":
        return np.array(b, dtype=float)
    A, v = _injection_matrices(injection, x, J, x_d, b)
    if A.shape[-1] > 6:    # a redundant arm: A (rank <= 6) never has full column rank, so the SVD
        return (np.linalg.pinv(A) @ v[..., None])[..., 0]
    At = np.swapaxes(A, -1, -2)
    try:   # A^+ v by the normal equations (A has full column rank away from singularities)
        return np.linalg.solve(At @ A, (At @ v[..., None]))[..., 0]
    except np.linalg.LinAlgError:
        return (np.linalg.pinv(A) @ v[..., None])[..., 0]


def simulate_robot(robot, controller, q0, x_d, B, omega, t_eval, *, injection="J+B", model_robot=None,
                   method="LSODA", rtol=ROBOT_RTOL, atol=ROBOT_ATOL, max_step=np.inf):
    """Robot model: the manipulator in the loop (the reference path, scipy's ``solve_ivp``).

    ``q' = controller(x_c, J_c, x_d) + theta'_w(q, t)`` with ``x_c, J_c`` from
    the controller's kinematic model (``model_robot``, by default ``robot``)
    and the disturbance ``theta'_w`` injected as ``injection`` says (see
    :mod:`dqlib.closedloop`; the default ``"J+B"`` is ``J^+ B omega(t)``).

    Parameters
    ----------
    robot : SerialManipulator
        The true arm.
    controller : KinematicController, Design or (8, 8) gain
        Read with :func:`~dqlib.controllers.as_controller`.
    q0 : array_like, shape (n,)
        Initial joint angles (``q_desired`` for zero initial error); not a singular configuration.
    x_d : array_like, shape (8,)
    B : array_like, shape (8,) or (8, m); (n, m) for ``injection="joint"``
        Disturbance matrix of eq. (3).
    omega : callable ``t -> (m,)``
    t_eval : array_like, shape (T,)
    injection : {"J+B", "N+Bw", "twist-base", "twist-tool", "joint"}
    model_robot : SerialManipulator, optional
        The controller's kinematic model when it differs from ``robot``.
    method : {"LSODA", "Radau", "BDF"}
        ``solve_ivp`` method (all stiff-capable); the Jacobian's stiff part
        ``-N^+ K N`` is supplied analytically.
    rtol, atol : float
        Integrator tolerances on ``q`` (radians).
    max_step : float

    Returns
    -------
    Trajectory
        ``model = "robot"``; ``theta_dot`` is the controller's command (the
        control effort), ``info["theta_dot_disturbance"]`` the injected part.

    Raises
    ------
    ValueError
        On bad shapes, a singular ``q0``, an ``omega`` returning a wrong shape or
        a non-finite value, or an integrator failure.
    """
    from scipy.integrate import solve_ivp

    controller = as_controller(controller)
    x_d = as_unit_dual_quaternion(x_d, "x_d")
    if x_d.shape != (8,):
        raise ValueError(f"x_d must have shape (8,), got {x_d.shape}")
    q0 = as_array(q0, "q0")
    if q0.shape != (robot.dof,):
        raise ValueError(f"q0 must have shape ({robot.dof},), got {q0.shape}")
    if injection not in INJECTIONS:
        raise ValueError(f"injection must be one of {INJECTIONS}, got {injection!r}")
    rows = robot.dof if injection == "joint" else 8
    B = as_array(B, "B")
    B = B[:, None] if B.ndim == 1 else B
    if B.ndim != 2 or B.shape[0] != rows:
        raise ValueError(f"B must have shape ({rows},) or ({rows}, m) for injection={injection!r}, got {B.shape}")
    t = _check_t(t_eval)
    if method not in ("Radau", "LSODA", "BDF"):
        raise ValueError(f"method must be 'Radau', 'LSODA' or 'BDF' (the loop is stiff), got {method!r}")
    w = _omega_samples(omega, t, B.shape[1])
    model = robot if model_robot is None else model_robot
    if model.dof != robot.dof:
        raise ValueError(f"model_robot must have the robot's {robot.dof} joints, got {model.dof}")
    T, K = controller.law_matrices(x_d)
    check_singular_start(model, q0, T, name="q0")
    Bc = np.ascontiguousarray(B)
    same = model_robot is None

    def rhs(ti, q):
        x, J = robot.fkm_and_jacobian(q)
        xc, Jc = (x, J) if same else model.fkm_and_jacobian(q)
        value = omega(ti)
        return law_one(xc, Jc, x_d, T, K)[0] + _disturbance_velocity(injection, x, J, x_d, Bc @ value)

    def jac(ti, q):
        J = robot.pose_jacobian(q)
        return law_jacobian(J if same else model.pose_jacobian(q), J, T, K)

    start = time.perf_counter()
    sol = solve_ivp(rhs, (t[0], t[-1]), q0, method=method, t_eval=t, jac=jac, rtol=rtol, atol=atol,
                    max_step=max_step)
    wall = time.perf_counter() - start
    if not sol.success or sol.y.shape[1] != t.size:
        raise ValueError(f"the integrator {method} failed: {sol.message}; try looser tolerances "
                         f"(rtol={rtol:g}, atol={atol:g}), another method, or check for a singular configuration")
    q = np.ascontiguousarray(sol.y.T)
    x, J = robot.fkm_and_jacobian(q)
    xc, Jc = (x, J) if same else model.fkm_and_jacobian(q)
    e = invariant_error(x, x_d)
    theta_dot = controller.compute_many(xc, Jc, x_d)
    disturbance = _disturbance_velocity(injection, x, J, x_d, w @ B.T)
    info = {"method": method, "rtol": rtol, "atol": atol, "nfev": sol.nfev, "njev": sol.njev,
            "nlu": sol.nlu, "wall_time": wall, "theta_dot_disturbance": disturbance,
            "controller": getattr(controller, "name", None), "injection": injection}
    return Trajectory(t=t, e=e, omega=w, model="robot", q=q, x=x, theta_dot=theta_dot, info=info)
