"""Serial-manipulator kinematics (Section III): fkm against independent routes, the closed-form
pose Jacobian of eq. (2) against central finite differences, batching, and bad input.

Tolerances.  ``EPS`` is the float64 machine epsilon.

* fkm against the homogeneous-matrix product of the DH transforms, or against the
  NumPy product of ``dh2dq`` link poses: both routes round each of ~3n products
  (each entry a sum of <= 8 terms of size <= M, the bound below), so they agree to
  ``64 n EPS M``.
* Jacobian against central differences with step ``h``: as a function of one
  revolute joint angle ``q_i`` every entry of ``x`` is ``A cos(q_i/2) + B sin(q_i/2)``,
  so its third derivative is at most ``R/8`` with ``R = sqrt(A^2 + B^2) <= M``; for a
  prismatic joint ``x`` is affine in ``q_i`` and the third derivative is 0.  The
  central difference's truncation error is ``h^2/6 |x'''| <= h^2 M / 48``; each fkm
  entry carries a rounding error below ``16 n EPS M``, which the difference divides
  by ``h``.  So ``tol = M (h^2 / 48 + 16 n EPS / h)``, with
  ``M = 1 + (|base translation| + sum |a_i| + |d_i| + |q_i| (prismatic) + |effector translation|) / 2``
  bounding every entry of the unit dual quaternion (primary entries <= 1, dual
  entries <= |p|/2).
"""

import numpy as np
import pytest

import dqlib
from reference_formulas import rotation_matrix
from dqlib import PRISMATIC, REVOLUTE, SerialManipulator, dh2dq
from dqlib.algebra import _mul

EPS = np.finfo(float).eps
H = 1e-4          # central-difference step: h^2/48 ~ 2e-10 balances 16 n EPS / h ~ 2e-10 for n = 6


def homogeneous(x):
    return np.block([[rotation_matrix(dqlib.rotation(x)), dqlib.translation(x)[:, None]], [np.zeros((1, 3)), 1.0]])


def rot(axis, angle):
    c, s = np.cos(angle), np.sin(angle)
    m = np.eye(4)
    i, j = {"x": (1, 2), "z": (0, 1)}[axis]
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def trans(axis, length):
    m = np.eye(4)
    m["xyz".index(axis), 3] = length
    return m


def dh_matrix(theta, d, a, alpha, convention):
    """The textbook 4x4 DH transform (independent of the dual-quaternion code)."""
    if convention == "standard":
        return rot("z", theta) @ trans("z", d) @ trans("x", a) @ rot("x", alpha)
    return rot("x", alpha) @ trans("x", a) @ rot("z", theta) @ trans("z", d)


def random_arm(seed, convention, n=5, with_prismatic=True, frames=True):
    rng = np.random.default_rng(seed)
    dh = rng.uniform(-1, 1, (4, n))
    dh[[0, 3]] *= np.pi
    types = np.zeros(n)
    if with_prismatic:
        types[1::2] = PRISMATIC
    base = dqlib.random_unit(rng, translation_scale=0.5) if frames else None
    effector = dqlib.random_unit(rng, translation_scale=0.2) if frames else None
    robot = SerialManipulator(np.vstack([dh, types]), convention, base, effector)
    return robot, rng


def entry_bound(robot, q):
    """M of the module docstring: a bound on every entry of the poses along the chain."""
    reach = np.sum(np.abs(robot.a)) + np.sum(np.abs(robot.d)) + np.sum(np.abs(q) * (robot.joint_types == PRISMATIC))
    reach += np.linalg.norm(dqlib.translation(robot.base)) + np.linalg.norm(dqlib.translation(robot.effector))
    return 1.0 + 0.5 * reach


def central_differences(robot, q, h=H):
    columns = [(robot.fkm(q + h * e) - robot.fkm(q - h * e)) / (2 * h) for e in np.eye(robot.dof)]
    return np.stack(columns, axis=-1)


