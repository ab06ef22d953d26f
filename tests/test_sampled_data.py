"""The sampled, delayed error model (dqlib.sampled_data) against exact solutions and simulation."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import dqlib
from dqlib import sampled_data as sd
from dqlib.experiment import CosineDisturbance, section_v
from dqlib.simulation import error_model_exact

GAMMA = 0.002


@pytest.fixture(scope="module")
def setup():
    return section_v()


@pytest.fixture(scope="module")
def designs(setup):
    Bw = setup.Bw
    sig = dqlib.sigma_hat(Bw, GAMMA)
    rng = np.random.default_rng(3)
    M = np.diag(sig * (1 + rng.uniform(0, 2, 8)))           # a non-scalar M: K is not symmetric
    return {
        "corollary1": dqlib.closed_form_gain(Bw, GAMMA, 2.37).K,
        "theorem2": dqlib.are_gain(Bw, GAMMA, 2.37**2, M).K,
        "theorem1": dqlib.lmi_gain(Bw, GAMMA).K,
        "baseline": 1500.0 * np.eye(8),
    }


def test_free_euler_loop_is_the_matrix_power(setup, designs):
    K = designs["theorem2"]
    e0 = np.linspace(-1, 1, 8) * 1e-2
    h = 0.5 * sd.stability_limit(K)
    t, e, _ = sd.simulate_sampled_error(K, setup.Bw, None, h=h, t1=40 * h, e0=e0)
    Phi = np.eye(8) - h * K
    for k in (1, 7, 40):
        np.testing.assert_allclose(e[k], np.linalg.matrix_power(Phi, k) @ e0, rtol=1e-12, atol=1e-16)


def test_euler_loop_matches_its_closed_form_under_the_cosine(setup, designs):
    K = designs["corollary1"]
    h = 2e-4
    e0 = np.full(8, 1e-3)
    t, e, w = sd.simulate_sampled_error(K, setup.Bw, setup.omega, h=h, t1=0.5, e0=e0)
    exact = sd.simulate_sampled_error_exact_check(K, setup.Bw, 1.1, 5.0, h, t.size - 1, e0)
    np.testing.assert_allclose(e, exact, rtol=0, atol=1e-12 * np.abs(exact).max() + 1e-18)
    np.testing.assert_allclose(w[:, 0], 1.1 * np.cos(5 * t))


@pytest.mark.parametrize("hold", ["euler", "zoh"])
def test_sampled_loop_converges_to_the_continuous_solution(setup, designs, hold):
    # as h -> 0 both variants approach the exact solution of e' = -K e - B_w omega (first order in h)
    K = designs["corollary1"]
    e0 = np.full(8, 1e-3)
    errors = []
    for h in (4e-5, 2e-5):
        t, e, _ = sd.simulate_sampled_error(K, setup.Bw, setup.omega, h=h, t1=0.05, e0=e0, hold=hold)
        exact = error_model_exact(K, setup.Bw, 1.1, 5.0, t, e0)
        errors.append(np.abs(e - exact).max() / np.abs(exact).max())
    assert errors[1] < 0.6 * errors[0] and errors[1] < 0.05


def test_zoh_variant_is_the_held_command_integrated_exactly(setup, designs):
    # hybrid system: e' = -K e_k - B_w omega(t) on [t_k, t_k + h), integrated by an accurate ODE solver
    K = designs["theorem2"]
    h = 3e-4
    e0 = np.linspace(0, 1, 8) * 1e-3
    t, e, _ = sd.simulate_sampled_error(K, setup.Bw, setup.omega, h=h, t1=10 * h, e0=e0, hold="zoh")
    ek = e0.copy()
    for k in range(10):
        u = K @ ek
        sol = solve_ivp(lambda ti, y: -u - setup.Bw[:, 0] * 1.1 * np.cos(5 * ti), (k * h, (k + 1) * h), ek,
                        rtol=1e-12, atol=1e-16)
        ek = sol.y[:, -1]
        np.testing.assert_allclose(e[k + 1], ek, rtol=1e-9, atol=1e-15)


def test_zoh_general_omega_uses_quadrature(setup, designs):
    K = designs["corollary1"]
    cos = setup.omega
    plain = lambda t: cos(t)       # no amplitude/frequency attributes: Gauss-Legendre
    a = sd.simulate_sampled_error(K, setup.Bw, cos, h=1e-4, t1=0.01, hold="zoh")[1]
    b = sd.simulate_sampled_error(K, setup.Bw, plain, h=1e-4, t1=0.01, hold="zoh")[1]
    np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-16)


def _grows(K, Bw, h, delay=0, steps=3000):
    e0 = np.linspace(1.0, 2.0, K.shape[0])
    t, e, _ = sd.simulate_sampled_error(K, Bw, None, h=h, t1=steps * h, e0=e0, delay=delay)
    return np.linalg.norm(e[-1]) > np.linalg.norm(e0)


@pytest.mark.parametrize("name", ["corollary1", "theorem2", "theorem1", "baseline"])
def test_simulated_stability_limit_equals_the_derived_one(setup, designs, name):
    K = designs[name]
    h_star = sd.stability_limit(K)
    lam = np.linalg.eigvals(K)
    assert h_star == pytest.approx(2 / lam.real.max(), rel=1e-12)
    assert sd.stability_limit_numeric(K) == pytest.approx(h_star, rel=1e-8)
    assert not _grows(K, setup.Bw, 0.99 * h_star)
    assert _grows(K, setup.Bw, 1.01 * h_star)
    assert sd.non_oscillation_limit(K) == pytest.approx(0.5 * h_star)


def test_stability_limit_for_complex_eigenvalues():
    # a rotation-damped 2 x 2 block: lambda = 1 +- 3i, limit 2 Re / |lambda|^2 = 0.2 (2 / rho would be 0.632)
    K = np.array([[1.0, 3.0], [-3.0, 1.0]])
    assert sd.stability_limit(K) == pytest.approx(0.2)
    assert sd.stability_limit_numeric(K) == pytest.approx(0.2, rel=1e-8)
    Bw = np.ones(2)
    assert not _grows(K, Bw, 0.198)
    assert _grows(K, Bw, 0.202)


@pytest.mark.parametrize("d, expected", [(0, 2.0), (1, 1.0), (2, (math.sqrt(5) - 1) / 2)])
def test_discrete_delay_limits(d, expected):
    assert sd.discrete_delay_limit(d) == pytest.approx(expected, rel=1e-12)
    assert sd.discrete_delay_limit_numeric(d) == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("d", [1, 2])
@pytest.mark.parametrize("name", ["corollary1", "theorem1", "baseline"])
def test_delayed_sampled_loop_limit_by_simulation(setup, designs, name, d):
    K = designs[name]
    h_star = sd.sampled_delay_limit(K, d)
    assert h_star == pytest.approx(sd.discrete_delay_limit(d) / np.linalg.eigvals(K).real.max(), rel=1e-9)
    assert sd.stability_limit_numeric(K, delay=d) == pytest.approx(h_star, rel=1e-6)
    assert not _grows(K, setup.Bw, 0.99 * h_star, delay=d, steps=6000)
    assert _grows(K, setup.Bw, 1.01 * h_star, delay=d, steps=6000)


@pytest.mark.parametrize("name", ["corollary1", "baseline"])
def test_continuous_delay_margin_by_simulation(setup, designs, name):
    # e' = -K e(t - tau), simulated with a step tau / 200 (a 200-period delay); the discrete margin of that
    # fine loop, 200 h lambda < 400 sin(pi / 802), is within 1 / 401 (0.25 %) of pi / 2.  3 % past the margin the
    # critical root has Re(s) tau = 0.02, so 300 delays grow it by e^6
    K = designs[name]
    tau_star = sd.delay_margin(K)
    assert tau_star == pytest.approx(np.pi / (2 * np.linalg.eigvals(K).real.max()), rel=1e-12)
    d = 200
    assert d * sd.discrete_delay_limit(d) == pytest.approx(np.pi / 2, rel=3e-3)
    for factor, grows in ((0.97, False), (1.03, True)):
        h = factor * tau_star / d
        assert bool(_grows(K, setup.Bw, h, delay=d, steps=300 * d)) is grows


def test_delay_margin_complex():
    K = np.array([[1.0, 1.0], [-1.0, 1.0]])        # lambda = sqrt 2 exp(+-i pi/4): tau* = (pi/4)/sqrt 2
    assert sd.delay_margin(K) == pytest.approx((np.pi / 4) / np.sqrt(2))


def test_gain_bound_and_attainable_gamma(setup, designs):
    Bw = setup.Bw
    beta = np.linalg.norm(Bw)
    assert sd.minimum_gain(Bw, GAMMA) == pytest.approx(beta / GAMMA)
    # Theorem 1's minimum-eigenvalue design attains the bound
    lam1 = np.linalg.eigvals(designs["theorem1"]).real.max()
    assert lam1 == pytest.approx(beta / GAMMA, rel=2e-4)
    # every design that meets gamma has lambda_max and ||K|| above the bound
    for name in ("corollary1", "theorem2", "theorem1"):
        K = designs[name]
        assert sd.continuous_hinf_norm(K, Bw) <= GAMMA * (1 + 1e-9)
        ex = sd.gain_bound_excess(K, Bw, GAMMA)
        assert ex["spectral_norm_ratio"] >= 1 - 1e-6 and ex["frobenius_norm_ratio"] >= 1 - 1e-6
    # Corollary 1: lambda_max = alpha (1 + sqrt2/4) / 2^(1/4) ||Bw|| / gamma, ||K||_F = alpha sqrt((1+sqrt8)/2) ...
    ex = sd.gain_bound_excess(designs["corollary1"], Bw, GAMMA)
    assert ex["lambda_max_ratio"] == pytest.approx(2.37 * (1 + np.sqrt(2) / 4) / 2**0.25, rel=1e-12)
    assert ex["frobenius_norm_ratio"] == pytest.approx(2.37 * np.sqrt((1 + np.sqrt(8)) / 2), rel=1e-12)
    # periods and gammas
    assert sd.longest_period(Bw, GAMMA) == pytest.approx(2 * GAMMA / beta)
    assert sd.longest_period(Bw, GAMMA, "non-oscillating") == pytest.approx(GAMMA / beta)
    hs = np.array([1 / 250, 1 / 500, 1e-3])
    np.testing.assert_allclose(sd.attainable_gamma(Bw, hs), beta * hs / 2)
    np.testing.assert_allclose(sd.attainable_gamma(Bw, hs, "non-oscillating"), beta * hs)


@pytest.mark.parametrize("hk", [0.5, 1.0, 1.5])
def test_discrete_hinf_norm_of_scalar_gain(setup, hk):
    # G(z) = -h B_w / (z - 1 + h k): peak at z = 1 (||Bw|| / k) for hk <= 1, at z = -1 (h ||Bw|| / (2 - hk)) above
    Bw = setup.Bw
    beta = np.linalg.norm(Bw)
    h = 1e-3
    k = hk / h
    expected = max(beta / k, h * beta / (2 - hk))
    assert sd.discrete_hinf_norm(k * np.eye(8), Bw, h) == pytest.approx(expected, rel=1e-6)
    assert sd.discrete_hinf_norm(2.01 / h * np.eye(8), Bw, h) == math.inf


def test_sampled_ratio_is_the_dc_gain_at_low_frequency(setup, designs):
    # the Section V ratio (5 rad/s, far below the loop's bandwidth) hardly changes with h while the loop is stable
    K = designs["corollary1"]
    h = 0.9 * sd.stability_limit(K)
    t, e, w = sd.simulate_sampled_error(K, setup.Bw, setup.omega, h=h, t1=10.0)
    ratio = dqlib.noise_to_error_ratio(t, e, w)
    t2, e2, w2 = sd.simulate_sampled_error(K, setup.Bw, setup.omega, h=1e-5, t1=10.0)
    assert ratio == pytest.approx(dqlib.noise_to_error_ratio(t2, e2, w2), rel=2e-2)


# --- bad input ---------------------------------------------------------------------------------

@pytest.mark.parametrize("h", [0.0, -1e-3, np.nan, np.inf])
def test_bad_period(setup, h):
    with pytest.raises(ValueError, match="h"):
        sd.simulate_sampled_error(np.eye(8), setup.Bw, None, h=h, t1=1.0)
    with pytest.raises(ValueError, match="h"):
        sd.euler_matrices(np.eye(8), setup.Bw, h)


@pytest.mark.parametrize("d", [-1, 1.5, np.nan, "1", True])
def test_bad_delay(setup, d):
    with pytest.raises(ValueError, match="delay"):
        sd.simulate_sampled_error(np.eye(8), setup.Bw, None, h=1e-3, t1=1.0, delay=d)
    with pytest.raises(ValueError, match="delay"):
        sd.discrete_delay_limit(d)


@pytest.mark.parametrize("limits", [0.0, -1.0, [1, 2, 3, 4, 5, 0], [1, 2, -np.inf, 4, 5, 6], [np.nan] * 6, "fast",
                                    None, [1, 2, 3]])
def test_bad_joint_speed_limits(limits):
    with pytest.raises(ValueError, match="joint_speed_limit"):
        sd.check_joint_speed_limits(limits, 6)


def test_joint_speed_limits_share_one_rule_with_the_compiled_loops(setup):
    """inf is "no limit on that joint" in the error-model checks and in simulate_sampled_batch alike."""
    from dqlib.closedloop import simulate_sampled_batch

    lim = sd.check_joint_speed_limits([1, 2, np.inf, 4, 5, 6], 6)
    assert np.isinf(lim[2]) and sd.check_joint_speed_limits(2.0, 6).tolist() == [2.0] * 6
    assert sd.check_delay(2.0) == 2
    K = dqlib.closed_form_gain(setup.Bw, setup.gamma, 2.37)
    free = simulate_sampled_batch(setup.robot, K, setup.q_init, setup.x_d, setup.B, None, h=1e-3, t1=0.01)
    unlimited = simulate_sampled_batch(setup.robot, K, setup.q_init, setup.x_d, setup.B, None, h=1e-3, t1=0.01,
                                       joint_speed_limit=np.inf, delay=0.0)
    assert np.array_equal(free.q, unlimited.q)


@pytest.mark.parametrize("size", [-1e-3, np.nan, np.inf, [1.0]])
def test_bad_noise_size(size):
    with pytest.raises(ValueError, match="encoder_noise"):
        sd.check_noise_size(size)


def test_other_bad_input(setup):
    with pytest.raises(ValueError, match="hold"):
        sd.simulate_sampled_error(np.eye(8), setup.Bw, None, h=1e-3, t1=1.0, hold="foh")
    with pytest.raises(ValueError, match="t1"):
        sd.simulate_sampled_error(np.eye(8), setup.Bw, None, h=1e-3, t1=-1.0)
    with pytest.raises(ValueError, match="not asymptotically stable"):
        sd.stability_limit(-np.eye(8))
    with pytest.raises(ValueError, match="criterion"):
        sd.attainable_gamma(setup.Bw, 1e-3, "fast")
    with pytest.raises(ValueError, match="gamma"):
        sd.minimum_gain(setup.Bw, 0.0)
    with pytest.raises(ValueError, match="Bw"):
        sd.euler_matrices(np.eye(8), np.ones(6), 1e-3)
