"""Robot-level studies (dqlib.studies): injections, the linearised arm, frames, the sampled arm, bad input."""

import numpy as np
import pytest

import dqlib
from dqlib import algebra, closedloop, experiment as ex, sampled_data as sd, studies as st

from reference_sampled import sampled_arm_reference


@pytest.fixture(scope="module")
def setup():
    return ex.section_v()


def test_injection_matrix_away_from_the_target_realises_each_definition(setup):
    """At a configuration other than theta_d: J W = B, N W = Pi B_w, the twists' pose velocities, W = B for joints."""
    from dqlib.error import disturbance_gain, error_jacobian

    q = np.asarray(setup.q_desired) + np.array([0.2, -0.1, 0.15, 0.3, -0.2, 0.1])
    x, J = setup.robot.fkm_and_jacobian(q)
    P = J @ np.linalg.pinv(J)                                     # projector onto the pose's tangent space
    np.testing.assert_allclose(J @ st.injection_matrix(setup.robot, q, setup.x_d, setup.B, "J+B"), P @ setup.B,
                               atol=1e-12)
    N = error_jacobian(setup.x_d, J)
    Pn = N @ np.linalg.pinv(N)
    np.testing.assert_allclose(N @ st.injection_matrix(setup.robot, q, setup.x_d, setup.B, "N+Bw"),
                               Pn @ disturbance_gain(setup.x_d, setup.B), atol=1e-12)
    xi = st.TWIST_ONES
    np.testing.assert_allclose(J @ st.injection_matrix(setup.robot, q, setup.x_d, xi, "twist-base")[:, 0],
                               0.5 * algebra.mul(xi, x), atol=1e-12)
    np.testing.assert_allclose(J @ st.injection_matrix(setup.robot, q, setup.x_d, xi, "twist-tool")[:, 0],
                               0.5 * algebra.mul(x, xi), atol=1e-12)
    np.testing.assert_array_equal(st.injection_matrix(setup.robot, q, setup.x_d, np.ones((6, 1)), "joint"),
                                  np.ones((6, 1)))


@pytest.mark.parametrize("injection", ["twist-base", "twist-tool"])
def test_twists_are_realised_exactly(setup, injection):
    # a twist's pose velocity is tangent to the unit dual quaternions: J J^+ reproduces it
    x, J = setup.robot.fkm_and_jacobian(np.asarray(setup.q_desired))
    W = st.injection_matrix(setup.robot, setup.q_desired, setup.x_d, st.TWIST_ONES, injection)
    H = algebra.haminus8(x) if injection == "twist-base" else algebra.hamiplus8(x)
    np.testing.assert_allclose(J @ W[:, 0], 0.5 * H @ st.TWIST_ONES, atol=1e-12)


def test_twist_base_is_the_spatial_velocity(setup):
    # x' = xi x / 2 with xi = w + eps (p_dot + p x w): check against a finite difference of a moving pose
    rng = np.random.default_rng(0)
    x = dqlib.random_unit(rng, translation_scale=0.5)
    w, v = rng.standard_normal(3), rng.standard_normal(3)
    xi = st.twist(w, v)
    dt = 1e-7
    x2 = algebra.mul(algebra.exp(0.5 * dt * xi), x)
    r, p = x[:4], dqlib.translation(x)
    p2 = dqlib.translation(x2)
    np.testing.assert_allclose((p2 - p) / dt + np.cross(p, w), v, atol=1e-5)


@pytest.mark.parametrize("injection", ["J+B", "N+Bw", "twist-base", "joint"])
def test_linearised_constant_matches_experiment(injection):
    mine = st.ratio_constant_linearised(injection)
    theirs = ex.ratio_constant(model="linearised", injection=injection)
    if injection in ("J+B", "N+Bw"):
        assert mine["c"] == pytest.approx(theirs, rel=1e-3)     # quasi-static vs 10-s time-domain ratio
    # the quasi-static gain is the H-infinity norm of the linearised arm (a low-pass loop)
    assert mine["c_hinf"] == pytest.approx(mine["c"], rel=1e-6)


def test_linearised_ratio_time_domain(setup):
    r = st.ratio_constant_linearised("J+B")
    ratio = st.linearised_ratio(r["arm"])
    assert ex.ALPHA * ratio == pytest.approx(r["c"], rel=2e-3)


def test_frame_study_closed_form_matches_experiment(setup):
    frames = st.random_base_frames(3, seed=5)
    c = st.frame_study_linearised(frames)
    for y, ci in zip(frames, c):
        assert ci == pytest.approx(ex.ratio_constant(model="linearised", base=y), rel=1e-3)


def test_frame_invariance_of_geometric_disturbances():
    frames = st.random_base_frames(20, seed=1)
    for injection in ("N+Bw", "twist-base", "twist-tool"):
        c = st.frame_study_linearised(frames, injection=injection, move_B=True)
        assert np.ptp(c) < 1e-9 * c.mean(), injection
    c = st.frame_study_linearised(frames, move_B=True)
    assert np.ptp(c) > 0.05 * c.mean()          # J+ is not frame-invariant, even for the same disturbance


