"""The block-of-points output kernel (dqlib._lane_kernels) gives the one-point code's bits, case by case."""

import numpy as np
import pytest

import dqlib
from dqlib import BaselineController, HInfController, closed_form_gain, section_v
from dqlib import _lane_kernels as ln, _loop_kernels as lk, closedloop as cl
from dqlib.experiment import ALPHA, CosineDisturbance

INJECTIONS = ("J+B", "N+Bw", "twist-base", "twist-tool", "joint")


def _arm(convention, prismatic=False, d_scale=1.0):
    """Section V's arm (modified DH), or a PUMA-like arm in standard DH; optionally a prismatic last joint."""
    if convention == "modified":
        r = section_v().robot
        dh = [r.theta, r.d * d_scale, r.a, r.alpha]
        base, effector = r.base, r.effector
    else:
        pi = np.pi
        dh = [np.zeros(6), np.array([0.67, 0.0, 0.05, 0.43, 0.0, 0.1]) * d_scale,
              [0.0, 0.43, 0.02, 0.0, 0.0, 0.0], [pi / 2, 0.0, -pi / 2, pi / 2, -pi / 2, 0.0]]
        base = effector = None
    types = np.r_[np.zeros(5), 1.0] if prismatic else np.zeros(6)
    kw = {} if base is None else {"base": base, "effector": effector}
    return dqlib.SerialManipulator(np.vstack(dh + [types]), convention=convention, **kw)


def _configurations(s, count, singular_every=7, seed=0):
    rng = np.random.default_rng(seed)
    Q = s.q_desired + rng.uniform(-1.0, 1.0, (count, 6))
    Q[::singular_every, 4] = 0.0            # wrist singular: the pseudo-inverses fall back to the SVD there
    return np.ascontiguousarray(Q)


def _both(robot, controller, Q, s, injection, model_robot=None, flags=(True, True, True, True), k0=0, k1=None):
    rows = robot.dof if injection == "joint" else 8
    B = np.zeros((rows, 1))
    B[1 if injection in ("twist-base", "twist-tool") else 0, 0] = 0.3
    B[-1, 0] = 0.2
    t = np.linspace(0.0, 1.0, Q.shape[0])
    P, _, _ = cl._single_prepare(robot, controller, Q[1], robot.fkm(Q[2]), B,
                                 CosineDisturbance(1.0, 3.0), t, injection, model_robot)
    p = cl._params(P, 0)
    k1 = Q.shape[0] if k1 is None else k1
    n = robot.dof
    out = []
    for lanes in (False, True):
        arrays = [np.full((Q.shape[0], 8), -7.0), np.full((Q.shape[0], 8), -7.0), np.full((Q.shape[0], n), -7.0),
                  np.full((Q.shape[0], n), -7.0)]
        if lanes:
            used = lk.outputs_range(Q, t, p, *arrays, *flags, k0, k1)
        else:
            used = lk._output_points(Q, t, p, *arrays, *flags, k0, k1, lk._workspace(n), np.empty(n), np.empty(n))
        out.append((used, arrays))
    return out


def _assert_same_bits(pair):
    (u1, a1), (u2, a2) = pair
    assert u1 == u2
    for x, y in zip(a1, a2):
        assert np.array_equal(x, y), np.abs(x - y).max()


@pytest.mark.parametrize("injection", INJECTIONS)
@pytest.mark.parametrize("convention", ["standard", "modified"])
def test_blocks_give_the_one_point_bits(injection, convention):
    s = section_v()
    arm = _arm(convention)
    c = HInfController(closed_form_gain(s.Bw, s.gamma, ALPHA))
    pair = _both(arm, c, _configurations(s, 3 * ln.LANES + 5), s, injection)
    assert pair[0][0] > 0                   # the singular rows did use the SVD
    _assert_same_bits(pair)


@pytest.mark.parametrize("convention", ["standard", "modified"])
def test_a_controller_model_a_prismatic_joint_and_the_baseline(convention):
    s = section_v()
    arm = _arm(convention, prismatic=True)
    model = _arm(convention, prismatic=True, d_scale=1.01)
    Q = _configurations(s, 2 * ln.LANES + 3)
    for controller in (HInfController(closed_form_gain(s.Bw, s.gamma, ALPHA)), BaselineController(0.5)):
        _assert_same_bits(_both(arm, controller, Q, s, "J+B", model_robot=model))


@pytest.mark.parametrize("flags", [(True, False, False, False), (False, True, False, False),
                                   (False, False, True, False), (False, False, False, True),
                                   (False, False, False, False)])
def test_every_subset_of_outputs_and_a_partial_range(flags):
    s = section_v()
    c = HInfController(closed_form_gain(s.Bw, s.gamma, ALPHA))
    Q = _configurations(s, 3 * ln.LANES)
    _assert_same_bits(_both(s.robot, c, Q, s, "J+B", flags=flags, k0=5, k1=2 * ln.LANES + 9))


def test_a_seven_joint_arm():
    from arms import seven_joint_case

    arm, q_d, x_d, B, controller = seven_joint_case()
    s = section_v()
    rng = np.random.default_rng(3)
    Q = np.ascontiguousarray(q_d + rng.uniform(-0.5, 0.5, (ln.LANES + 4, 7)))
    t = np.linspace(0.0, 1.0, Q.shape[0])
    P, _, _ = cl._single_prepare(arm, controller, q_d, x_d, B, s.omega, t, "J+B", None)
    p = cl._params(P, 0)
    res = []
    for lanes in (False, True):
        arrays = [np.zeros((Q.shape[0], 8)), np.zeros((Q.shape[0], 8)), np.zeros((Q.shape[0], 7)),
                  np.zeros((Q.shape[0], 7))]
        if lanes:
            used = lk.outputs_range(Q, t, p, *arrays, True, True, True, True, 0, Q.shape[0])
        else:
            used = lk._output_points(Q, t, p, *arrays, True, True, True, True, 0, Q.shape[0], lk._workspace(7),
                                     np.empty(7), np.empty(7))
        res.append((used, arrays))
    assert res[0][0] == 2 * Q.shape[0]      # J^T J is singular for 7 joints: both pseudo-inverses use the SVD
    _assert_same_bits(res)
