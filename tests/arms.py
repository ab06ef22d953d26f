"""Test arms shared by several test modules."""

import numpy as np

import dqlib
from dqlib import HInfController, closed_form_gain


def seven_joint_case():
    """A 7-joint arm (J^T J singular everywhere: rank 6), a target, B and Corollary 1's controller at gamma 0.002.

    Returns
    -------
    arm, q_d, x_d, B, controller
    """
    pi = np.pi
    dh = [[0.0] * 7, [0.31, 0, 0.4, 0, 0.39, 0, 0.078], [0.0] * 7, [pi / 2, -pi / 2, -pi / 2, pi / 2, pi / 2, -pi / 2, 0]]
    arm = dqlib.SerialManipulator(dh, name="seven joints")
    q_d = np.array([0.3, 0.6, -0.2, -1.2, 0.1, 0.8, 0.0])
    x_d, B = arm.fkm(q_d), np.ones((8, 1))
    gain = closed_form_gain(dqlib.disturbance_gain(x_d, B), 0.002, 2.37)
    return arm, q_d, x_d, B, HInfController(gain)