@pytest.mark.parametrize("convention", ["standard", "modified"])
@pytest.mark.parametrize("seed", range(8))
def test_fkm_matches_homogeneous_matrices(convention, seed):
    robot, rng = random_arm(seed, convention)
    q = rng.uniform(-np.pi, np.pi, robot.dof)
    t = homogeneous(robot.base)
    for i in range(robot.dof):
        theta, d = robot.theta[i], robot.d[i]
        if robot.joint_types[i] == PRISMATIC:
            d = d + q[i]
        else:
            theta = theta + q[i]
        t = t @ dh_matrix(theta, d, robot.a[i], robot.alpha[i], convention)
    t = t @ homogeneous(robot.effector)
    x = robot.fkm(q)
    m = entry_bound(robot, q)
    tol = 64 * robot.dof * EPS * m
    np.testing.assert_allclose(homogeneous(x), t, rtol=0, atol=tol)
    assert dqlib.is_unit(x)
    # and against the NumPy product of the link poses dh2dq (same algebra, other code path)
    links = [dh2dq(t_, d_, a_, al_, convention) for t_, d_, a_, al_ in
             zip(robot.theta + q * (robot.joint_types == REVOLUTE), robot.d + q * (robot.joint_types == PRISMATIC),
                 robot.a, robot.alpha)]
    pose = robot.base
    for link in links:
        pose = _mul(pose, link)
    np.testing.assert_allclose(x, _mul(pose, robot.effector), rtol=0, atol=tol)


@pytest.mark.parametrize("convention", ["standard", "modified"])
@pytest.mark.parametrize("seed", range(8))
def test_pose_jacobian_matches_central_differences(convention, seed):
    robot, rng = random_arm(seed, convention)
    q = rng.uniform(-np.pi, np.pi, robot.dof)
    m = entry_bound(robot, np.abs(q) + H)
    tol = m * (H**2 / 48 + 16 * robot.dof * EPS / H)
    np.testing.assert_allclose(robot.pose_jacobian(q), central_differences(robot, q), rtol=0, atol=tol)


def test_pose_jacobian_of_the_comau_matches_central_differences():
    robot = dqlib.comau_smart_six()
    rng = np.random.default_rng(11)
    for q in rng.uniform(-np.pi, np.pi, (10, 6)):
        m = entry_bound(robot, q)
        tol = m * (H**2 / 48 + 16 * robot.dof * EPS / H)
        np.testing.assert_allclose(robot.pose_jacobian(q), central_differences(robot, q), rtol=0, atol=tol)


def test_jacobian_with_frames_is_hamilton_of_the_frameless_one():
    # DQ Robotics: pose_jacobian = H+(base) H-(effector) J_raw; fkm = base fkm_raw effector.
    for convention in ("standard", "modified"):
        robot, rng = random_arm(3, convention)
        raw = SerialManipulator(np.vstack([robot.theta, robot.d, robot.a, robot.alpha, robot.joint_types]),
                                convention)
        q = rng.uniform(-np.pi, np.pi, robot.dof)
        tol = 256 * EPS * entry_bound(robot, q) ** 2
        np.testing.assert_allclose(robot.fkm(q), _mul(_mul(robot.base, raw.fkm(q)), robot.effector), rtol=0, atol=tol)
        expected = dqlib.hamiplus8(robot.base) @ dqlib.haminus8(robot.effector) @ raw.pose_jacobian(q)
        np.testing.assert_allclose(robot.pose_jacobian(q), expected, rtol=0, atol=tol)


def test_standard_dh_planar_arm_against_hand_computed_poses():
    # Two links of lengths 1 and 0.5 in the xy plane (standard DH: theta = q, d = 0, a = length, alpha = 0).
    arm = SerialManipulator([[0, 0], [0, 0], [1.0, 0.5], [0, 0]])
    c = s = np.sqrt(0.5)
    # q = (90, -90) deg: the first link along y, the second along x, no net rotation.
    # p = 0.5 i + 1 j, r = 1, so x = 1 + eps (1/2) p = 1 + eps (0.25 i + 0.5 j).
    np.testing.assert_allclose(arm.fkm([np.pi / 2, -np.pi / 2]), [1, 0, 0, 0, 0, 0.25, 0.5, 0], rtol=0, atol=4 * EPS)
    # q = (90, 0) deg: p = 1.5 j, r = cos 45 + sin 45 k, D = (1/2) p r = 0.75 (c j + s j k) = 0.75 (s i + c j).
    np.testing.assert_allclose(arm.fkm([np.pi / 2, 0.0]), [c, 0, 0, s, 0, 0.75 * s, 0.75 * c, 0], rtol=0,
                               atol=4 * EPS)
    # Jacobian at q = 0, where x = 1 + eps 0.75 i (p = 1.5 i, r = 1):
    x, jac = arm.fkm_and_jacobian([0.0, 0.0])
    np.testing.assert_allclose(x, [1, 0, 0, 0, 0, 0.75, 0, 0], rtol=0, atol=4 * EPS)
    # d/dq1 [cos(q/2) + sin(q/2) k + eps (1/2) p(q) r(q)] at 0, p(q) = 1.5 (cos q, sin q, 0):
    #   primary 0.5 k; dual (1/2)(p' r + p r') = (1/2)(1.5 j + 1.5 i * 0.5 k) = 0.75 j - 0.375 j = 0.375 j
    np.testing.assert_allclose(jac[:, 0], [0, 0, 0, 0.5, 0, 0, 0.375, 0], rtol=0, atol=4 * EPS)
    # joint 2 moves the 0.5 link: primary 0.5 k; dual (1/2)(0.5 j + 1.5 i * 0.5 k) = 0.25 j - 0.375 j
    np.testing.assert_allclose(jac[:, 1], [0, 0, 0, 0.5, 0, 0, -0.125, 0], rtol=0, atol=4 * EPS)