def test_sampled_arm_matches_the_linearised_limit(setup):
    design = ex.corollary1_design(ex.ALPHA)
    h_star = sd.stability_limit(ex.linearised_arm(design)[0])
    q0 = np.asarray(setup.q_desired) + 1e-4
    t, q, e, _ = sampled_arm_reference(setup.robot, [design, design], np.tile(q0, (2, 1)), setup.x_d, setup.B,
                                          None, h=np.array([0.99, 1.01]) * h_star, steps=1500)
    ratio = np.linalg.norm(e[:, -1], axis=1) / np.linalg.norm(e[:, 0], axis=1)
    assert ratio[0] < 1 < ratio[1]


def test_sampled_arm_small_h_approaches_the_continuous_ratio(setup):
    # at 20 kHz the sampled Corollary 1 loop gives the continuous-time linearised ratio to 1 %
    design = ex.corollary1_design(ex.ALPHA)
    t, q, e, _ = sampled_arm_reference(setup.robot, design, setup.q_desired, setup.x_d, setup.B, setup.omega,
                                          h=5e-5, t1=2.0)
    w = 1.1 * np.cos(5 * t)
    ratio = dqlib.noise_to_error_ratio(t, e[0], w)
    assert ratio * ex.ALPHA == pytest.approx(ex.ratio_constant(model="linearised"), rel=1e-2)


def test_saturation_clips_every_command(setup):
    lim = 0.5 * st.SMART5_SIX_JOINT_SPEED_LIMITS
    design = ex.corollary1_design(ex.ALPHA)
    t, q, e, td = sampled_arm_reference(setup.robot, design, setup.q_init, setup.x_d, setup.B, setup.omega,
                                           h=2.5e-4, t1=0.05, joint_speed_limit=lim)
    assert np.all(np.abs(td) <= lim + 1e-15)
    assert np.any(np.isclose(np.abs(td[0, 0]), lim))


def test_delay_shifts_the_commands(setup):
    design = ex.corollary1_design(ex.ALPHA)
    kw = dict(h=2.5e-4, t1=0.01)
    _, _, _, td0 = sampled_arm_reference(setup.robot, design, setup.q_init, setup.x_d, setup.B, None, **kw)
    _, _, _, td2 = sampled_arm_reference(setup.robot, design, setup.q_init, setup.x_d, setup.B, None, delay=2, **kw)
    assert np.all(td2[0, :2] == 0)
    np.testing.assert_allclose(td2[0, 2], td0[0, 0])


def test_cancelling_speed_and_limits(setup):
    speed = st.cancelling_joint_speed("J+B", setup)
    np.testing.assert_allclose(speed, 1.1 * np.abs(ex.disturbance_map("J+B")[:, 0]))
    assert np.max(speed / st.SMART5_SIX_JOINT_SPEED_LIMITS) > 1.5      # J+ B omega cannot be cancelled at s = 1


def test_perturbed_robots_are_seeded_and_sized(setup):
    a = st.perturbed_robots(setup.robot, 3, seed=7, length_sd=1e-3, angle_sd=np.deg2rad(0.1))
    b = st.perturbed_robots(setup.robot, 3, seed=7, length_sd=1e-3, angle_sd=np.deg2rad(0.1))
    for ra, rb in zip(a, b):
        np.testing.assert_array_equal(ra.d, rb.d)
    dev = np.concatenate([r.d - setup.robot.d for r in a] + [r.a - setup.robot.a for r in a])
    assert 1e-4 < np.std(dev) < 3e-3
    assert np.all(a[0].joint_types == setup.robot.joint_types) and a[0].convention == setup.robot.convention


def test_effort_ratios():
    t = np.linspace(0, 1, 101)
    a = np.ones((101, 6))
    r = st.effort_ratios(t, a, 2 * a)
    assert r["peak"] == pytest.approx(2) and r["energy"] == pytest.approx(4) and r["integral"] == pytest.approx(2)


def test_pose_errors(setup):
    y = algebra.from_rotation_translation(algebra.quaternion_from_axis_angle([0, 0, 1], 0.01), [0.0, 0.002, 0.0])
    x = algebra.mul(setup.x_d, y)
    dp, ang = st.pose_errors(x, setup.x_d)
    assert dp == pytest.approx(0.002, rel=1e-9) and ang == pytest.approx(0.01, rel=1e-9)


# --- bad input ------------------------------------------------------------------------------------

