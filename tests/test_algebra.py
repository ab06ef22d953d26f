"""Dual-quaternion algebra (Section II of the paper): identities, round trips, batching, errors.

Property tests draw dual quaternions with hypothesis (derandomized, so every run
checks the same examples) or seed NumPy generators from hypothesis integers.

Tolerances.  ``EPS`` is the float64 machine epsilon.  Every entry of a product
``a b`` is a sum of at most 8 products ``a_i b_j``; its rounding error is at
most ``8 EPS`` times the sum of the absolute terms, which is at most
``2 |a| |b|`` (Cauchy-Schwarz over the two blocks).  So one product carries an
error below ``16 EPS |a| |b|``, and comparing two routes through two products
each (e.g. associativity) stays below ``64 EPS |a| |b| |c|``: the tolerances
below are those bounds, with the norms of the operands.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import dqlib
from reference_formulas import rotation_matrix
from dqlib._validation import UNIT_TOLERANCE, unit_residual

EPS = np.finfo(float).eps
SETTINGS = settings(derandomize=True, max_examples=60, deadline=None)
FEW = settings(derandomize=True, max_examples=20, deadline=None)

finite = st.floats(-10.0, 10.0, allow_nan=False, allow_infinity=False)
dual_quaternions = arrays(np.float64, 8, elements=finite)
seeds = st.integers(0, 2**32 - 1)


def size(*xs):
    """Product of the Euclidean norms of the operands (at least 1, for absolute errors near 0)."""
    return max(1.0, float(np.prod([np.linalg.norm(x) for x in xs])))


def unit(seed, shape=(), scale=1.0):
    return dqlib.random_unit(np.random.default_rng(seed), shape, translation_scale=scale)


def quaternion_product(p, q):
    """Hamilton product written from the definition i^2 = j^2 = k^2 = ijk = -1 (independent of dqlib)."""
    pw, pv = p[0], p[1:]
    qw, qv = q[0], q[1:]
    return np.concatenate([[pw * qw - pv @ qv], pw * qv + qw * pv + np.cross(pv, qv)])


# --- the product and its matrix forms ------------------------------------------------------------

@SETTINGS
@given(dual_quaternions, dual_quaternions)
def test_product_matches_the_definition(a, b):
    # (aP + eps aD)(bP + eps bD) = aP bP + eps (aP bD + aD bP), eps^2 = 0.
    expected = np.concatenate([quaternion_product(a[:4], b[:4]),
                               quaternion_product(a[:4], b[4:]) + quaternion_product(a[4:], b[:4])])
    np.testing.assert_allclose(dqlib.mul(a, b), expected, rtol=0, atol=16 * EPS * size(a, b))


@SETTINGS
@given(dual_quaternions, dual_quaternions, dual_quaternions)
def test_product_is_associative(a, b, c):
    np.testing.assert_allclose(dqlib.mul(dqlib.mul(a, b), c), dqlib.mul(a, dqlib.mul(b, c)),
                               rtol=0, atol=64 * EPS * size(a, b, c))


@SETTINGS
@given(dual_quaternions, dual_quaternions)
def test_both_hamilton_identities(a, b):
    # vec(a b) = H+(a) vec b = H-(b) vec a (Section II).
    product = dqlib.mul(a, b)
    tol = 16 * EPS * size(a, b)
    np.testing.assert_allclose(dqlib.hamiplus8(a) @ b, product, rtol=0, atol=tol)
    np.testing.assert_allclose(dqlib.haminus8(b) @ a, product, rtol=0, atol=tol)


def test_hamilton_operators_have_the_block_structure_of_dq_robotics():
    # H+(x) = [[H+4(P), 0], [H+4(D), H+4(P)]], H-(x) likewise, with DQ Robotics' H+4 and H-4.
    x = np.arange(1.0, 9.0)
    for h8, h4 in ((dqlib.hamiplus8, dqlib.hamiplus4), (dqlib.haminus8, dqlib.haminus4)):
        blocks = h8(x)
        np.testing.assert_array_equal(blocks[:4, :4], h4(x[:4]))
        np.testing.assert_array_equal(blocks[4:, 4:], h4(x[:4]))
        np.testing.assert_array_equal(blocks[4:, :4], h4(x[4:]))
        np.testing.assert_array_equal(blocks[:4, 4:], np.zeros((4, 4)))
    q = np.array([1.0, 2.0, 3.0, 4.0])
    np.testing.assert_array_equal(dqlib.hamiplus4(q), [[1, -2, -3, -4], [2, 1, -4, 3], [3, 4, 1, -2], [4, -3, 2, 1]])
    np.testing.assert_array_equal(dqlib.haminus4(q), [[1, -2, -3, -4], [2, 1, 4, -3], [3, -4, 1, 2], [4, 3, -2, 1]])


@SETTINGS
@given(dual_quaternions)
def test_c8_conjugates(x):
    # vec x* = C8 vec x, C8 = diag(1, -1, -1, -1, 1, -1, -1, -1) (exact: only signs change).
    np.testing.assert_array_equal(dqlib.C8(), np.diag([1.0, -1, -1, -1, 1, -1, -1, -1]))
    np.testing.assert_array_equal(dqlib.C8() @ x, dqlib.conj(x))
    np.testing.assert_array_equal(dqlib.conj(dqlib.conj(x)), x)


@SETTINGS
@given(dual_quaternions, dual_quaternions)
def test_conjugate_of_a_product(a, b):
    # (a b)* = b* a*
    np.testing.assert_allclose(dqlib.conj(dqlib.mul(a, b)), dqlib.mul(dqlib.conj(b), dqlib.conj(a)),
                               rtol=0, atol=32 * EPS * size(a, b))


def test_quaternion_units():
    i, j, k = np.eye(8)[1], np.eye(8)[2], np.eye(8)[3]
    eps = np.eye(8)[4]
    np.testing.assert_array_equal(dqlib.mul(i, j), k)
    np.testing.assert_array_equal(dqlib.mul(j, i), -k)
    np.testing.assert_array_equal(dqlib.mul(dqlib.mul(i, j), k), -np.eye(8)[0])    # ijk = -1
    np.testing.assert_array_equal(dqlib.mul(eps, eps), np.zeros(8))                 # eps^2 = 0


# --- unit dual quaternions -----------------------------------------------------------------------

@SETTINGS
@given(seeds)
def test_unit_norm_is_preserved_by_products(seed):
    a, b = unit(seed, (2,), scale=3.0)
    product = dqlib.mul(a, b)
    # |P|^2 - 1 and 2 P.D of the product: each a few roundings of O(|a||b|) sums.
    assert unit_residual(product) <= 64 * EPS * size(a, b)
    assert dqlib.is_unit(product)
    np.testing.assert_allclose(dqlib.norm(product), np.eye(8)[0], rtol=0, atol=64 * EPS * size(a, b))
    np.testing.assert_allclose(dqlib.mul(dqlib.conj(a), a), np.eye(8)[0], rtol=0, atol=64 * EPS * size(a, a))


@SETTINGS
@given(seeds)
def test_translation_rotation_round_trip(seed):
    rng = np.random.default_rng(seed)
    axis, angle, p = rng.standard_normal(3), rng.uniform(-np.pi, np.pi), rng.uniform(-2, 2, 3)
    r = dqlib.quaternion_from_axis_angle(axis, angle)
    x = dqlib.from_rotation_translation(r, p)
    assert dqlib.is_unit(x)
    np.testing.assert_allclose(dqlib.rotation(x), r, rtol=0, atol=4 * EPS)
    np.testing.assert_allclose(dqlib.translation(x), p, rtol=0, atol=32 * EPS * size(p))
    # and back: a pose rebuilt from its rotation and translation is the same pose
    np.testing.assert_allclose(dqlib.from_rotation_translation(dqlib.rotation(x), dqlib.translation(x)), x,
                               rtol=0, atol=64 * EPS * size(p))


@SETTINGS
@given(seeds)
def test_axis_angle_rotates_as_rodrigues(seed):
    rng = np.random.default_rng(seed)
    axis, angle = rng.standard_normal(3), rng.uniform(-np.pi, np.pi)
    n = axis / np.linalg.norm(axis)
    skew = np.array([[0, -n[2], n[1]], [n[2], 0, -n[0]], [-n[1], n[0], 0]])
    rodrigues = np.eye(3) + np.sin(angle) * skew + (1 - np.cos(angle)) * skew @ skew
    np.testing.assert_allclose(rotation_matrix(dqlib.quaternion_from_axis_angle(axis, angle)), rodrigues,
                               rtol=0, atol=16 * EPS)


@SETTINGS
@given(seeds)
def test_composition_of_poses(seed):
    # x_a x_b is the pose "b expressed in a": p = p_a + R_a p_b, R = R_a R_b (an independent route).
    a, b = unit(seed, (2,), scale=2.0)
    ab = dqlib.mul(a, b)
    r_a = rotation_matrix(dqlib.rotation(a))
    np.testing.assert_allclose(dqlib.translation(ab), dqlib.translation(a) + r_a @ dqlib.translation(b),
                               rtol=0, atol=128 * EPS * size(a, b))
    np.testing.assert_allclose(rotation_matrix(dqlib.rotation(ab)),
                               r_a @ rotation_matrix(dqlib.rotation(b)), rtol=0, atol=64 * EPS)


@SETTINGS
@given(seeds, st.floats(0.1, 10.0))
def test_normalize(seed, scale):
    x = unit(seed)
    np.testing.assert_allclose(dqlib.normalize(scale * x), x, rtol=0, atol=16 * EPS * size(x))
    rng = np.random.default_rng(seed)
    y = dqlib.normalize(rng.standard_normal(8))
    assert unit_residual(y) <= 16 * EPS


@SETTINGS
@given(dual_quaternions)
def test_norm_squared_is_x_conj_x(x):
    if np.linalg.norm(x[:4]) < 1e-3:
        return   # the dual number sqrt(x* x) needs an invertible primary part
    n = dqlib.norm(x)
    assert np.all(n[[1, 2, 3, 5, 6, 7]] == 0.0)
    np.testing.assert_allclose(dqlib.mul(n, n), dqlib.mul(dqlib.conj(x), x), rtol=0,
                               atol=64 * EPS * size(x, x) * max(1.0, np.linalg.norm(x) / np.linalg.norm(x[:4])))


@SETTINGS
@given(seeds)
def test_log_exp_round_trips(seed):
    x = unit(seed, (4,), scale=2.0)
    y = dqlib.log(x)
    assert np.all(y[..., [0, 4]] == 0.0)
    np.testing.assert_allclose(dqlib.exp(y), x, rtol=0, atol=64 * EPS * size(x[0]) * 4)
    # log x = (phi/2) n + eps p/2 (DQ Robotics' convention)
    np.testing.assert_allclose(y[..., 5:], 0.5 * dqlib.translation(x), rtol=0, atol=8 * EPS)
    half_angle = np.linalg.norm(y[..., 1:4], axis=-1)
    np.testing.assert_allclose(np.cos(half_angle), x[..., 0], rtol=0, atol=16 * EPS)


def test_log_of_the_identity_and_of_minus_one():
    np.testing.assert_array_equal(dqlib.log(np.eye(8)[0]), np.zeros(8))
    np.testing.assert_allclose(dqlib.exp(dqlib.log(-np.eye(8)[0])), -np.eye(8)[0], rtol=0, atol=2 * EPS)


# --- batching ------------------------------------------------------------------------------------

@FEW
@given(seeds)
def test_batched_equals_looped(seed):
    a, b = unit(seed, (2, 5), scale=2.0)
    looped = np.array([dqlib.mul(a[i], b[i]) for i in range(5)])
    np.testing.assert_array_equal(dqlib.mul(a, b), looped)
    # the compiled product against the NumPy reference vec(a b) = H+(a) vec(b) (Section II)
    reference = np.einsum("...ij,...j->...i", dqlib.hamiplus8(a), b)
    np.testing.assert_allclose(dqlib.mul(a, b), reference, rtol=0, atol=16 * EPS * size(a[0], b[0]))
    for f in (dqlib.conj, dqlib.hamiplus8, dqlib.haminus8, dqlib.translation, dqlib.rotation,
              dqlib.norm, dqlib.normalize, dqlib.log, dqlib.is_unit):
        np.testing.assert_array_equal(f(a), np.array([f(a[i]) for i in range(5)]))
    np.testing.assert_array_equal(dqlib.exp(dqlib.log(a)), np.array([dqlib.exp(dqlib.log(a[i])) for i in range(5)]))


def test_product_broadcasts_over_leading_axes():
    a, b = unit(1, (3, 1)), unit(2, (4,))
    out = dqlib.mul(a, b)
    assert out.shape == (3, 4, 8)
    for i in range(3):
        for j in range(4):
            np.testing.assert_array_equal(out[i, j], dqlib.mul(a[i, 0], b[j]))
    assert dqlib.mul(a[0, 0], b).shape == (4, 8)
    assert dqlib.mul(np.zeros((0, 8)), np.eye(8)[0]).shape == (0, 8)
    assert dqlib.quaternion_from_axis_angle([0, 0, 1.0], np.linspace(0, 1, 5)).shape == (5, 4)
    assert dqlib.quaternion_from_axis_angle(np.eye(3), 0.3).shape == (3, 4)
    assert dqlib.from_rotation_translation([1.0, 0, 0, 0], np.zeros((6, 3))).shape == (6, 8)


def test_product_accepts_lists_integers_and_views():
    x = unit(5, (3,))
    expected = dqlib.mul(x[0], x[1])
    np.testing.assert_array_equal(dqlib.mul(list(x[0]), list(x[1])), expected)
    strided = np.zeros((8, 2))
    strided[:, 0] = x[0]
    np.testing.assert_array_equal(dqlib.mul(strided[:, 0], x[1]), expected)
    np.testing.assert_array_equal(dqlib.mul(np.eye(8, dtype=int)[1], np.eye(8, dtype=int)[2]), np.eye(8)[3])


# --- errors that name the problem ----------------------------------------------------------------

@pytest.mark.parametrize("f", [dqlib.conj, dqlib.hamiplus8, dqlib.haminus8, dqlib.norm, dqlib.normalize,
                               dqlib.is_unit, dqlib.translation, dqlib.rotation, dqlib.log, dqlib.exp])
def test_wrong_trailing_dimension(f):
    with pytest.raises(ValueError, match=r"must have shape \(\.\.\., 8\), got shape \(3, 7\)"):
        f(np.zeros((3, 7)))


def test_product_errors():
    x = np.eye(8)[0]
    with pytest.raises(ValueError, match=r"a must have shape \(\.\.\., 8\), got shape \(4,\)"):
        dqlib.mul(np.ones(4), x)
    with pytest.raises(ValueError, match="b contains non-finite values"):
        dqlib.mul(x, np.full(8, np.nan))
    with pytest.raises(ValueError, match="a contains non-finite values"):
        dqlib.mul(np.full((2, 8), np.inf), x)
    with pytest.raises(ValueError, match=r"leading shapes of a \(2, 8\) and b \(3, 8\) do not broadcast"):
        dqlib.mul(np.zeros((2, 8)), np.zeros((3, 8)))
    with pytest.raises(ValueError, match="must be real-valued"):
        dqlib.mul(x + 1j, x)
    with pytest.raises(ValueError, match="a must be a numeric array"):
        dqlib.mul("abcdefgh", x)
    with pytest.raises(ValueError, match="at least 1 dimension"):
        dqlib.mul(1.0, x)


def test_huge_finite_entries_are_not_called_non_finite():
    # The fast finiteness test (a sum of squares) overflows here; the entry-wise test decides.
    x = np.full(8, 1e200)
    assert np.all(np.isfinite(dqlib.conj(x)))


def test_non_unit_inputs_are_rejected_with_the_tolerance():
    x = 2.0 * np.eye(8)[0]
    for f in (dqlib.translation, dqlib.rotation, dqlib.log):
        with pytest.raises(ValueError, match=rf"largest residual 3\.000e\+00 exceeds the tolerance {UNIT_TOLERANCE:.3e}"):
            f(x)
    # the paper's 3-decimal x_init is not unit to 2**20 eps (residual ~1e-3) ...
    with pytest.raises(ValueError, match="use dqlib.normalize"):
        dqlib.translation(dqlib.robots.X_INIT_PAPER)
    # ... but it is after normalize, and is_unit accepts a looser tolerance
    assert dqlib.is_unit(dqlib.normalize(dqlib.robots.X_INIT_PAPER))
    assert dqlib.is_unit(dqlib.robots.X_INIT_PAPER, tol=5e-3)
    # a residual just inside the tolerance passes
    inside = np.eye(8)[0] * np.sqrt(1 + 0.5 * UNIT_TOLERANCE)
    np.testing.assert_allclose(dqlib.rotation(inside), inside[:4], rtol=0, atol=0)


def test_other_input_errors():
    with pytest.raises(ValueError, match="zero primary part"):
        dqlib.norm(np.eye(8)[4])
    with pytest.raises(ValueError, match="zero primary part"):
        dqlib.normalize(np.eye(8)[5])
    with pytest.raises(ValueError, match="axis must be non-zero"):
        dqlib.quaternion_from_axis_angle(np.zeros(3), 1.0)
    with pytest.raises(ValueError, match=r"axis must have shape \(\.\.\., 3\)"):
        dqlib.quaternion_from_axis_angle(np.ones(4), 1.0)
    with pytest.raises(ValueError, match="do not broadcast"):
        dqlib.quaternion_from_axis_angle(np.ones((2, 3)), np.ones(3))
    with pytest.raises(ValueError, match="r must be a unit quaternion"):
        dqlib.from_rotation_translation([2.0, 0, 0, 0], [0, 0, 0])
    with pytest.raises(ValueError, match="do not broadcast"):
        dqlib.from_rotation_translation(np.tile([1.0, 0, 0, 0], (2, 1)), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="p contains non-finite"):
        dqlib.from_rotation_translation([1.0, 0, 0, 0], [0, np.nan, 0])
    with pytest.raises(ValueError, match="must be a pure dual quaternion"):
        dqlib.exp(np.eye(8)[0])
