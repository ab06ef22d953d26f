"""The three designs of Section IV-B and their certificates."""

import numpy as np
import pytest

from dqlib import (are_gain, closed_form_gain, closed_form_gain_norm, disturbance_gain, hinf_norm,
                   lmi_gain, section_v, sigma_hat, simulate_error_model, noise_to_error_ratio, l2_gain)
from dqlib import algebra
from dqlib.designs import Certificate, Design, verify_lmi
from dqlib.experiment import CosineDisturbance

EPS = np.finfo(float).eps


@pytest.fixture(scope="module")
def setup():
    return section_v()


def random_bw(seed, m=1):
    rng = np.random.default_rng(seed)
    return disturbance_gain(algebra.random_unit(rng), rng.standard_normal((8, m)))


def test_eq14_as_printed_equals_the_implementation(setup):
    Bw, g = setup.Bw, setup.gamma
    b = float(Bw[:, 0] @ Bw[:, 0])
    for alpha in (1.01, 2.0, 5.0):
        K14 = (Bw @ Bw.T + np.sqrt(2) / 4 * b * np.eye(8)) * alpha / (g * np.sqrt(b * np.sqrt(2)))
        K = closed_form_gain(Bw, g, alpha).K
        assert np.allclose(K, K14, rtol=0, atol=64 * EPS * np.abs(K14).max())


def test_norm_formula_is_the_frobenius_norm_and_sigma_hat_minimises_it(setup):
    Bw, g = setup.Bw, setup.gamma
    d = closed_form_gain(Bw, g, 2.0)
    assert np.isclose(np.linalg.norm(d.K), closed_form_gain_norm(Bw, g, 2.0), rtol=64 * EPS)
    # eq. (15) with other sigma has a larger Frobenius norm
    def frob(sigma):
        return np.linalg.norm(2.0 / (2 * np.sqrt(sigma)) * (Bw @ Bw.T / g**2 + sigma * np.eye(8)))
    s = sigma_hat(Bw, g)
    assert all(frob(s * f) > frob(s) for f in (0.9, 0.99, 1.01, 1.1))
    assert np.isclose(s, np.sqrt(2) / 4 * float(Bw[:, 0] @ Bw[:, 0]) / g**2, rtol=16 * EPS)


def test_corollary_is_theorem2_with_c_are_alpha_squared(setup):
    """Eq. (14) uses sigma P P = alpha^2 I; Theorem 2's ARE has C_ARE = c_are I: c_are = alpha^2."""
    Bw, g = setup.Bw, setup.gamma
    s = sigma_hat(Bw, g)
    for alpha in (1.2, 2.0):
        cor = closed_form_gain(Bw, g, alpha)
        thm2_sq = are_gain(Bw, g, alpha**2, s * np.eye(8))
        thm2 = are_gain(Bw, g, alpha, s * np.eye(8))
        assert np.allclose(cor.K, thm2_sq.K, rtol=0, atol=1e3 * EPS * np.abs(cor.K).max())
        # with C_ARE = alpha I the gain is sqrt(alpha) / alpha times smaller
        assert np.allclose(thm2.K * np.sqrt(alpha), cor.K, rtol=0, atol=1e3 * EPS * np.abs(cor.K).max())
        assert cor.c_are == alpha**2 and thm2_sq.c_are == alpha**2 and cor.alpha == alpha and thm2.alpha is None


def test_are_solution_matches_closed_form_for_random_M():
    rng = np.random.default_rng(7)
    Bw = random_bw(8)
    A = rng.standard_normal((8, 8))
    M = A @ A.T + 8 * np.eye(8)
    d = are_gain(Bw, 0.01, 1.5, M)
    lam, V = np.linalg.eigh(M)
    P_closed = np.sqrt(1.5) * V @ np.diag(lam**-0.5) @ V.T
    assert np.allclose(d.certificate.P, P_closed, rtol=0, atol=1e6 * EPS * np.abs(P_closed).max())
    assert d.certificate.lmi_max_eig < 0


@pytest.mark.parametrize("gamma", [2e-4, 2e-3, 2e-2])
def test_are_residual_does_not_grow_with_the_size_of_M(setup, gamma):
    """sigma_hat grows as 1/gamma^2 (8.7e7 at gamma = 2e-4); the ARE is solved for M/||M|| and rescaled,
    so P M P = alpha I holds to a few eps relative at every gamma (unscaled, scipy left 4e-9)."""
    u = setup.Bw[:, 0] / np.linalg.norm(setup.Bw)
    M = sigma_hat(setup.Bw, gamma) * (np.eye(8) + 3 * np.outer(u, u))
    d = are_gain(setup.Bw, gamma, 2.0, M)
    assert d.info["extras"]["are_residual"] < 64 * EPS
    lam, V = np.linalg.eigh(M)
    P_closed = np.sqrt(2.0) * V @ np.diag(lam**-0.5) @ V.T
    assert np.allclose(d.certificate.P, P_closed, rtol=0, atol=64 * EPS * np.abs(P_closed).max())


