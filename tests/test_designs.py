"""The three designs of Section IV-B and their certificates."""

import numpy as np
import pytest

from dqlib import (are_gain, closed_form_gain, closed_form_gain_norm, disturbance_gain, hinf_norm,
                   lmi_gain, section_v, sigma_hat, simulate_error_model, noise_to_error_ratio, l2_gain)
from dqlib import algebra
from dqlib.designs import verify_lmi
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


def test_corollary_is_theorem2_with_alpha_squared(setup):
    """Eq. (14) uses sigma P P = alpha^2 I; Theorem 2's ARE has C = alpha I."""
    Bw, g = setup.Bw, setup.gamma
    s = sigma_hat(Bw, g)
    for alpha in (1.2, 2.0):
        cor = closed_form_gain(Bw, g, alpha)
        thm2_sq = are_gain(Bw, g, alpha**2, s * np.eye(8))
        thm2 = are_gain(Bw, g, alpha, s * np.eye(8))
        assert np.allclose(cor.K, thm2_sq.K, rtol=0, atol=1e3 * EPS * np.abs(cor.K).max())
        # with C = alpha I the gain is sqrt(alpha) / alpha times smaller
        assert np.allclose(thm2.K * np.sqrt(alpha), cor.K, rtol=0, atol=1e3 * EPS * np.abs(cor.K).max())


def test_are_solution_matches_closed_form_for_random_M():
    rng = np.random.default_rng(7)
    Bw = random_bw(8)
    A = rng.standard_normal((8, 8))
    M = A @ A.T + 8 * np.eye(8)
    d = are_gain(Bw, 0.01, 1.5, M)
    lam, V = np.linalg.eigh(M)
    P_closed = np.sqrt(1.5) * V @ np.diag(lam**-0.5) @ V.T
    assert np.allclose(d.P, P_closed, rtol=0, atol=1e6 * EPS * np.abs(P_closed).max())
    assert d.report["lmi_max_eig"] < 0


@pytest.mark.parametrize("gamma", [2e-4, 2e-3, 2e-2])
def test_are_residual_does_not_grow_with_the_size_of_M(setup, gamma):
    """sigma_hat grows as 1/gamma^2 (8.7e7 at gamma = 2e-4); the ARE is solved for M/||M|| and rescaled,
    so P M P = alpha I holds to a few eps relative at every gamma (unscaled, scipy left 4e-9)."""
    u = setup.Bw[:, 0] / np.linalg.norm(setup.Bw)
    M = sigma_hat(setup.Bw, gamma) * (np.eye(8) + 3 * np.outer(u, u))
    d = are_gain(setup.Bw, gamma, 2.0, M)
    assert d.report["are_residual"] < 64 * EPS
    lam, V = np.linalg.eigh(M)
    P_closed = np.sqrt(2.0) * V @ np.diag(lam**-0.5) @ V.T
    assert np.allclose(d.P, P_closed, rtol=0, atol=64 * EPS * np.abs(P_closed).max())


def test_lmi_min_gain_reaches_the_scalar_gain_bound(setup):
    """For one column the smallest largest-eigenvalue of K is ||Bw|| / gamma (docstring)."""
    d = lmi_gain(setup.Bw, setup.gamma)
    bound = np.linalg.norm(setup.Bw) / setup.gamma
    assert bound <= d.report["largest_eigenvalue_K"] <= bound * (1 + 2e-4)
    assert np.allclose(d.K, np.linalg.solve(d.P, d.G))
    assert d.report["lmi_max_eig"] < 0 and d.report["P_min_eig"] > 0 and d.report["G_min_eig"] > 0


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
    assert d.report["gain_norm"] > lmi_gain(setup.Bw, setup.gamma, rel_tol=1e-2).report["gain_norm"]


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
        with pytest.raises(ValueError, match="alpha"):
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
