"""The H-infinity law and the baseline [11]."""

import numpy as np
import pytest

from dqlib import BaselineController, HInfController, algebra, closed_form_gain, error_jacobian, \
    invariant_error, section_v


@pytest.fixture(scope="module")
def setup():
    return section_v()


def test_hinf_law_is_pinv_N_K_e(setup):
    s = setup
    d = closed_form_gain(s.Bw, s.gamma, 2.0)
    c = HInfController(d)
    x, J = s.robot.fkm_and_jacobian(s.q_init)
    expected = np.linalg.pinv(error_jacobian(s.x_d, J)) @ d.K @ invariant_error(x, s.x_d)
    assert np.allclose(c(x, J, s.x_d), expected, rtol=1e-12, atol=0)
    # the numba normal-equations path agrees with the SVD
    assert np.allclose(c.law(s.x_d)(x, J), expected, rtol=1e-9, atol=0)
    assert c.name == "Corollary 1"


def test_baseline_is_pinv_J_k_difference(setup):
    s = setup
    c = BaselineController(3.0)
    x, J = s.robot.fkm_and_jacobian(s.q_init)
    expected = np.linalg.pinv(J) @ (3.0 * (s.x_d - x))
    assert np.allclose(c(x, J, s.x_d), expected, rtol=1e-12)
    assert np.allclose(c.law(s.x_d)(x, J), expected, rtol=1e-9)
    assert np.allclose(c.error(x, s.x_d), s.x_d - x)
    assert np.allclose(c.error_model_gain, 3.0 * np.eye(8))


def test_law_jacobian_is_the_stiff_part_of_the_finite_difference_jacobian(setup):
    """d theta'/dq = -N^+ K N + O(||K|| ||e||) terms (d N^+ / dq K e): small near the target."""
    s = setup
    c = HInfController(closed_form_gain(s.Bw, s.gamma, 2.0))
    law = c.law(s.x_d)
    q = s.q_desired + 1e-3   # neglected terms scale with ||e|| ~ 1e-3
    f = lambda q: law(*s.robot.fkm_and_jacobian(q))
    h = 1e-7
    fd = np.column_stack([(f(q + h * ei) - f(q - h * ei)) / (2 * h) for ei in np.eye(6)])
    analytic = law.jacobian(s.robot.pose_jacobian(q))
    assert np.linalg.norm(fd - analytic) <= 1e-2 * np.linalg.norm(analytic)


def test_singular_jacobian_falls_back_to_svd(setup):
    s = setup
    c = HInfController(np.eye(8))
    x, J = s.robot.fkm_and_jacobian(s.q_init)
    J = J.copy()
    J[:, 5] = J[:, 4]   # rank deficient
    assert np.allclose(c.law(s.x_d)(x, J), c(x, J, s.x_d), rtol=1e-9, atol=1e-12)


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