def test_prismatic_joint_translates_along_its_z_axis():
    # A cylindrical arm: revolute about z, then a prismatic joint along z, then a link of length 0.3.
    arm = SerialManipulator([[0, 0], [0.2, 0.1], [0.0, 0.3], [0, 0], [REVOLUTE, PRISMATIC]])
    for q1, q2 in [(0.0, 0.0), (0.7, 0.5), (-2.0, -0.4)]:
        x = arm.fkm([q1, q2])
        np.testing.assert_allclose(dqlib.translation(x), [0.3 * np.cos(q1), 0.3 * np.sin(q1), 0.3 + q2], rtol=0,
                                   atol=16 * EPS)
        jac = arm.pose_jacobian([q1, q2])
        # the prismatic column leaves the rotation alone and moves the tip along z: d vec x = (0, eps (1/2) k r)
        np.testing.assert_array_equal(jac[:4, 1], np.zeros(4))
        np.testing.assert_allclose(jac[4:, 1], 0.5 * dqlib.algebra._qmul(np.array([0, 0, 0, 1.0]), x[:4]), rtol=0,
                                   atol=4 * EPS)


def test_batched_equals_looped():
    for convention in ("standard", "modified"):
        robot, rng = random_arm(5, convention)
        q = rng.uniform(-np.pi, np.pi, (2, 3, robot.dof))
        x, jac = robot.fkm_and_jacobian(q)
        assert x.shape == (2, 3, 8) and jac.shape == (2, 3, 8, robot.dof)
        for idx in np.ndindex(2, 3):
            np.testing.assert_array_equal(x[idx], robot.fkm(q[idx]))
            np.testing.assert_array_equal(jac[idx], robot.pose_jacobian(q[idx]))
        np.testing.assert_array_equal(robot.fkm(q), x)
        # lists, integer arrays and non-contiguous views take the checked path and give the same numbers
        np.testing.assert_array_equal(robot.fkm(list(q[0, 0])), x[0, 0])
        strided = np.repeat(q[0, 0], 2)[::2]
        np.testing.assert_array_equal(robot.fkm(strided), x[0, 0])
        np.testing.assert_array_equal(robot.fkm(np.zeros(robot.dof, dtype=int)), robot.fkm(np.zeros(robot.dof)))
        assert robot.fkm(np.zeros((0, robot.dof))).shape == (0, 8)


def test_dh2dq_matches_the_link_transform():
    for convention in ("standard", "modified"):
        x = dh2dq(0.3, 0.2, 0.5, -1.1, convention)
        np.testing.assert_allclose(homogeneous(x), dh_matrix(0.3, 0.2, 0.5, -1.1, convention), rtol=0, atol=16 * EPS)
    assert dh2dq(np.zeros(4), 0.0, 0.0, 0.0).shape == (4, 8)