def test_bad_input(setup):
    design = ex.corollary1_design(ex.ALPHA)
    args = (setup.robot, design, setup.q_desired, setup.x_d, setup.B, None)
    with pytest.raises(ValueError, match="h"):
        st.sampled_batch(*args, h=0.0, t1=1.0)
    with pytest.raises(ValueError, match="delay"):
        st.sampled_batch(*args, h=1e-3, t1=1.0, delay=-1)
    with pytest.raises(ValueError, match="delay"):
        st.sampled_batch(*args, h=1e-3, t1=1.0, delay=0.5)
    with pytest.raises(ValueError, match="joint_speed_limit"):
        st.sampled_batch(*args, h=1e-3, t1=1.0, joint_speed_limit=[1, 1, 1, 0, 1, 1])
    with pytest.raises(ValueError, match="encoder_noise"):
        st.sampled_batch(*args, h=1e-3, t1=1.0, encoder_noise=np.nan)
    with pytest.raises(ValueError, match="injection"):
        st.injection_matrix(setup.robot, setup.q_desired, setup.x_d, setup.B, "magic")
    with pytest.raises(ValueError, match="pure"):
        st.injection_matrix(setup.robot, setup.q_desired, setup.x_d, setup.B, "twist-base")
    with pytest.raises(ValueError, match="length_sd"):
        st.perturbed_robots(setup.robot, 2, seed=1, length_sd=-1.0)
    with pytest.raises(ValueError, match="angle_sd"):
        st.perturbed_robots(setup.robot, 2, seed=1, angle_sd=np.inf)
    with pytest.raises(ValueError, match="n must be"):
        st.random_base_frames(0, seed=1)


def test_reference_sampled_arm_matches_the_compiled_one(setup):
    # the NumPy reference and the compiled sampled loop are two implementations of the same update
    design = ex.corollary1_design(ex.ALPHA)
    lim = st.SMART5_SIX_JOINT_SPEED_LIMITS
    kw = dict(h=2.5e-4, t1=0.05, delay=1, joint_speed_limit=lim)
    t, q, e, td = sampled_arm_reference(setup.robot, design, setup.q_init, setup.x_d, setup.B, setup.omega, **kw)
    run = closedloop.simulate_sampled_batch(setup.robot, design, setup.q_init, setup.x_d, setup.B, setup.omega, **kw)
    np.testing.assert_allclose(run.q[0], q[0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(run.theta_dot[0][:-1], td[0][:-1], rtol=0, atol=1e-8)


def test_run_summary_reports_ratio_pose_error_and_settling(setup):
    """run_summary against the one-run functions it batches, with a settled, an unsettled and a diverged run."""
    from dqlib import noise_to_error_ratio

    t = np.linspace(0.0, 1.0, 201)
    rng = np.random.default_rng(8)
    q = setup.q_desired + 1e-3 * rng.normal(size=(3, t.size, 6))
    x = setup.robot.fkm(q)
    e = 1e-3 * rng.normal(size=(3, t.size, 8))
    e[1, -1] = 0.5                                   # not settled in the window
    e[2, 50:] = np.nan                               # diverged
    x[2, 50:] = np.nan
    w = np.cos(5 * t)[:, None]
    out = st.run_summary(t, e, x, setup.x_d, w, window=0.2)
    assert out["stable"].tolist() == [True, False, False]
    assert out["ratio"][0] == pytest.approx(noise_to_error_ratio(t, e[0], w), rel=1e-13)
    assert out["ratio"][1] == pytest.approx(noise_to_error_ratio(t, e[1], w), rel=1e-13)
    assert np.isinf(out["ratio"][2]) and np.isinf(out["pos_mm"][2]) and np.isinf(out["rot_deg"][2])
    dp, ang = st.pose_errors(x[0, t >= 0.8], setup.x_d)
    assert out["pos_mm"][0] == pytest.approx(1e3 * dp.max(), rel=1e-13)
    assert out["rot_deg"][0] == pytest.approx(np.degrees(ang.max()), rel=1e-13)


def test_nearby_starts_tell_an_erratic_run_from_a_smooth_one(setup):
    """A saturated arm that cannot hold the target scatters from starts 1e-10 rad apart; a stable loop does not."""
    starts = st.nearby_starts(setup.q_desired, 3, seed=1)
    assert starts.shape == (3, 6) and np.array_equal(starts[0], setup.q_desired)
    assert 0 < np.abs(starts[1:] - setup.q_desired).max() < 1e-8
    cor = ex.corollary1_design(ex.ALPHA)
    ratios = {}
    for scale in (0.5, 4.0):
        run = closedloop.simulate_sampled_batch(setup.robot, [cor] * 3, starts, setup.x_d, setup.B, setup.omega,
                                                h=2.5e-4, t1=4.0, joint_speed_limit=scale * st.SMART5_SIX_JOINT_SPEED_LIMITS,
                                                store=("e",))
        w = setup.disturbance_amplitude * np.cos(setup.disturbance_frequency * run.t)[:, None]
        ratios[scale] = dqlib.noise_to_error_ratios(run.t, run.e, w)
    assert st.value_if_robust(ratios[0.5]) is None and ratios[0.5].min() > 10 * ex.GAMMA
    assert st.value_if_robust(ratios[4.0]) == pytest.approx(ratios[4.0][0], rel=0)
    assert st.value_if_robust([np.inf, np.inf]) == np.inf and st.value_if_robust([1.0, np.inf]) is None
    assert st.value_if_robust([1.0, np.nan]) is None
    with pytest.raises(ValueError, match="copies"):
        st.nearby_starts(setup.q_desired, 1)
    with pytest.raises(ValueError, match="one value per start"):
        st.value_if_robust([1.0])