def test_lmi_min_gain_reaches_the_scalar_gain_bound(setup):
    """For one column the smallest largest-eigenvalue of K is ||Bw|| / gamma (docstring)."""
    d = lmi_gain(setup.Bw, setup.gamma)
    bound = np.linalg.norm(setup.Bw) / setup.gamma
    assert bound <= d.info["extras"]["largest_eigenvalue_K"] <= bound * (1 + 2e-4)
    c = d.certificate
    assert np.allclose(d.K, np.linalg.solve(c.P, c.G))
    assert c.lmi_max_eig < 0 and c.P_min_eig > 0 and c.G_min_eig > 0 and c.schur_max_eig < 0


@pytest.mark.parametrize("seed", [11, 12, 13])
def test_every_design_meets_gamma_for_random_targets(seed):
    rng = np.random.default_rng(seed)
    Bw = random_bw(seed)
    gamma = 10 ** rng.uniform(-3, -1)
    designs = [lmi_gain(Bw, gamma), are_gain(Bw, gamma, 1.3, np.diag(rng.uniform(0.5, 2, 8)) / gamma),
               closed_form_gain(Bw, gamma, 1.01), closed_form_gain(Bw, gamma, 3.0)]
    t = np.linspace(0, 4, 8001)
    for d in designs:
        assert hinf_norm(d.K, Bw) <= gamma
        # measured in the error model (zero initial error, a cosine at a resonant-ish frequency)
        omega = CosineDisturbance(1.0, 3.0)
        tr = simulate_error_model(d.K, Bw, omega, t)
        assert l2_gain(tr.t, tr.e, tr.omega) <= gamma
        assert noise_to_error_ratio(tr.t, tr.e, tr.omega) <= gamma


def test_lmi_with_two_disturbance_columns():
    Bw = random_bw(21, m=2)
    d = lmi_gain(Bw, 0.05, rel_tol=1e-3)
    assert hinf_norm(d.K, Bw) <= 0.05
    c = closed_form_gain(Bw, 0.05, 1.5)
    assert hinf_norm(c.K, Bw) <= 0.05
    assert np.isclose(np.linalg.norm(c.K), closed_form_gain_norm(Bw, 0.05, 1.5), rtol=64 * EPS)


def test_feasibility_objective_is_feasible_but_large(setup):
    d = lmi_gain(setup.Bw, setup.gamma, objective="feasibility")
    assert hinf_norm(d.K, setup.Bw) <= setup.gamma
    assert d.spectral_norm > lmi_gain(setup.Bw, setup.gamma, rel_tol=1e-2).spectral_norm
    assert d.info["objective"] == "feasibility"


def test_ill_posed_requests_raise(setup):
    Bw, g = setup.Bw, setup.gamma
    for bad_gamma in (0.0, -1.0, np.nan):
        for f in (lambda: lmi_gain(Bw, bad_gamma), lambda: closed_form_gain(Bw, bad_gamma, 2),
                  lambda: are_gain(Bw, bad_gamma, 2, np.eye(8))):
            with pytest.raises(ValueError):
                f()
    for bad_alpha in (1.0, 0.5):
        with pytest.raises(ValueError, match="alpha"):
            closed_form_gain(Bw, g, bad_alpha)
        with pytest.raises(ValueError, match="c_are"):
            are_gain(Bw, g, bad_alpha, np.eye(8))
    with pytest.raises(ValueError, match="positive definite"):
        are_gain(Bw, g, 2, np.diag([1, 1, 1, 1, 1, 1, 1, -1.0]))
    with pytest.raises(ValueError, match="symmetric"):
        are_gain(Bw, g, 2, np.eye(8) + np.triu(np.ones((8, 8)), 1))
    with pytest.raises(ValueError, match="shape"):
        are_gain(Bw, g, 2, np.eye(7))
    with pytest.raises(ValueError, match="Bw"):
        lmi_gain(np.ones((7, 1)), g)
    with pytest.raises(ValueError, match="zero"):
        closed_form_gain(np.zeros((8, 1)), g, 2)
    with pytest.raises(ValueError, match="objective"):
        lmi_gain(Bw, g, objective="nope")
    with pytest.raises(ValueError, match="margin"):
        lmi_gain(Bw, g, margin=0)


def test_verify_lmi_rejects_a_non_certificate(setup):
    Bw, g = setup.Bw, setup.gamma
    with pytest.raises(ValueError, match="LMI"):
        verify_lmi(np.eye(8), np.eye(8), Bw, g)
    with pytest.raises(ValueError, match="positive definite"):
        verify_lmi(-np.eye(8), np.eye(8), Bw, g)


