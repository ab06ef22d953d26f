"""The Comau SMART SiX of Section V against the paper's printed poses and DQ Robotics' model.

Golden values: ``vec x_init`` and ``vec x_d`` are printed in Section V ("Experiments")
of Figueredo et al., ICRA 2013, to 3 decimals, right after the initial joint vector
``theta_init = [-54 36 -90 0 90 0]`` (degrees).  The paper does not print the joint
vector of ``x_d``; ``[90 0 -90 0 90 0]`` degrees is the one of DQ Robotics' 2013
example ``examples/comau_kinematic_control.m`` (``[pi/2, 0, -pi/2, 0, pi/2, 0]``).
A printed value ``v`` to 3 decimals stands for the interval ``[v - 0.0005, v + 0.0005]``.
"""

import numpy as np
import pytest

import dqlib
from dqlib import SerialManipulator
from dqlib.robots import THETA_DESIRED_DEG, THETA_INIT_DEG, X_D_PAPER, X_INIT_PAPER, comau_smart_six

EPS = np.finfo(float).eps
HALF_LAST_DIGIT = 0.0005

# DQ Robotics' MATLAB robots/ComauSmartSixRobot.m (modified DH, metres, radians).
DQ_ROBOTICS_TABLE = np.array([
    [0, -np.pi / 2, np.pi / 2, 0, 0, 0],
    [-0.45, 0, 0, -0.64707, 0, -0.095],
    [0, 0.150, 0.590, 0.13, 0, 0],
    [np.pi, np.pi / 2, np.pi, -np.pi / 2, -np.pi / 2, np.pi / 2],
])


def test_paper_values_are_the_printed_ones():
    # Section V of the paper, copied digit by digit (a typo here would make the tests below vacuous).
    np.testing.assert_array_equal(THETA_INIT_DEG, [-54, 36, -90, 0, 90, 0])
    np.testing.assert_array_equal(X_INIT_PAPER, [-0.275, -0.432, 0.847, -0.140, -0.184, -0.387, -0.197, 0.362])
    np.testing.assert_array_equal(X_D_PAPER, [0.0, 0.707, 0.707, 0.0, 0.282, -0.380, 0.380, 0.282])


def test_fkm_reproduces_the_printed_x_init():
    x_init = comau_smart_six().fkm(np.radians(THETA_INIT_DEG))
    assert np.all(np.abs(x_init - X_INIT_PAPER) <= HALF_LAST_DIGIT), x_init


def test_fkm_reproduces_the_printed_x_d():
    x_d = comau_smart_six().fkm(np.radians(THETA_DESIRED_DEG))
    assert np.all(np.abs(x_d - X_D_PAPER) <= HALF_LAST_DIGIT), x_d
    # x_d's rotation is (i + j)/sqrt(2), a half turn about the xy diagonal, exactly up to rounding
    np.testing.assert_allclose(dqlib.rotation(x_d), [0, np.sqrt(0.5), np.sqrt(0.5), 0], rtol=0, atol=64 * EPS)


def test_model_is_dq_robotics_matlab_model():
    robot = comau_smart_six()
    assert robot.convention == "modified" and robot.dof == 6
    np.testing.assert_array_equal(np.vstack([robot.theta, robot.d, robot.a, robot.alpha]), DQ_ROBOTICS_TABLE)
    np.testing.assert_array_equal(robot.joint_types, np.zeros(6))
    # effector i*k = -j (a half turn about y), base the identity
    i, k = np.eye(8)[1], np.eye(8)[3]
    np.testing.assert_array_equal(robot.effector, dqlib.mul(i, k))
    np.testing.assert_array_equal(robot.effector, -np.eye(8)[2])
    np.testing.assert_array_equal(robot.base, np.eye(8)[0])


def test_standard_dh_reading_of_the_table_does_not_reproduce_x_init():
    # DQ Robotics notes: only the modified-DH reading matches the paper.
    standard = SerialManipulator(DQ_ROBOTICS_TABLE, "standard", effector=-np.eye(8)[2])
    x = standard.fkm(np.radians(THETA_INIT_DEG))
    assert np.max(np.abs(x - X_INIT_PAPER)) > 0.01


def test_paper_poses_are_unit_to_their_printed_precision():
    # rounding 8 entries to 3 decimals moves x* x - 1 by at most ~2 * 8 * 0.0005
    for x in (X_INIT_PAPER, X_D_PAPER):
        assert dqlib.is_unit(x, tol=8e-3)
        assert not dqlib.is_unit(x)


def test_matches_dq_robotics_python_binding():
    """Optional cross-check (needs the benchmark-only ``dqrobotics`` package)."""
    dqrobotics = pytest.importorskip("dqrobotics")
    from dqrobotics.robot_modeling import DQ_SerialManipulatorMDH

    theirs = DQ_SerialManipulatorMDH(np.vstack([DQ_ROBOTICS_TABLE, np.zeros(6)]))
    theirs.set_effector(dqrobotics.i_ * dqrobotics.k_)
    ours = comau_smart_six()
    rng = np.random.default_rng(0)
    for q in rng.uniform(-np.pi, np.pi, (20, 6)):
        np.testing.assert_allclose(dqrobotics.vec8(theirs.fkm(q)), ours.fkm(q), rtol=0, atol=64 * EPS)
        np.testing.assert_allclose(theirs.pose_jacobian(q), ours.pose_jacobian(q), rtol=0, atol=256 * EPS)
