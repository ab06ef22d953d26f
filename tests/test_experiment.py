"""dqlib.experiment: every Section V function against an independent route."""

import numpy as np
import pytest

from dqlib import algebra, experiment as ex
from dqlib.controllers import BaselineController
from dqlib.error import disturbance_gain, error_jacobian
from dqlib.metrics import hinf_norm
from dqlib.robots import X_D_PAPER, X_INIT_PAPER


def test_the_constants_of_section_v():
    s = ex.section_v()
    assert (ex.GAMMA, ex.T1, ex.DISTURBANCE_AMPLITUDE, ex.DISTURBANCE_FREQUENCY) == (0.002, 10.0, 1.1, 5.0)
    assert ex.B.shape == (8, 1) and np.all(ex.B == 1) and not ex.B.flags.writeable
    assert np.abs(s.x_init - X_INIT_PAPER).max() < 5e-4 + 1e-12     # the paper prints 3 decimals
    assert np.abs(s.x_d - X_D_PAPER).max() < 5e-4 + 1e-12
    assert s.omega(0.0)[0] == 1.1 and ex.section_v() is s            # cached, shared
    assert not s.x_d.flags.writeable


def test_a_moved_base_moves_the_poses_and_keeps_the_printed_B():
    y = algebra.random_unit(np.random.default_rng(1), translation_scale=0.5)
    s0, s = ex.section_v(), ex.section_v(base=y)
    assert np.allclose(s.x_d, algebra.mul(y, s0.x_d), atol=1e-14)
    assert np.allclose(s.x_init, algebra.mul(y, s0.x_init), atol=1e-14)
    assert np.allclose(s.Bw, disturbance_gain(s.x_d, np.ones(8)), atol=1e-14)
    assert not np.allclose(s.Bw, s0.Bw)          # B = ones is not a geometric object
    assert s.robot.joint_types.tolist() == s0.robot.joint_types.tolist()


def test_corollary1_is_linear_in_alpha_and_matches_the_2013_cpp_formula():
    Bw, g = ex.section_v().Bw, ex.GAMMA
    btb = float(Bw[:, 0] @ Bw[:, 0])
    for a in (1.2, ex.ALPHA, ex.CPP_EXAMPLE_ALPHA):
        # K = (1/gamma) (B_w B_w^T + (sqrt(2) B_w^T B_w / 4) I) alpha / sqrt(sqrt(2) B_w^T B_w)
        cpp = (Bw @ Bw.T + np.sqrt(2) * btb / 4 * np.eye(8)) * a / (g * np.sqrt(np.sqrt(2) * btb))
        K = ex.corollary1_design(a).K
        assert np.abs(K - cpp).max() <= 1e-12 * np.abs(cpp).max()
        assert np.abs(ex.corollary1_gain(a) - K).max() <= 1e-12 * np.abs(K).max()


def test_theorem2_at_the_consistent_convention_is_corollary1():
    same = ex.theorem2_design()                                  # C_ARE = ALPHA^2 I, M = sigma_hat I
    K = ex.corollary1_design(ex.ALPHA).K
    assert np.abs(same.K - K).max() <= 1e-9 * np.abs(K).max()
    letter = ex.theorem2_design(c_are=ex.ALPHA)                  # C_ARE = alpha I: Corollary 1 at sqrt(alpha)
    K_sqrt = ex.corollary1_design(np.sqrt(ex.ALPHA)).K
    assert np.abs(letter.K - K_sqrt).max() <= 1e-9 * np.abs(K_sqrt).max()
    for M in ("weighted", "generic"):
        assert np.linalg.eigvals(ex.theorem2_design(M=M).K).real.min() > 0


def test_the_error_model_ratio_is_the_hinf_norm_at_low_frequency():
    for a in (1.5, ex.ALPHA):
        K = ex.corollary1_gain(a)
        ratio = ex.noise_to_error_ratio_of(K, model="error")
        assert abs(ratio / hinf_norm(K, ex.section_v().Bw) - 1) < 2e-3


