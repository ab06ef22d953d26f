"""dqlib.symbolic: the SymPy construction pages 01 and 03 share agrees with dqlib's numerics."""

import numpy as np
import sympy as sp

import dqlib
from dqlib import symbolic

XS, YS = sp.symbols("x0:8", real=True), sp.symbols("y0:8", real=True)


def test_operators_and_c8_equal_dqlibs_at_random_points():
    rng = np.random.default_rng(11)
    plus = sp.lambdify([XS], symbolic.hamilton_plus(XS), "numpy")
    minus = sp.lambdify([XS], symbolic.hamilton_minus(XS), "numpy")
    for v in rng.standard_normal((20, 8)):
        assert np.allclose(plus(v), dqlib.hamiplus8(v), rtol=0, atol=1e-14)
        assert np.allclose(minus(v), dqlib.haminus8(v), rtol=0, atol=1e-14)
    assert np.array_equal(np.array(symbolic.conjugation_matrix(), dtype=float), dqlib.C8())


def test_quaternion_product_and_ring_product_agree():
    x, y = symbolic.dq(XS), symbolic.dq(YS)
    product = symbolic.vec8(symbolic.dq_mul(x, y))
    assert symbolic.is_zero(product - symbolic.hamilton_plus(XS) * sp.Matrix(YS))
    alg = symbolic.PolynomialDQ(XS + YS)
    assert symbolic.is_zero(alg.vec8(alg.mul(alg.dq(XS), alg.dq(YS))) - product)
    assert symbolic.is_zero(alg.vec8(alg.conj(alg.dq(XS))) - symbolic.vec8(symbolic.dq_conj(x)))
    # x* x - 1 is the vector of unit constraints
    xcx = alg.vec8(alg.sub(alg.mul(alg.conj(alg.dq(XS)), alg.dq(XS)), alg.one))
    assert symbolic.is_zero(xcx - symbolic.unit_constraints(XS))


def test_eps_squared_is_zero():
    eps = symbolic.EPS
    assert symbolic.reduce_eps((1 + 2 * eps) * (3 - eps)) == 3 + 5 * eps
    assert len(symbolic.structure_constants()) == 8
