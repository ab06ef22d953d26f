"""The controller protocol: the compiled law against a plain-NumPy reference (the only other copy)."""

import numpy as np
import pytest

from dqlib import BaselineController, HInfController, algebra, closed_form_gain, error_jacobian, \
    invariant_error, section_v
from dqlib._control_kernels import law_jacobian
from dqlib.controllers import KinematicController, as_controller
from dqlib.simulation import simulate_error_model


def reference_law(T, K, x_m, J, x_d):
    """theta' = pinv(T J) K T (x_d - x_m) with NumPy's SVD pseudo-inverse."""
    return np.linalg.pinv(T @ J) @ (K @ (T @ (x_d - x_m)))


@pytest.fixture(scope="module")
def setup():
    return section_v()


def test_hinf_law_is_pinv_N_K_e(setup):
    s = setup
    d = closed_form_gain(s.Bw, s.gamma, 2.0)
    c = HInfController(d)
    x, J = s.robot.fkm_and_jacobian(s.q_init)
    expected = np.linalg.pinv(error_jacobian(s.x_d, J)) @ d.K @ invariant_error(x, s.x_d)
    assert np.allclose(c(x, J, s.x_d), expected, rtol=1e-9, atol=0)
    assert np.array_equal(c.compute_setpoint_control_signal(x, J, s.x_d), c(x, J, s.x_d))
    T, K = c.law_matrices(s.x_d)
    assert np.allclose(T, algebra.haminus8(s.x_d) @ algebra.C8()) and np.array_equal(K, d.K)
    assert np.allclose(c(x, J, s.x_d), reference_law(T, K, x, J, s.x_d), rtol=1e-9)
    assert c.name == "Corollary 1"
    assert isinstance(c, KinematicController)


def test_baseline_is_pinv_J_k_difference(setup):
    s = setup
    c = BaselineController(3.0)
    x, J = s.robot.fkm_and_jacobian(s.q_init)
    expected = np.linalg.pinv(J) @ (3.0 * (s.x_d - x))
    assert np.allclose(c(x, J, s.x_d), expected, rtol=1e-9)
    assert np.allclose(c.error(x, s.x_d), s.x_d - x)
    assert np.allclose(c.error_model_gain, 3.0 * np.eye(8))


def test_batch_form_equals_the_per_step_call(setup):
    s = setup
    c = HInfController(closed_form_gain(s.Bw, s.gamma, 2.0))
    q = s.q_init + np.linspace(0, 0.5, 5)[:, None]
    x, J = s.robot.fkm_and_jacobian(q)
    many = c.compute_many(x, J, s.x_d)
    for i in range(5):
        assert np.array_equal(many[i], c(x[i], J[i], s.x_d))


def test_hinf_controller_copies_K(setup):
    K = np.eye(8)
    c = HInfController(K)
    K[0, 0] = 99.0
    assert c.K[0, 0] == 1.0
    with pytest.raises(ValueError):
        c.K[0, 0] = 2.0          # read-only


def test_as_controller_is_the_one_decision(setup):
    s = setup
    d = closed_form_gain(s.Bw, s.gamma, 2.0)
    b = BaselineController(5.0)
    assert as_controller(b) is b
    assert np.array_equal(as_controller(d).K, d.K)
    assert np.array_equal(as_controller(d.K).K, d.K)
    with pytest.raises(TypeError, match="BaselineController"):
        as_controller(5.0)
    with pytest.raises(ValueError, match="K must have shape"):
        as_controller(np.eye(7))
    # every helper reads controllers the same way: the error model of the baseline is k I
    t = np.linspace(0, 0.1, 11)
    a = simulate_error_model(b, s.Bw, s.omega, t)
    m = simulate_error_model(5.0 * np.eye(8), s.Bw, s.omega, t)
    assert np.array_equal(a.e, m.e)


def test_law_jacobian_is_the_stiff_part_of_the_finite_difference_jacobian(setup):
    """d theta'/dq = -N^+ K N + O(||K|| ||e||) terms (d N^+ / dq K e): small near the target."""
    s = setup
    c = HInfController(closed_form_gain(s.Bw, s.gamma, 2.0))
    T, K = c.law_matrices(s.x_d)
    q = s.q_desired + 1e-3   # neglected terms scale with ||e|| ~ 1e-3
    f = lambda q: c(*s.robot.fkm_and_jacobian(q), s.x_d)
    h = 1e-7
    fd = np.column_stack([(f(q + h * ei) - f(q - h * ei)) / (2 * h) for ei in np.eye(6)])
    J = s.robot.pose_jacobian(q)
    analytic = law_jacobian(J, J, T, K)
    assert np.linalg.norm(fd - analytic) <= 1e-2 * np.linalg.norm(analytic)


def test_singular_jacobian_falls_back_to_svd(setup):
    s = setup
    c = HInfController(np.eye(8))
    x, J = s.robot.fkm_and_jacobian(s.q_init)
    J = J.copy()
    J[:, 5] = J[:, 4]   # rank deficient
    T, K = c.law_matrices(s.x_d)
    assert np.allclose(c(x, J, s.x_d), reference_law(T, K, x, J, s.x_d), rtol=1e-9, atol=1e-12)


def test_bad_inputs(setup):
    with pytest.raises(ValueError, match="K"):
        HInfController(np.eye(7))
    with pytest.raises(ValueError, match="k"):
        BaselineController(0.0)
    c = HInfController(np.eye(8))
    with pytest.raises(ValueError, match="J"):
        c(setup.x_init, np.ones((7, 6)), setup.x_d)
    with pytest.raises(ValueError, match="unit"):
        c(setup.x_init, np.ones((8, 6)), 2 * setup.x_d)