def test_linearised_arm_against_the_projector_formula():
    s = ex.section_v()
    J = s.robot.pose_jacobian(np.array(s.q_desired))
    N = error_jacobian(s.x_d, J)
    Pi = N @ np.linalg.pinv(N)
    K = ex.corollary1_design().K
    A, b = ex.linearised_arm(ex.corollary1_design())
    assert np.allclose(A, Pi @ K @ Pi + np.eye(8) - Pi, rtol=0, atol=1e-9 * np.abs(K).max())
    assert np.allclose(b, N @ np.linalg.pinv(J) @ s.B, atol=1e-12)
    A_base, _ = ex.linearised_arm(BaselineController(100.0))
    assert np.allclose(A_base, 100.0 * Pi + np.eye(8) - Pi, atol=1e-9)


def test_disturbance_maps_of_the_five_injections():
    s = ex.section_v()
    J = s.robot.pose_jacobian(np.array(s.q_desired))
    N = error_jacobian(s.x_d, J)
    xi = np.ones(8)
    xi[[0, 4]] = 0.0
    assert np.allclose(J @ ex.disturbance_map("twist-base"), 0.5 * algebra.mul(xi, s.x_d)[:, None], atol=1e-12)
    assert np.allclose(J @ ex.disturbance_map("twist-tool"), 0.5 * algebra.mul(s.x_d, xi)[:, None], atol=1e-12)
    Pi = N @ np.linalg.pinv(N)
    assert np.allclose(N @ ex.disturbance_map("N+Bw"), Pi @ s.Bw, atol=1e-12)
    assert np.allclose(ex.disturbance_map("joint"), np.ones((6, 1)))
    with pytest.raises(ValueError, match="injection"):
        ex.disturbance_map("J+")


@pytest.mark.parametrize("model", ["error", "linearised"])
def test_alpha_roots_resubstituted(model):
    for target in (ex.PAPER_RATIO, ex.GAMMA):
        a = ex.alpha_for_ratio(target, model=model)
        assert abs(ex.noise_to_error_ratio_of(ex.corollary1_gain(a), model=model) / target - 1) < 1e-8


def test_the_robot_root_resubstituted_and_against_the_linearisation():
    a = ex.alpha_for_ratio(model="robot")
    assert abs(ex.noise_to_error_ratio_of(ex.corollary1_gain(a), model="robot") / ex.PAPER_RATIO - 1) < 1e-6
    assert abs(a / ex.alpha_for_ratio(model="linearised") - 1) < 1e-4
    assert round(a, 2) == ex.ALPHA                      # the book's alpha is this root, rounded


def test_the_linearised_constant_predicts_simulated_ratios_at_two_alphas():
    c = ex.ratio_constant(model="linearised")
    for a in (1.8, 3.2):
        simulated = ex.noise_to_error_ratio_of(ex.corollary1_gain(a), model="robot")
        assert abs(c / a / simulated - 1) < 2e-3


def test_gamma_violation_alpha_is_where_the_linearised_hinf_norm_reaches_gamma():
    a = ex.gamma_violation_alpha(model="linearised")
    A, b = ex.linearised_arm(ex.corollary1_gain(a))
    assert abs(hinf_norm(A, b) / ex.GAMMA - 1) < 2e-3
    assert ex.gamma_violation_alpha(model="error") < 1   # no admissible alpha violates gamma in the error model


def test_matched_baseline_gain():
    k_err = ex.matched_baseline_gain(model="error")
    # a scalar gain matches Corollary 1 in the error model when it equals K's eigenvalue along B_w
    assert abs(k_err / np.linalg.eigvalsh(ex.corollary1_design().K).max() - 1) < 1e-4
    k_lin = ex.matched_baseline_gain(model="linearised")
    target = ex.corollary1_ratio(model="linearised")
    assert abs(ex.baseline_ratio(k_lin, model="linearised") / target - 1) < 1e-8
    k_rob = ex.matched_baseline_gain(target=ex.PAPER_RATIO, model="robot")
    assert abs(ex.baseline_ratio(k_rob, model="robot") / ex.PAPER_RATIO - 1) < 1e-6


