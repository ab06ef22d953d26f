"""The experiment of Section V, defined once.

The Comau SMART SiX goes from ``theta_init`` to the pose ``x_d`` while the
disturbance ``omega(t) = 1.1 cos(5 t)`` acts through ``B``, with the
attenuation level ``gamma = 0.002``.

The paper prints ``B = [1 1 1 1 1 1 1]^T``: seven entries, but ``B`` maps the
scalar disturbance into ``R^8`` (eq. (3)), so it must have eight.  We read it
as eight ones, as the authors' 2013 C++ example did.
"""

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .error import disturbance_gain
from .kinematics import SerialManipulator
from .robots import THETA_DESIRED_DEG, THETA_INIT_DEG, comau_smart_six

__all__ = ["SectionV", "section_v", "CosineDisturbance", "time_grid", "run_error_model", "run_robot_model",
           "GAMMA", "ALPHA", "DISTURBANCE_AMPLITUDE", "DISTURBANCE_FREQUENCY"]

GAMMA = 0.002

#: The paper never states alpha (eq. (14) holds "for any alpha > 1").  The book
#: uses 2.37: the robot-model run of Section V from zero initial error gives
#: the paper's noise-to-error ratio 0.0013 at alpha = 2.371 (the root is found
#: and compared with this value on the attenuation page).  The error model
#: would need alpha = 1.3515; the authors' 2013 C++ example used 2.
ALPHA = 2.37
DISTURBANCE_AMPLITUDE = 1.1
DISTURBANCE_FREQUENCY = 5.0


@dataclass(frozen=True)
class CosineDisturbance:
    """``omega(t) = amplitude cos(frequency t)`` as a callable ``t -> (1,)`` array."""

    amplitude: float
    frequency: float

    def __call__(self, t):
        return np.array([self.amplitude * np.cos(self.frequency * t)])


@dataclass(frozen=True, eq=False)
class SectionV:
    """The Section V setup.  See :func:`section_v`."""

    robot: SerialManipulator
    q_init: np.ndarray
    q_desired: np.ndarray
    x_init: np.ndarray
    x_d: np.ndarray
    B: np.ndarray
    Bw: np.ndarray
    gamma: float
    omega: Callable
    disturbance_amplitude: float
    disturbance_frequency: float


def section_v():
    """The experiment of Section V.

    Returns
    -------
    SectionV
        ``robot`` (:func:`~dqlib.robots.comau_smart_six`), ``q_init`` and
        ``q_desired`` (radians), ``x_init = fkm(q_init)`` and
        ``x_d = fkm(q_desired)``, ``B`` (8 x 1 ones; the paper's seven-entry
        ``B`` is a typo), ``Bw = H-(x_d) C8 B`` (eq. (8)), ``gamma = 0.002``,
        ``omega`` (``t -> array([1.1 cos 5t])``), ``disturbance_amplitude``
        1.1 and ``disturbance_frequency`` 5.0 rad/s.
    """
    robot = comau_smart_six()
    q_init = np.deg2rad(THETA_INIT_DEG)
    q_desired = np.deg2rad(THETA_DESIRED_DEG)
    x_init = robot.fkm(q_init)
    x_d = robot.fkm(q_desired)
    B = np.ones((8, 1))
    return SectionV(
        robot=robot, q_init=q_init, q_desired=q_desired, x_init=x_init, x_d=x_d, B=B,
        Bw=disturbance_gain(x_d, B), gamma=GAMMA,
        omega=CosineDisturbance(DISTURBANCE_AMPLITUDE, DISTURBANCE_FREQUENCY),
        disturbance_amplitude=DISTURBANCE_AMPLITUDE, disturbance_frequency=DISTURBANCE_FREQUENCY,
    )


def time_grid(t1=10.0, dt=1e-3):
    """Output times ``0, dt, ..., t1`` (the paper's runs last ``t_1 = 10 s``)."""
    return np.linspace(0.0, t1, int(round(t1 / dt)) + 1)


def run_error_model(controller, *, zero_initial_error=True, t1=10.0, dt=1e-3, setup=None):
    """Section V in the error model: ``e' = -K e - B_w omega`` from ``e = 0`` or from ``e(x_init)``.

    ``controller`` is an HInfController, a BaselineController or a Design.
    """
    from .simulation import simulate_error_model

    s = section_v() if setup is None else setup
    e0 = None if zero_initial_error else _initial_error(controller, s)
    return simulate_error_model(controller, s.Bw, s.omega, time_grid(t1, dt), e0=e0)


def _initial_error(controller, s):
    from .error import invariant_error

    # the error model of either law is written in the invariant error vec e
    # (for the baseline, vec e = H-(x_d) C8 vec(x_d - x_m) is a fixed linear map of its error)
    return invariant_error(s.x_init, s.x_d)


def run_robot_model(controller, *, zero_initial_error=False, t1=10.0, dt=1e-3, setup=None, **kwargs):
    """Section V in the robot model: the Comau from ``q_init`` (or ``q_desired``) to ``x_d``.

    ``controller`` is an HInfController, a BaselineController or a Design
    (wrapped in an HInfController).  Extra keyword arguments go to
    :func:`~dqlib.simulation.simulate_robot`.  This is the function to time
    for the "10 s run in at most 1 s" target.
    """
    from .controllers import HInfController
    from .simulation import simulate_robot

    s = section_v() if setup is None else setup
    if not hasattr(controller, "law"):
        controller = HInfController(controller)
    q0 = s.q_desired if zero_initial_error else s.q_init
    return simulate_robot(s.robot, controller, q0, s.x_d, s.B, s.omega, time_grid(t1, dt), **kwargs)
