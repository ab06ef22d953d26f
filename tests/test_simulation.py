"""Closed-loop simulation: error model (exact) and robot model (LSODA)."""

import numpy as np
import pytest

from dqlib import (BaselineController, HInfController, closed_form_gain, invariant_error, l2_gain,
                   noise_to_error_ratio, section_v, simulate_error_model, simulate_robot)
from dqlib.experiment import run_error_model, run_robot_model, time_grid


@pytest.fixture(scope="module")
def setup():
    return section_v()


@pytest.fixture(scope="module")
def corollary(setup):
    return closed_form_gain(setup.Bw, setup.gamma, 2.0)


def test_exact_error_model_matches_radau(setup, corollary):
    t = np.linspace(0, 1, 2001)
    e0 = invariant_error(setup.x_init, setup.x_d)
    exact = simulate_error_model(corollary.K, setup.Bw, setup.omega, t, e0=e0)
    generic = lambda ti: setup.omega(ti)          # a plain callable: Radau with jac = -K
    radau = simulate_error_model(corollary.K, setup.Bw, generic, t, e0=e0)
    assert radau.info["method"] == "Radau"
    # Radau rtol 1e-9 / atol 1e-13 on e ~ 1e-3
    assert np.allclose(exact.e, radau.e, rtol=0, atol=1e-9)
    # the exact solution satisfies the ODE: central differences on the grid
    de = np.gradient(exact.e, t, axis=0)[1:-1]
    rhs = (-exact.e @ corollary.K.T - exact.omega @ setup.Bw.T)[1:-1]
    assert np.allclose(de[200:], rhs[200:], rtol=0, atol=1e-5)


def test_error_model_of_the_baseline_is_kI(setup):
    t = time_grid(1.0, 1e-3)
    a = simulate_error_model(BaselineController(500.0), setup.Bw, setup.omega, t)
    b = simulate_error_model(500.0 * np.eye(8), setup.Bw, setup.omega, t)
    assert np.array_equal(a.e, b.e)


def test_zero_initial_error_ratio_below_gamma_both_models(setup, corollary):
    err = run_error_model(corollary)
    rob = run_robot_model(corollary, zero_initial_error=True)
    r_err = noise_to_error_ratio(err.t, err.e, err.omega)
    r_rob = noise_to_error_ratio(rob.t, rob.e, rob.omega)
    assert r_err <= setup.gamma and l2_gain(err.t, err.e, err.omega) <= setup.gamma
    # at alpha = 2 the robot model's ratio is larger but still below gamma
    assert r_err < r_rob <= setup.gamma
    assert np.allclose(rob.q[0], setup.q_desired) and np.allclose(rob.e[0], 0, atol=1e-15)


def test_robot_model_converges_from_x_init(setup, corollary):
    for controller in (HInfController(corollary), BaselineController(2000.0)):
        rob = simulate_robot(setup.robot, controller, setup.q_init, setup.x_d, setup.B, setup.omega,
                             time_grid(2.0, 1e-3))
        assert np.linalg.norm(rob.e[0]) > 0.5
        assert np.linalg.norm(rob.e[-1]) < 5e-3        # disturbance-driven residual only
        assert rob.theta_dot.shape == (rob.t.size, 6)
        # the stored command is the controller's own call at the stored states
        i = rob.t.size // 2
        x, J = setup.robot.fkm_and_jacobian(rob.q[i])
        assert np.allclose(rob.theta_dot[i], controller(x, J, setup.x_d), rtol=1e-8)


def test_robot_model_tolerances_halved_agree(setup, corollary):
    """Halving rtol and atol changes the ratio by less than 1e-6 relative (tolerances in simulation.py)."""
    a = run_robot_model(corollary, zero_initial_error=True, t1=4.0)
    b = run_robot_model(corollary, zero_initial_error=True, t1=4.0, rtol=0.5e-8, atol=0.5e-10)
    ra, rb = (noise_to_error_ratio(tr.t, tr.e, tr.omega) for tr in (a, b))
    assert abs(ra - rb) <= 1e-6 * rb
    assert np.allclose(a.q, b.q, rtol=0, atol=1e-8)
    c = run_robot_model(corollary, zero_initial_error=True, t1=4.0, method="Radau")
    assert abs(noise_to_error_ratio(c.t, c.e, c.omega) - rb) <= 1e-6 * rb


def test_robot_model_speed(setup, corollary):
    """The 10 s Section V run from x_init: target <= 1 s (about 0.3 s measured); generous bound for CI."""
    rob = run_robot_model(corollary)
    assert rob.info["wall_time"] < 3.0


def test_bad_inputs(setup, corollary):
    t = time_grid(0.1)
    c = HInfController(corollary)
    with pytest.raises(ValueError, match="t_eval"):
        simulate_error_model(corollary.K, setup.Bw, setup.omega, t[::-1])
    with pytest.raises(ValueError, match="K"):
        simulate_error_model(np.eye(7), setup.Bw, setup.omega, t)
    with pytest.raises(ValueError, match="omega"):
        simulate_error_model(corollary.K, setup.Bw, lambda ti: np.ones(2), t)
    with pytest.raises(ValueError, match="q0"):
        simulate_robot(setup.robot, c, np.zeros(5), setup.x_d, setup.B, setup.omega, t)
    with pytest.raises(ValueError, match="method"):
        simulate_robot(setup.robot, c, setup.q_init, setup.x_d, setup.B, setup.omega, t, method="RK45")
    with pytest.raises(ValueError, match="unit"):
        simulate_robot(setup.robot, c, setup.q_init, 2 * setup.x_d, setup.B, setup.omega, t)


def test_a_redundant_arm_is_not_taken_for_a_singular_one():
    # J of a 7-joint arm has rank 6 everywhere (the pose's tangent space is 6-dimensional): the start check
    # and the disturbance's J^+ B omega must accept it (the KUKA LWR4 of DQ Robotics has 7 joints).
    import dqlib
    from arms import seven_joint_case

    arm, q_d, x_d, B, controller = seven_joint_case()
    t = np.concatenate([[0.0], np.geomspace(1e-5, 0.2, 60)])
    run = dqlib.simulate_robot(arm, controller, q_d + 0.2, x_d, B, dqlib.section_v().omega, t)
    assert np.all(np.isfinite(run.info["theta_dot_disturbance"]))
    assert np.linalg.norm(run.e[-1]) < 1e-2 * np.linalg.norm(run.e[0])