def test_closed_form_gain_is_the_authors_2013_cpp_formula(setup):
    """dqrobotics/cpp, trunk/C++/controllers/HInfinityRobustController.cpp at commit ddecfcb (2013-12-04):
    K = (1/gamma) (B_w B_w^T + (sqrt(2) B_w^T B_w / 4) I) alpha / sqrt(sqrt(2) B_w^T B_w), with
    B_w = H-(x_d) C8 B recomputed from the reference (the facts note).  Written out here from that formula,
    term by term, without dqlib's designs."""
    x_d, B = setup.x_d, np.ones(8)
    # H-(x_d) and C8 typed in from the definitions (DQ Robotics' haminus8 block layout), not from dqlib
    p, d = x_d[:4], x_d[4:]

    def hm4(q):
        return np.array([[q[0], -q[1], -q[2], -q[3]], [q[1], q[0], q[3], -q[2]],
                         [q[2], -q[3], q[0], q[1]], [q[3], q[2], -q[1], q[0]]])

    haminus8 = np.block([[hm4(p), np.zeros((4, 4))], [hm4(d), hm4(p)]])
    C8 = np.diag([1.0, -1, -1, -1, 1, -1, -1, -1])
    Bw = (haminus8 @ C8 @ B)[:, None]
    BtB = float((Bw.T @ Bw)[0, 0])
    for gamma, alpha in ((setup.gamma, 2.0), (setup.gamma, 2.37), (0.01, 1.5), (1e-4, 10.0)):
        K_cpp = (1.0 / gamma) * (Bw @ Bw.T + (np.sqrt(2.0) * BtB / 4.0) * np.eye(8)) * alpha / np.sqrt(np.sqrt(2.0) * BtB)
        K = closed_form_gain(Bw, gamma, alpha).K
        assert np.allclose(K, K_cpp, rtol=0, atol=64 * EPS * np.abs(K_cpp).max())
    np.testing.assert_allclose(Bw, setup.Bw, rtol=0, atol=16 * EPS)


def test_every_design_returns_the_same_fields(setup):
    Bw, g = setup.Bw, setup.gamma
    designs = [lmi_gain(Bw, g, rel_tol=1e-2), are_gain(Bw, g, 2.0, sigma_hat(Bw, g) * np.eye(8)),
               closed_form_gain(Bw, g, 2.0)]
    for d in designs:
        assert isinstance(d, Design) and isinstance(d.certificate, Certificate)
        assert {"solver", "status", "objective", "extras"} <= set(d.info)
        assert d.K.shape == (8, 8) and d.gamma == g
        assert np.allclose(d.certificate.G, d.certificate.P @ d.K, rtol=1e-9, atol=0)
        assert d.spectral_norm == pytest.approx(np.linalg.norm(d.K, 2))
        assert d.frobenius_norm == pytest.approx(np.linalg.norm(d.K))
    assert designs[0].info["objective"] == "min_eigenvalue_bound"


@pytest.mark.parametrize("c_are", [1e6, 1e12, 1e16])
def test_valid_designs_at_huge_c_are_are_not_refused(setup, c_are):
    """Issue 10: the old check required the unscaled LMI matrix to be negative, which round-off decides at
    large c_are; verify_lmi now decides on the Schur complement scaled by G^-1/2 (entries of order one)."""
    Bw, g = setup.Bw, setup.gamma
    d = are_gain(Bw, g, c_are, sigma_hat(Bw, g) * np.eye(8))
    assert d.certificate.schur_max_eig < -0.1
    assert hinf_norm(d.K, Bw) <= g


def test_lmi_gain_at_tiny_gamma_is_not_refused(setup):
    d = lmi_gain(setup.Bw, 1e-12, rel_tol=1e-2)
    bound = np.linalg.norm(setup.Bw) / 1e-12
    assert bound <= d.info["extras"]["largest_eigenvalue_K"] <= bound * 1.02
    assert d.certificate.schur_max_eig < 0


@pytest.mark.parametrize("rel_tol", [0.0, -1.0, 1e-17, np.nan, np.inf, 1.0, "1e-4", [1e-4]])
def test_lmi_rel_tol_out_of_range_is_refused_at_once(setup, rel_tol):
    with pytest.raises((ValueError, TypeError), match="rel_tol"):
        lmi_gain(setup.Bw, setup.gamma, rel_tol=rel_tol)


def test_old_objective_name_says_what_it_is_now(setup):
    with pytest.raises(ValueError, match="min_eigenvalue_bound"):
        lmi_gain(setup.Bw, setup.gamma, objective="min_gain_norm")
