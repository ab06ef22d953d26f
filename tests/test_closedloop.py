"""The compiled closed loops (dqlib.closedloop) against the reference path and the linear error model."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from dqlib import BaselineController, HInfController, closed_form_gain, noise_to_error_ratio, section_v
from dqlib.closedloop import (simulate_robot_batch, simulate_robot_fast, simulate_sampled,
                              simulate_sampled_batch)
from dqlib.experiment import ALPHA, CosineDisturbance, time_grid
from dqlib.simulation import simulate_robot

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def s():
    return section_v()


@pytest.fixture(scope="module")
def ctrl(s):
    return HInfController(closed_form_gain(s.Bw, s.gamma, ALPHA))


def test_fast_path_matches_tight_radau_reference(s, ctrl):
    """Section V from x_init (transient + disturbance): |q_fast - q_Radau(1e-12)| <= 1e-8 |q|."""
    t = time_grid(3.0, 1e-3)
    ref = simulate_robot(s.robot, ctrl, s.q_init, s.x_d, s.B, s.omega, t, method="Radau", rtol=1e-12, atol=1e-14)
    fast = simulate_robot_fast(s.robot, ctrl, s.q_init, s.x_d, s.B, s.omega, t)
    scale = np.abs(ref.q).max()
    assert np.abs(fast.q - ref.q).max() <= 1e-8 * scale
    assert np.abs(fast.e - ref.e).max() <= 1e-8 * np.abs(ref.e).max()
    assert np.abs(fast.theta_dot - ref.theta_dot).max() <= 1e-8 * np.abs(ref.theta_dot).max()
    dist, dist_ref = fast.info["theta_dot_disturbance"], ref.info["theta_dot_disturbance"]
    assert np.abs(dist - dist_ref).max() <= 1e-7 * np.abs(dist_ref).max()


def test_fast_path_matches_reference_section_v_ratio(s, ctrl):
    """The 10 s zero-initial-error run: the noise-to-error ratio of both paths agrees to 1e-6."""
    t = time_grid(10.0, 1e-3)
    ref = simulate_robot(s.robot, ctrl, s.q_desired, s.x_d, s.B, s.omega, t)
    fast = simulate_robot_fast(s.robot, ctrl, s.q_desired, s.x_d, s.B, s.omega, t)
    r_ref, r_fast = (noise_to_error_ratio(tr.t, tr.e, tr.omega) for tr in (ref, fast))
    assert abs(r_fast - r_ref) <= 1e-6 * r_ref
    assert np.abs(fast.q - ref.q).max() <= 2e-8


def test_near_singularity(s, ctrl):
    """Wrist almost stretched (q5 = 0.05 rad): both paths agree; exactly singular: a clear error."""
    q0 = s.q_desired.copy()
    q0[4] = 0.05
    t = time_grid(1.0, 1e-3)
    ref = simulate_robot(s.robot, ctrl, q0, s.x_d, s.B, s.omega, t, rtol=1e-11, atol=1e-13)
    fast = simulate_robot_fast(s.robot, ctrl, q0, s.x_d, s.B, s.omega, t, rtol=1e-11, atol=1e-13)
    assert np.abs(fast.q - ref.q).max() <= 1e-8
    q0[4] = 0.0
    for fn in (simulate_robot, simulate_robot_fast):
        with pytest.raises(ValueError, match="q0.*singular"):
            fn(s.robot, ctrl, q0, s.x_d, s.B, s.omega, t)


@pytest.mark.parametrize("injection", ["J+B", "N+Bw", "twist-base", "twist-tool", "joint"])
def test_injections_match_reference(s, ctrl, injection):
    B = {"twist-base": np.array([0, 0.3, 0, 0.1, 0, 0.02, 0.05, 0.0]),
         "twist-tool": np.array([0, 0.3, 0, 0.1, 0, 0.02, 0.05, 0.0]),
         "joint": np.full(6, 0.1)}.get(injection, s.B)
    t = time_grid(1.0, 1e-3)
    for c in (ctrl, BaselineController(500.0)):
        ref = simulate_robot(s.robot, c, s.q_init, s.x_d, B, s.omega, t, injection=injection,
                             rtol=1e-11, atol=1e-13)
        fast = simulate_robot_fast(s.robot, c, s.q_init, s.x_d, B, s.omega, t, injection=injection,
                                   rtol=1e-11, atol=1e-13)
        assert np.abs(fast.q - ref.q).max() <= 1e-8
        d, dr = fast.info["theta_dot_disturbance"], ref.info["theta_dot_disturbance"]
        assert np.abs(d - dr).max() <= 1e-7 * max(np.abs(dr).max(), 1e-12)


def test_batch_of_random_targets_matches_reference(s, ctrl):
    rng = np.random.default_rng(13)
    N = 4
    q_target = s.q_desired + rng.uniform(-0.3, 0.3, (N, 6))
    x_d = s.robot.fkm(q_target)
    q0 = q_target + rng.uniform(-0.2, 0.2, (N, 6))
    t = time_grid(1.0, 1e-2)
    omegas = [CosineDisturbance(a, 5.0) for a in rng.uniform(0.5, 1.5, N)]
    gains = np.stack([ctrl.K * f for f in rng.uniform(0.5, 1.5, N)])
    batch = simulate_robot_batch(s.robot, gains, q0, x_d, s.B, omegas, t, rtol=1e-11, atol=1e-13)
    for i in range(N):
        ref = simulate_robot(s.robot, gains[i], q0[i], x_d[i], s.B, omegas[i], t, rtol=1e-11, atol=1e-13)
        assert np.abs(batch.q[i] - ref.q).max() <= 1e-8
        assert np.allclose(batch.omega[i], ref.omega, rtol=1e-14, atol=1e-14)
    one = simulate_robot_fast(s.robot, gains[1], q0[1], x_d[1], s.B, omegas[1], t, rtol=1e-11, atol=1e-13)
    assert np.array_equal(one.q, batch.q[1])          # the same compiled run


def test_batch_base_frames_and_model_robot(s, ctrl):
    """A moved base as data equals a robot built with that base; a model_robot equal to the robot changes nothing."""
    from dqlib import SerialManipulator, normalize

    base = normalize(np.array([0.9, 0.1, 0.2, 0.3, 0.05, -0.02, 0.1, 0.0]))
    moved = SerialManipulator(np.vstack([s.robot.theta, s.robot.d, s.robot.a, s.robot.alpha]),
                              convention=s.robot.convention, base=base, effector=s.robot.effector)
    x_d = moved.fkm(s.q_desired)
    t = time_grid(0.5, 1e-2)
    b = simulate_robot_batch(s.robot, ctrl, s.q_init, x_d, s.B, s.omega, t, base=base[None, :])
    ref = simulate_robot_fast(moved, ctrl, s.q_init, x_d, s.B, s.omega, t)
    assert np.array_equal(b.q[0], ref.q)
    m = simulate_robot_batch(s.robot, ctrl, s.q_init, s.x_d, s.B, s.omega, t, model_robot=[s.robot])
    plain = simulate_robot_fast(s.robot, ctrl, s.q_init, s.x_d, s.B, s.omega, t)
    assert np.allclose(m.q[0], plain.q, rtol=0, atol=1e-12)


def _central_jacobian(fn, q, h=1e-6):
    cols = []
    for j in range(q.size):
        dq = np.zeros_like(q)
        dq[j] = h
        cols.append((fn(q + dq) - fn(q - dq)) / (2 * h))
    return np.stack(cols, axis=-1)


@pytest.mark.parametrize("convention", ["standard", "modified"])
def test_chain_second_derivatives_match_central_differences(convention):
    """d J_i / d q_j = 0.5 l_min(i,j) J_max(i,j) (the closed-form Jacobian's Hessian), prismatic joints too."""
    from dqlib import _loop_kernels as lk
    from test_kinematics import random_arm

    robot, rng = random_arm(7, convention, n=5, with_prismatic=True)
    n = robot.dof
    for _ in range(3):
        q = rng.uniform(-1, 1, n)
        x, J = robot.fkm(q), np.ascontiguousarray(robot.pose_jacobian(q))
        H = np.empty((8, n, n))
        lk._hessian(x, J, np.empty((n, 8)), np.empty(8), np.empty(8), H)
        ref = _central_jacobian(robot.pose_jacobian, q)
        assert np.abs(H - ref).max() <= 1e-8 * np.abs(ref).max()
        assert np.array_equal(H, H.transpose(0, 2, 1))


@pytest.mark.parametrize("injection", ["J+B", "N+Bw", "twist-base", "twist-tool", "joint"])
@pytest.mark.parametrize("model_error", [False, True])
def test_closed_form_rhs_jacobian_matches_central_differences(s, ctrl, injection, model_error):
    """The Jacobian Rodas4P2 uses (jacobian="exact") against central differences of the compiled right-hand side."""
    from dqlib import _loop_kernels as lk, closedloop as cl
    from dqlib.studies import perturbed_robots

    rng = np.random.default_rng(5)
    B = {"joint": rng.normal(size=(6, 1)), "twist-base": np.array([[0, 1.0, 0.3, 0, 0, 0.2, 0.1, 0.4]]).T,
         "twist-tool": np.array([[0, 0.2, -0.5, 0.1, 0, 0.3, 0.0, -0.2]]).T}.get(injection, s.B)
    model = perturbed_robots(s.robot, 1, seed=3, length_sd=1e-2, angle_sd=1e-2)[0] if model_error else None
    P, _, _ = cl._single_prepare(s.robot, ctrl, s.q_init, s.x_d, B, s.omega, time_grid(1.0, 0.1), injection, model)
    p = cl._params(P, 0)
    w = lk._workspace(6)

    def rhs(q, t=0.7):
        f = np.empty(6)
        lk._rhs(t, np.ascontiguousarray(q), p, w, f, np.empty(6), np.empty(6))
        return f

    for _ in range(3):
        q = s.q_init + 0.1 * rng.normal(size=6)
        Jm = np.empty((6, 6))
        assert lk._jacobian_exact(0.7, q, p, Jm, lk._exact_workspace(6))
        ref = _central_jacobian(rhs, q)
        assert np.abs(Jm - ref).max() <= 1e-7 * np.abs(ref).max()


def test_exact_and_finite_difference_jacobians_give_the_same_run(s, ctrl):
    """Both Jacobians drive Rodas4P2 to the same trajectory (they differ by the difference quotient's error)."""
    t = time_grid(2.0, 1e-2)
    exact = simulate_robot_fast(s.robot, ctrl, s.q_init, s.x_d, s.B, s.omega, t, jacobian="exact")
    fd = simulate_robot_fast(s.robot, ctrl, s.q_init, s.x_d, s.B, s.omega, t, jacobian="fd")
    assert np.abs(exact.q - fd.q).max() <= 1e-8 * np.abs(fd.q).max()
    assert exact.info["nfev"] < fd.info["nfev"] / 1.5          # no n extra right-hand sides per step


def test_a_redundant_arm_falls_back_to_difference_quotients():
    """A 7-joint arm (J^T J singular everywhere): the exact Jacobian declines and the run still converges."""
    from arms import seven_joint_case

    arm, q_d, x_d, B, controller = seven_joint_case()
    t = np.concatenate([[0.0], np.geomspace(1e-5, 0.2, 60)])
    fast = simulate_robot_fast(arm, controller, q_d + 0.2, x_d, B, section_v().omega, t)
    ref = simulate_robot(arm, controller, q_d + 0.2, x_d, B, section_v().omega, t, method="Radau", rtol=1e-11,
                         atol=1e-13)
    assert fast.info["nfev"] > 7 * fast.info["njev"]          # difference quotients were used
    assert np.abs(fast.q - ref.q).max() <= 1e-7 * np.abs(ref.q).max()


_THREADS_SCRIPT = textwrap.dedent("""
    import sys, numpy as np
    from dqlib import HInfController, closed_form_gain, section_v
    from dqlib.closedloop import simulate_robot_batch, simulate_robot_fast, simulate_sampled_batch
    from dqlib.experiment import ALPHA, time_grid
    s = section_v(); c = HInfController(closed_form_gain(s.Bw, s.gamma, ALPHA))
    rng = np.random.default_rng(1)
    q0 = s.q_desired + rng.uniform(-0.2, 0.2, (6, 6))
    out = {}
    for th in (1, 2):
        b = simulate_robot_batch(s.robot, c, q0, s.x_d, s.B, s.omega, time_grid(0.5, 1e-2), threads=th)
        d = simulate_sampled_batch(s.robot, c, q0, s.x_d, s.B, s.omega, h=1e-3, t1=0.5, encoder_noise=1e-4,
                                   seed=3, threads=th)
        f = simulate_robot_fast(s.robot, c, s.q_init, s.x_d, s.B, s.omega, time_grid(0.5, 1e-3), threads=th)
        out[th] = (b.q, d.q, b.info["threads"], f.e, f.theta_dot, f.info["threads"])
    assert out[2][2] == 2 and out[2][5] == 2, out[2]
    assert all(np.array_equal(a, b) for a, b in zip(out[1][:2] + out[1][3:5], out[2][:2] + out[2][3:5]))
    print("identical")
""")


def test_results_do_not_depend_on_the_thread_count():
    env = dict(os.environ, NUMBA_NUM_THREADS="2", PYTHONPATH=str(ROOT))
    res = subprocess.run([sys.executable, "-c", _THREADS_SCRIPT], env=env, capture_output=True, text=True,
                         timeout=1200)
    assert res.returncode == 0, res.stderr[-3000:]
    assert "identical" in res.stdout


def test_a_resumed_integration_takes_the_same_steps(s, ctrl):
    """rodas_resume stopped at uneven output indices and continued: the same grid bit for bit, the same counts."""
    from dqlib import _loop_kernels as lk, closedloop as cl

    t = time_grid(2.0, 1e-3)
    P, t, _ = cl._single_prepare(s.robot, ctrl, s.q_init, s.x_d, s.B, s.omega, t, "J+B", None)
    p = cl._params(P, 0)
    settings = (1e-8, 1e-10, cl._initial_step(t), np.inf, 100000, 2)
    whole = np.empty((t.size, 6))
    once = lk.rodas(P["q0"][0], t, p, *settings, whole, 2)
    pieces = np.full((t.size, 6), np.nan)
    S = np.zeros(lk.STATE_HEAD + 6)
    for k_stop in (2, 3, 50, 51, 700, t.size):
        st = lk.rodas_resume(P["q0"][0], t, p, *settings, pieces, 2, k_stop, S)
        assert st[0] == lk.OK and not np.isnan(pieces[:k_stop]).any()
    assert np.array_equal(pieces, whole)
    assert st == once


_FORK_SCRIPT = textwrap.dedent("""
    import os
    import numpy as np
    from dqlib import HInfController, closed_form_gain
    from dqlib.closedloop import simulate_robot_fast
    from dqlib.experiment import ALPHA, section_v, time_grid
    s = section_v()
    c = HInfController(closed_form_gain(s.Bw, s.gamma, ALPHA))
    run = lambda: simulate_robot_fast(s.robot, c, s.q_init, s.x_d, s.B, s.omega, time_grid(0.3, 1e-3), threads=2)
    a = run()                       # starts the output thread
    pid = os.fork()
    if pid == 0:                    # the child has the executor object but not its thread
        os._exit(0 if np.array_equal(run().q, a.q) else 3)
    print("child", os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1]))
""")


@pytest.mark.skipif(not hasattr(os, "fork"), reason="no fork on this platform")
@pytest.mark.parametrize("T", [1, 2, 63, 64, 65, 700, 10001])
def test_pipeline_segments_cover_the_grid_on_whole_blocks(T):
    from dqlib import _loop_kernels as lk
    from dqlib.closedloop import _segments

    segments = _segments(T)
    assert segments[0][0] == 0 and segments[-1][2] == T
    for (k0, half, k1), nxt in zip(segments, segments[1:] + [(T, T, T)]):
        assert k0 < k1 and k0 <= half <= k1 and nxt[0] == k1
        assert k0 % lk.LANES == 0 and (half % lk.LANES == 0 or half == T)


def test_a_forked_child_gets_its_own_output_thread():
    env = dict(os.environ, NUMBA_NUM_THREADS="2", PYTHONPATH=str(ROOT))
    res = subprocess.run([sys.executable, "-c", _FORK_SCRIPT], env=env, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-3000:]
    assert "child 0" in res.stdout


def test_compiled_bdf_matches_radau_and_scipys_bdf(s, ctrl):
    """method="BDF" (scipy's BDF ported): within 1e-8 |q| of Radau at rtol 1e-9, and scipy's own BDF at
    the same tolerances takes about as many right-hand sides (the port is the same method)."""
    t = time_grid(3.0, 1e-3)
    args = (s.robot, ctrl, s.q_init, s.x_d, s.B, s.omega, t)
    ref = simulate_robot(*args, method="Radau", rtol=1e-12, atol=1e-14)
    fast = simulate_robot_fast(*args, method="BDF", rtol=1e-9, atol=1e-11)
    assert np.abs(fast.q - ref.q).max() <= 1e-8 * np.abs(ref.q).max()
    assert np.abs(fast.theta_dot - ref.theta_dot).max() <= 1e-8 * np.abs(ref.theta_dot).max()
    scipy_bdf = simulate_robot(*args, method="BDF", rtol=1e-9, atol=1e-11)
    assert 0.8 <= fast.info["nfev"] / scipy_bdf.info["nfev"] <= 1.25, (fast.info["nfev"], scipy_bdf.info["nfev"])
    two = simulate_robot_fast(*args, method="BDF", rtol=1e-9, atol=1e-11, threads=2)
    assert np.array_equal(two.q, fast.q) and np.array_equal(two.theta_dot, fast.theta_dot)


def test_a_resumed_bdf_integration_takes_the_same_steps(s, ctrl):
    from dqlib import _bdf_kernel as bk, closedloop as cl

    P, t, _ = cl._single_prepare(s.robot, ctrl, s.q_init, s.x_d, s.B, s.omega, time_grid(2.0, 1e-3), "J+B", None)
    p = cl._params(P, 0)
    settings = (1e-9, 1e-11, cl._initial_step(t), np.inf, 100000, 2)
    whole = np.empty((t.size, 6))
    once = bk.bdf_resume(P["q0"][0], t, p, *settings, whole, t.size, bk.bdf_state(6))
    pieces = np.full((t.size, 6), np.nan)
    state = bk.bdf_state(6)
    for k_stop in (2, 3, 50, 51, 700, t.size):
        st = bk.bdf_resume(P["q0"][0], t, p, *settings, pieces, k_stop, state)
        assert st[0] == 0 and not np.isnan(pieces[:k_stop]).any()
    assert np.array_equal(pieces, whole)
    assert st == once


def test_a_failure_on_two_threads_is_an_error_not_a_hang(s, ctrl):
    t = time_grid(1.0, 1e-3)
    with pytest.raises(ValueError, match="max_steps"):
        simulate_robot_fast(s.robot, ctrl, s.q_init, s.x_d, s.B, s.omega, t, max_steps=100, threads=2)


def test_discrete_loop_converges_to_the_continuous_loop(s, ctrl):
    """Euler at period h is first order: the gap to the continuous loop halves with h."""
    q0 = s.q_desired + 0.01
    gaps = []
    for h in (4e-5, 2e-5):
        d = simulate_sampled(s.robot, ctrl, q0, s.x_d, s.B, s.omega, h=h, t1=0.5)
        k = int(round(1e-3 / h))
        f = simulate_robot_fast(s.robot, ctrl, q0, s.x_d, s.B, s.omega, d.t[::k], rtol=1e-10, atol=1e-12)
        gaps.append(np.abs(d.q[::k] - f.q).max())
    assert gaps[1] < 1e-4
    assert 1.8 < gaps[0] / gaps[1] < 2.2


def test_discrete_loop_near_the_target_is_the_linear_error_model(s, ctrl):
    """Small error, no disturbance, injection-free: e_{k+1} = (I - h N N^+ K) e_k to first order in e."""
    J = s.robot.pose_jacobian(s.q_desired)
    T, K = ctrl.law_matrices(s.x_d)
    N = T @ J
    q0 = s.q_desired + 1e-7 * np.arange(1, 7)
    h = 2e-4
    d = simulate_sampled(s.robot, ctrl, q0, s.x_d, s.B, None, h=h, t1=20 * h)
    A = np.eye(8) - h * N @ np.linalg.pinv(N) @ K
    e = d.e[0].copy()
    for k in range(1, 21):
        e = A @ e
        assert np.allclose(d.e[k], e, rtol=0, atol=1e-5 * np.abs(d.e[0]).max())


def _diverges(s, ctrl, h, steps=4000):
    q0 = s.q_desired + 1e-6
    d = simulate_sampled(s.robot, ctrl, q0, s.x_d, s.B, None, h=h, t1=steps * h)
    return d.info["diverged"] or np.abs(d.e[-1]).max() > np.abs(d.e[0]).max()


def test_stability_limit_on_h_matches_the_linearised_arm(s, ctrl):
    """The arm's discrete loop is stable iff h < 2 / lambda_max(N^+ K N) at theta_d (to 1 %); the error
    model's limit 2 / lambda_max(K) is smaller (the arm's six joints do not excite K's largest modes)."""
    J = s.robot.pose_jacobian(s.q_desired)
    T, K = ctrl.law_matrices(s.x_d)
    N = T @ J
    h_star = 2.0 / np.linalg.eigvals(np.linalg.pinv(N) @ K @ N).real.max()
    assert not _diverges(s, ctrl, 0.99 * h_star)
    assert _diverges(s, ctrl, 1.01 * h_star)
    assert 2.0 / np.linalg.eigvals(K).real.max() < h_star


def test_authors_2013_per_call_update_is_h_equal_one(s, ctrl):
    """theta <- theta + N^+ K e per call (the 2013 C++ code): h = 1; at gamma = 0.002 it blows up at once."""
    q0 = s.q_desired + 1e-3
    d = simulate_sampled(s.robot, ctrl, q0, s.x_d, s.B, None, h=1.0, t1=3.0)
    x, J = s.robot.fkm_and_jacobian(q0)
    T, K = ctrl.law_matrices(s.x_d)
    step = np.linalg.pinv(T @ J) @ K @ T @ (s.x_d - x)
    assert np.allclose(d.q[1], q0 + step, rtol=1e-9)
    assert np.abs(d.e[2]).max() > 10 * np.abs(d.e[0]).max() or d.info["diverged"]


def test_sampled_delay_saturation_noise(s, ctrl):
    lim = np.full(6, 2.0)
    d = simulate_sampled(s.robot, ctrl, s.q_init, s.x_d, s.B, s.omega, h=1e-3, t1=0.2, delay=2, hold="zoh",
                         joint_speed_limit=lim)
    assert np.all(np.abs(d.theta_dot) <= lim + 1e-15)
    assert np.all(d.theta_dot[:2] == 0)           # nothing has arrived during the first two periods
    a = simulate_sampled(s.robot, ctrl, s.q_init, s.x_d, s.B, s.omega, h=1e-3, t1=0.2, encoder_noise=1e-4, seed=5)
    b = simulate_sampled(s.robot, ctrl, s.q_init, s.x_d, s.B, s.omega, h=1e-3, t1=0.2, encoder_noise=1e-4, seed=5)
    c = simulate_sampled(s.robot, ctrl, s.q_init, s.x_d, s.B, s.omega, h=1e-3, t1=0.2, encoder_noise=1e-4, seed=6)
    assert np.array_equal(a.q, b.q) and not np.array_equal(a.q, c.q)


def test_sampled_zoh_with_joint_disturbance_is_exact_in_the_open_loop(s):
    """K -> 0, joint injection: theta(t) = theta0 + b sin(w t) / w, integrated by the hold's RK4 substeps."""
    c = HInfController(1e-12 * np.eye(8))
    b = np.full(6, 0.1)
    d = simulate_sampled(s.robot, c, s.q_init, s.x_d, b, s.omega, h=1e-2, t1=1.0, hold="zoh", injection="joint",
                         substeps=8)
    exact = s.q_init + np.outer(1.1 * np.sin(5.0 * d.t) / 5.0, b)
    assert np.allclose(d.q, exact, rtol=0, atol=1e-9)


def test_bad_inputs(s, ctrl):
    t = time_grid(0.1, 1e-2)
    R, q, x, B, w = s.robot, s.q_init, s.x_d, s.B, s.omega
    with pytest.raises(ValueError, match="injection"):
        simulate_robot_fast(R, ctrl, q, x, B, w, t, injection="J+")
    with pytest.raises(ValueError, match="injection"):
        simulate_robot(R, ctrl, q, x, B, w, t, injection="tool")
    with pytest.raises(ValueError, match="q0"):
        simulate_robot_fast(R, ctrl, np.zeros(5), x, B, w, t)
    with pytest.raises(ValueError, match="q0"):
        simulate_robot_fast(R, ctrl, np.full(6, np.nan), x, B, w, t)
    with pytest.raises(ValueError, match="x_d"):
        simulate_robot_batch(R, ctrl, q, 2 * x, B, w, t)
    with pytest.raises(ValueError, match=r"method must be one of \('Rodas4', 'Rodas4P', 'Rodas4P2'\)"):
        simulate_robot_batch(R, ctrl, q, x, B, w, t, method="BDF")      # the batch is Rosenbrock only
    with pytest.raises(ValueError, match="method must be one of .*'BDF'"):
        simulate_robot_fast(R, ctrl, q, x, B, w, t, method="bdf")
    with pytest.raises(ValueError, match="q0.*controllers|controllers.*q0|stacks"):
        simulate_robot_batch(R, [ctrl] * 3, np.tile(q, (2, 1)), x, B, w, t)
    with pytest.raises(ValueError, match="t_eval"):
        simulate_robot_batch(R, ctrl, q, x, B, w, t[::-1])
    with pytest.raises(ValueError, match="B"):
        simulate_robot_fast(R, ctrl, q, x, np.ones(6), w, t)
    with pytest.raises(ValueError, match="pure dual quaternions"):
        simulate_robot_fast(R, ctrl, q, x, np.ones(8), w, t, injection="twist-base")
    with pytest.raises(TypeError, match="omega"):
        simulate_robot_fast(R, ctrl, q, x, B, lambda ti: np.ones(1), t)
    with pytest.raises(TypeError, match="Design|gain"):
        simulate_robot_fast(R, 3.0, q, x, B, w, t)
    with pytest.raises(ValueError, match="rtol"):
        simulate_robot_fast(R, ctrl, q, x, B, w, t, rtol=0.0)
    with pytest.raises(ValueError, match="threads"):
        simulate_robot_batch(R, ctrl, q, x, B, w, t, threads=0)
    with pytest.raises(ValueError, match="Rodas4P2 integrator failed.*tolerances"):
        simulate_robot_fast(R, ctrl, q, x, B, w, t, max_steps=3)
    kw = dict(h=1e-3, t1=0.01)
    for bad, match in (({"h": 0.0}, "h must"), ({"h": -1e-3}, "h must"), ({"t1": np.inf}, "t1"),
                       ({"h": 3e-3, "t1": 0.01}, "whole number of periods"), ({"delay": -1}, "delay"),
                       ({"delay": 1.5}, "delay"), ({"joint_speed_limit": 0.0}, "joint_speed_limit"),
                       ({"joint_speed_limit": -np.ones(6)}, "joint_speed_limit"),
                       ({"encoder_noise": np.nan}, "encoder_noise"), ({"encoder_noise": -1.0}, "encoder_noise"),
                       ({"encoder_noise": 1e-3}, "seed"), ({"hold": "foh"}, "hold")):
        with pytest.raises(ValueError, match=match):
            simulate_sampled(R, ctrl, q, x, B, w, **{**kw, **bad})


def test_reference_path_errors_name_the_culprit(s, ctrl):
    t = time_grid(0.05, 1e-2)
    for bad in (lambda ti: None, lambda ti: np.array([np.nan]), lambda ti: np.ones(3)):
        with pytest.raises(ValueError, match="omega"):
            simulate_robot(s.robot, ctrl, s.q_init, s.x_d, s.B, bad, t)


def test_a_run_driven_into_a_singular_configuration_is_flagged_not_hidden(s, ctrl):
    """From this start the law drives the arm into a singular configuration within a millisecond: the joint
    speed grows without bound, the step size collapses, and scipy's Radau gives up there too (an independent
    check that the blow-up is the loop's, not the compiled integrator's)."""
    blows_up = np.random.default_rng(20132).uniform(-np.pi, np.pi, size=(5, 6))[4]
    t = np.concatenate([[0.0], np.geomspace(1e-6, 0.1, 20)])
    r = simulate_robot_batch(s.robot, ctrl, np.stack([blows_up, s.q_init]), s.x_d, s.B, None, t, store=("e",),
                             on_failure="nan")
    assert r.info["failed"].tolist() == [0]
    assert np.isnan(r.q[0, -1]).all() and np.isnan(r.e[0, -1]).all() and np.isfinite(r.q[1]).all()
    assert r.info["t_reached"][0] < 1e-3 and r.info["t_reached"][1] == t[-1]
    with pytest.raises(ValueError, match=r"failed in run\(s\) \[0\].*step size fell below"):
        simulate_robot_batch(s.robot, ctrl, np.stack([blows_up, s.q_init]), s.x_d, s.B, None, t, store=())
    with pytest.raises(ValueError, match="Radau failed"):
        simulate_robot(s.robot, ctrl, blows_up, s.x_d, s.B, CosineDisturbance(0.0, 5.0), t[:12], method="Radau")
