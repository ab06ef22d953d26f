"""The invariant error of Section IV-A, eqs. (4)-(8)."""

import numpy as np
import pytest

from dqlib import algebra, disturbance_gain, error_jacobian, invariant_error, position_error
from dqlib.robots import comau_smart_six

EPS = np.finfo(float).eps
ONE = np.array([1.0, 0, 0, 0, 0, 0, 0, 0])


def test_eq6_equals_definition():
    rng = np.random.default_rng(1)
    x_m, x_d = algebra.random_unit(rng, 50), algebra.random_unit(rng, 50)
    direct = ONE - algebra.mul(algebra.conj(x_m), x_d)
    # a few products of O(1) entries: 64 eps covers the rounding
    assert np.allclose(invariant_error(x_m, x_d), direct, rtol=0, atol=64 * EPS * 10)
    assert np.allclose(invariant_error(x_d, x_d), 0, atol=64 * EPS)


def test_invariant_under_common_change_of_frame_position_error_is_not():
    rng = np.random.default_rng(2)
    x_m, x_d, y = (algebra.random_unit(rng, 20) for _ in range(3))
    e = invariant_error(x_m, x_d)
    e_moved = invariant_error(algebra.mul(y, x_m), algebra.mul(y, x_d))
    assert np.allclose(e, e_moved, rtol=0, atol=1e3 * EPS)
    ep = position_error(x_m, x_d)
    ep_moved = position_error(algebra.mul(y, x_m), algebra.mul(y, x_d))
    assert np.min(np.linalg.norm(ep - ep_moved, axis=1)) > 1e-3


def test_error_jacobian_by_finite_differences():
    """vec e' = -N theta' (eq. (7)): central differences of e(fkm(q))."""
    robot = comau_smart_six()
    rng = np.random.default_rng(3)
    q = rng.uniform(-1, 1, 6)
    x_d = robot.fkm(rng.uniform(-1, 1, 6))
    N = error_jacobian(x_d, robot.pose_jacobian(q))
    h = 1e-6
    fd = np.column_stack([(invariant_error(robot.fkm(q + h * ei), x_d)
                           - invariant_error(robot.fkm(q - h * ei), x_d)) / (2 * h) for ei in np.eye(6)])
    # central difference truncation O(h^2) ~ 1e-12, rounding O(eps/h) ~ 1e-10
    assert np.allclose(-N, fd, rtol=0, atol=1e-8)


def test_disturbance_gain_is_the_error_image_of_B():
    rng = np.random.default_rng(4)
    x_d = algebra.random_unit(rng)
    B = rng.standard_normal((8, 2))
    Bw = disturbance_gain(x_d, B)
    assert Bw.shape == (8, 2)
    expected = algebra.haminus8(x_d) @ algebra.C8() @ B
    assert np.allclose(Bw, expected, rtol=0, atol=16 * EPS * np.abs(expected).max())
    assert disturbance_gain(x_d, np.ones(8)).shape == (8, 1)


def test_bad_inputs():
    rng = np.random.default_rng(5)
    x = algebra.random_unit(rng)
    with pytest.raises(ValueError, match="unit"):
        invariant_error(x, 2 * x)
    with pytest.raises(ValueError):
        invariant_error(x[:7], x)
    with pytest.raises(ValueError, match="J"):
        error_jacobian(x, np.ones((7, 6)))
    with pytest.raises(ValueError, match="B"):
        disturbance_gain(x, np.ones((7, 1)))
    with pytest.raises(ValueError, match="non-finite"):
        position_error(np.full(8, np.nan), x)