def test_bad_input():
    robot = dqlib.comau_smart_six()
    with pytest.raises(ValueError, match=r"q must have shape \(\.\.\., 6\) for Comau SMART SiX, got shape \(5,\)"):
        robot.fkm(np.zeros(5))
    with pytest.raises(ValueError, match=r"got shape \(3, 7\)"):
        robot.pose_jacobian(np.zeros((3, 7)))
    with pytest.raises(ValueError, match="q contains non-finite values"):
        robot.fkm(np.array([0, 0, np.nan, 0, 0, 0]))        # fast path
    with pytest.raises(ValueError, match="q contains non-finite values"):
        robot.fkm_and_jacobian(np.full((4, 6), np.inf))    # batched path
    with pytest.raises(ValueError, match="q contains non-finite values"):
        robot.fkm([0, 0, 0, 0, 0, float("nan")])           # checked path
    with pytest.raises(ValueError, match="at least 1 dimension"):
        robot.fkm(0.0)
    with pytest.raises(ValueError, match="real-valued"):
        robot.fkm(np.zeros(6, dtype=complex))
    with pytest.raises(ValueError, match="numeric array"):
        robot.fkm(["a"] * 6)
    with pytest.raises(ValueError, match=r"dh must have shape \(4, n\) or \(5, n\)"):
        SerialManipulator(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="convention must be 'standard' or 'modified'"):
        SerialManipulator(np.zeros((4, 2)), convention="craig")
    with pytest.raises(ValueError, match=r"joint types \(row 5 of dh\) must be 0"):
        SerialManipulator(np.vstack([np.zeros((4, 2)), [0, 2]]))
    with pytest.raises(ValueError, match="base must be a unit dual quaternion"):
        SerialManipulator(np.zeros((4, 2)), base=2 * np.eye(8)[0])
    with pytest.raises(ValueError, match=r"effector must be one unit dual quaternion of shape \(8,\)"):
        SerialManipulator(np.zeros((4, 2)), effector=np.tile(np.eye(8)[0], (2, 1)))
    with pytest.raises(ValueError, match="dh contains non-finite"):
        SerialManipulator(np.full((4, 2), np.nan))
    with pytest.raises(ValueError, match="convention must be"):
        dh2dq(0, 0, 0, 0, "craig")


# --- golden data from DQ Robotics ------------------------------------------------------------------------
# tests/data/dqrobotics_golden.npz is written once by tools/make_golden.py in the benchmark environment
# (dqrobotics 26.4.0a7, see the file's "meta"); no optional import here.  Tolerance 1e-12 absolute: both
# libraries round ~3n products of unit dual quaternions whose entries are below ~1 (these arms reach < 2 m,
# so dual entries are < 1), i.e. errors of order 100 n eps ~ 1e-13; DQ Robotics' test suite compares at 12
# decimals too.
GOLDEN_PATH = __import__("pathlib").Path(__file__).parent / "data" / "dqrobotics_golden.npz"
GOLDEN_TOL = 1e-12


@pytest.fixture(scope="module")
def golden():
    with np.load(GOLDEN_PATH, allow_pickle=False) as data:
        return {key: data[key] for key in data.files}


def _golden_robot(golden, key):
    import json
    convention = json.loads(str(golden["meta"]))["conventions"][key]
    return SerialManipulator(golden[f"{key}_dh"], convention, base=golden[f"{key}_base"],
                             effector=golden[f"{key}_effector"], name=key)


def test_golden_file_says_where_it_comes_from(golden):
    import json
    meta = json.loads(str(golden["meta"]))
    assert meta["dqrobotics"] == "26.4.0a7" and meta["generator"] == "tools/make_golden.py"
    assert set(meta["conventions"]) == {"comau", "kuka", "kuka_framed", "mixed_dh"}
    assert sum(meta["configurations"].values()) == 82


def test_comau_matches_dq_robotics_golden_values(golden):
    robot = dqlib.comau_smart_six()
    np.testing.assert_array_equal(robot.dh_table[:4], golden["comau_dh"][:4])
    np.testing.assert_array_equal(golden["comau_dh"][4], 0)
    q = golden["comau_q"]
    x, J = robot.fkm_and_jacobian(q)
    np.testing.assert_allclose(x, golden["comau_fkm"], rtol=0, atol=GOLDEN_TOL)
    np.testing.assert_allclose(J, golden["comau_jacobian"], rtol=0, atol=GOLDEN_TOL)
    for qi, xi, Ji in zip(q[:3], golden["comau_fkm"], golden["comau_jacobian"]):   # the per-call path too
        np.testing.assert_allclose(robot.fkm(qi), xi, rtol=0, atol=GOLDEN_TOL)
        np.testing.assert_allclose(robot.pose_jacobian(qi), Ji, rtol=0, atol=GOLDEN_TOL)


@pytest.mark.parametrize("key", ["kuka", "kuka_framed", "mixed_dh"])
def test_standard_dh_arms_match_dq_robotics_golden_values(golden, key):
    robot = _golden_robot(golden, key)
    if key == "mixed_dh":
        assert list(robot.joint_types) == [REVOLUTE, PRISMATIC, REVOLUTE, PRISMATIC, REVOLUTE]
    if key == "kuka_framed":
        assert not np.allclose(robot.base, np.eye(8)[0]) and not np.allclose(robot.effector, np.eye(8)[0])
    x, J = robot.fkm_and_jacobian(golden[f"{key}_q"])
    np.testing.assert_allclose(x, golden[f"{key}_fkm"], rtol=0, atol=GOLDEN_TOL)
    np.testing.assert_allclose(J, golden[f"{key}_jacobian"], rtol=0, atol=GOLDEN_TOL)
