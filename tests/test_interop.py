"""dqlib.interop: DQ Robotics robots driving dqlib's designs and simulator.

The adapter is tested on dqlib's own robots dressed in DQ Robotics' interface (always), and on DQ Robotics'
KUKA LWR4 and Franka Panda models where ``dqrobotics`` is importable (skipped otherwise; it is not a requirement
of the book: the benchmark environment has it).
"""

import importlib.util

import numpy as np
import pytest

import dqlib
from dqlib import experiment, interop
from dqlib.kinematics import PRISMATIC, REVOLUTE

HAVE_DQROBOTICS = importlib.util.find_spec("dqrobotics") is not None
needs_dqrobotics = pytest.mark.skipif(not HAVE_DQROBOTICS, reason="dqrobotics is not installed (optional)")


def standard_arm():
    rng = np.random.default_rng(5)
    return dqlib.SerialManipulator([[0.1, 0.0, 0.3, 0.0], [0.3, 0.2, 0.0, 0.1], [0.0, 0.4, 0.25, 0.0],
                                    [np.pi / 2, 0.0, -np.pi / 2, 0.3], [REVOLUTE, PRISMATIC, REVOLUTE, REVOLUTE]],
                                   base=dqlib.random_unit(rng), effector=dqlib.random_unit(rng))


@pytest.mark.parametrize("robot", [dqlib.comau_smart_six(), standard_arm()], ids=["comau-mdh", "standard-dh"])
def test_adapter_and_rebuilt_robot_match_the_original(robot):
    styled = interop.DQRoboticsStyle(robot)
    arm, rebuilt = interop.DQRoboticsArm(styled), interop.to_serial_manipulator(styled)
    q = np.random.default_rng(1).uniform(-1.0, 1.0, (3, 4, robot.dof))
    x, J = robot.fkm_and_jacobian(q)
    for other in (arm, rebuilt):
        xo, Jo = other.fkm_and_jacobian(q)
        assert xo.shape == (3, 4, 8) and Jo.shape == (3, 4, 8, robot.dof)
        assert np.allclose(xo, x, rtol=0, atol=1e-14) and np.allclose(Jo, J, rtol=0, atol=1e-14)
    assert arm.dof == rebuilt.dof == robot.dof and rebuilt.convention == robot.convention
    assert np.array_equal(rebuilt.joint_types, robot.joint_types)


def test_the_simulator_runs_through_the_adapter():
    s = dqlib.section_v()
    controller = dqlib.HInfController(dqlib.closed_form_gain(s.Bw, s.gamma, experiment.ALPHA))
    t = np.linspace(0.0, 0.5, 51)
    native = dqlib.simulate_robot(s.robot, controller, s.q_init, s.x_d, s.B, s.omega, t)
    adapted = dqlib.simulate_robot(interop.DQRoboticsArm(interop.DQRoboticsStyle(s.robot)), controller, s.q_init,
                                   s.x_d, s.B, s.omega, t)
    assert np.abs(adapted.q - native.q).max() < 1e-9
    assert np.abs(adapted.e - native.e).max() < 1e-9


def test_bad_input_is_refused():
    with pytest.raises(TypeError, match="pose_jacobian"):
        interop.DQRoboticsArm(object())
    with pytest.raises(TypeError, match="get_thetas"):
        interop.to_serial_manipulator(object())
    with pytest.raises(TypeError, match="SerialManipulator"):
        interop.DQRoboticsStyle("comau")
    arm = interop.DQRoboticsArm(interop.DQRoboticsStyle(dqlib.comau_smart_six()))
    with pytest.raises(ValueError, match=r"shape \(\.\.\., 6\)"):
        arm.fkm(np.zeros(7))


@needs_dqrobotics
@pytest.mark.parametrize("model", ["KukaLw4Robot", "FrankaEmikaPandaRobot"])
def test_dqrobotics_models_through_the_adapter(model):
    import dqrobotics.robots as dqr

    native = getattr(dqr, model).kinematics()
    arm, rebuilt = interop.DQRoboticsArm(native), interop.to_serial_manipulator(native)
    q = np.random.default_rng(2013).uniform(-1.5, 1.5, (20, arm.dof))
    x_native = np.array([native.fkm(qi).vec8() for qi in q])
    J_native = np.array([native.pose_jacobian(qi) for qi in q])
    for other in (arm, rebuilt):
        assert np.allclose(other.fkm(q), x_native, rtol=0, atol=1e-12)
        assert np.allclose(other.pose_jacobian(q), J_native, rtol=0, atol=1e-12)
    assert arm.dof == 7 and rebuilt.convention == ("modified" if type(native).__name__.endswith("MDH") else "standard")


@needs_dqrobotics
def test_dqrobotics_kuka_closed_loop_converges():
    import dqrobotics.robots as dqr

    arm = interop.DQRoboticsArm(dqr.KukaLw4Robot.kinematics())
    q_d = np.array([0.3, 0.6, -0.2, -1.2, 0.1, 0.8, 0.0])
    x_d, B = arm.fkm(q_d), np.ones((8, 1))
    gain = dqlib.closed_form_gain(dqlib.disturbance_gain(x_d, B), 0.002, experiment.ALPHA)
    t = np.concatenate([[0.0], np.geomspace(1e-5, 1.0, 200)])
    run = dqlib.simulate_robot(arm, dqlib.HInfController(gain), q_d + 0.2, x_d, B, dqlib.section_v().omega, t)
    assert np.linalg.norm(run.e[-1]) < 1e-2 * np.linalg.norm(run.e[0])
