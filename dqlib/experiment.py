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

__all__ = ["SectionV", "section_v", "GAMMA", "DISTURBANCE_AMPLITUDE", "DISTURBANCE_FREQUENCY"]

GAMMA = 0.002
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
