"""Robot models used in the paper's experiment (Section V)."""

import numpy as np

from .kinematics import SerialManipulator

__all__ = ["comau_smart_six", "THETA_INIT_DEG", "THETA_DESIRED_DEG", "X_INIT_PAPER", "X_D_PAPER"]

#: Initial joint angles of Section V, in degrees, as printed in the paper.
THETA_INIT_DEG = np.array([-54.0, 36.0, -90.0, 0.0, 90.0, 0.0])

#: Desired joint angles, in degrees.  The paper prints only the pose ``x_d``;
#: these angles are those of DQ Robotics' 2013 Comau example
#: (``examples/comau_kinematic_control.m``), and they reproduce ``x_d``.
THETA_DESIRED_DEG = np.array([90.0, 0.0, -90.0, 0.0, 90.0, 0.0])

#: ``vec x_init`` as printed in Section V of the paper (3 decimals).
X_INIT_PAPER = np.array([-0.275, -0.432, 0.847, -0.140, -0.184, -0.387, -0.197, 0.362])

#: ``vec x_d`` as printed in Section V of the paper (3 decimals).
X_D_PAPER = np.array([0.0, 0.707, 0.707, 0.0, 0.282, -0.380, 0.380, 0.282])


def comau_smart_six():
    """The Comau SMART SiX six-joint arm of Section V.

    Modified Denavit--Hartenberg parameters, metres and radians, and an
    end-effector frame ``i k`` (= ``-j``, a half turn about ``y``), as in DQ
    Robotics' MATLAB model ``robots/ComauSmartSixRobot.m``::

        theta  [0, -pi/2, pi/2, 0, 0, 0]
        d      [-0.45, 0, 0, -0.64707, 0, -0.095]
        a      [0, 0.150, 0.590, 0.13, 0, 0]
        alpha  [pi, pi/2, pi, -pi/2, -pi/2, pi/2]

    Returns
    -------
    SerialManipulator
    """
    pi = np.pi
    dh = [
        [0.0, -pi / 2, pi / 2, 0.0, 0.0, 0.0],
        [-0.45, 0.0, 0.0, -0.64707, 0.0, -0.095],
        [0.0, 0.150, 0.590, 0.13, 0.0, 0.0],
        [pi, pi / 2, pi, -pi / 2, -pi / 2, pi / 2],
    ]
    effector = np.array([0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # i k = -j
    return SerialManipulator(dh, convention="modified", effector=effector, name="Comau SMART SiX")