def test_invariance_check_and_the_vacuous_lmi():
    check = ex.invariance_check(n=200)
    assert check["invariant"] < 1e-12 and check["r8_difference"] > 0.1
    Bw = ex.section_v().Bw
    for gamma in (1e-9, 1e-4, 0.002, 1.0, 1e3):
        P, G = ex.trivial_lmi_certificate(gamma)
        assert ex.scaled_lmi_max_eig(P, G, Bw, gamma) < 0
        # independent route: the Schur complement I - 2G + P B_w B_w^T P / gamma^2, scaled by gamma^2
        schur = gamma**2 * (np.eye(8) - 2 * G) + P @ Bw @ Bw.T @ P
        assert np.linalg.eigvalsh(schur).max() < 0


def test_effort_measures():
    t = np.linspace(0.0, 2.0, 2001)
    theta_dot = np.stack([np.full_like(t, 3.0), np.full_like(t, 4.0)], axis=1)
    m = ex.effort_measures(t, theta_dot)
    assert np.isclose(m["peak"], 5.0) and np.isclose(m["integral"], 10.0) and np.isclose(m["energy"], 50.0)


def test_negated_target_same_pose_same_gain():
    s = ex.section_v()
    assert np.allclose(disturbance_gain(-s.x_d, s.B), -s.Bw)    # B_w flips sign, B_w B_w^T does not
    assert np.allclose(algebra.translation(-s.x_d), algebra.translation(s.x_d))


@pytest.mark.parametrize("injection", ex.INJECTIONS)
def test_robot_model_takes_every_injection(injection):
    # the robot path runs all five injections, and near theta_d it is the linearised arm
    d = ex.corollary1_design()
    robot = ex.noise_to_error_ratio_of(d, model="robot", injection=injection)
    linearised = ex.noise_to_error_ratio_of(d, model="linearised", injection=injection)
    assert robot == pytest.approx(linearised, rel=1e-2)


def test_bad_model_and_injection_are_named():
    with pytest.raises(ValueError, match="model"):
        ex.alpha_for_ratio(model="robots")
    with pytest.raises(ValueError, match="injection"):
        ex.alpha_for_ratio(injection="twist")


def test_transient_time_grid_resolves_both_time_scales():
    t = ex.transient_time_grid(10.0, first=1e-6, split=0.1, n_log=400, dt=0.01)
    assert t[0] == 0.0 and t[1] == 1e-6 and t[-1] == ex.T1
    assert np.all(np.diff(t) > 0)
    assert t.size == 1 + 400 + 990
    np.testing.assert_allclose(np.diff(t[401:]), 0.01, rtol=1e-9)
    with pytest.raises(ValueError):
        ex.transient_time_grid(0.05)          # split beyond t1


def test_scale_to_ratio_gives_equal_achieved_attenuation():
    K = ex.theorem1_design().K
    target = ex.corollary1_ratio(model="error")
    s = ex.scale_to_ratio(K, target, model="error")
    assert abs(ex.noise_to_error_ratio_of(s * K, model="error") / target - 1) < 1e-8
    # independent route: at 5 rad/s the error-model ratio is ~ ||K^-1 B_w||, so s ~ ||K^-1 B_w|| / target
    assert abs(s / (np.linalg.norm(np.linalg.solve(K, ex.section_v().Bw)) / target) - 1) < 2e-3


def test_remark1_equivalence_theorem1_read_as_theorem2():
    r = ex.theorem1_as_theorem2()
    assert r["M_min_eig"] > 0 and r["c_are_eigenvalues"].min() > 1 - 1e-6
    assert r["K_gap"] < 1e-8                 # Theorem 2's gain formula with that M gives back Theorem 1's K
    # independent route: Corollary 1 read the same way gives M = sigma_hat I and C_ARE = alpha^2 I exactly
    c = ex.theorem1_as_theorem2(ex.corollary1_design())
    assert np.allclose(c["c_are_eigenvalues"], ex.ALPHA**2, rtol=1e-9)
