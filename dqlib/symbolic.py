"""Symbolic dual quaternions (SymPy): the construction the derivation pages share.

Page 01 builds dual quaternions as SymPy quaternions whose coefficients are dual
numbers ``a + eps b`` with ``eps**2 = 0``, and reads the Hamilton operators and
``C8`` off a generic product; page 03 needs the same objects, and products of
four dual quaternions in twenty-odd symbols. Both import them from here:

* :func:`dq`, :func:`dq_mul`, :func:`dq_conj`, :func:`vec8`, :func:`vec4`,
  :func:`reduce_eps` and :data:`EPS`: dual quaternions as SymPy quaternions
  over the dual numbers (the definitions of page 01);
* :func:`hamilton_plus`, :func:`hamilton_minus`, :func:`conjugation_matrix`:
  ``H+``, ``H-`` and ``C8`` read off the generic product by coefficient
  extraction (``sympy.linear_eq_to_matrix``), never typed in;
* :class:`PolynomialDQ`: exact products of dual quaternions given as 8-tuples
  of polynomials in a sparse polynomial ring (``sympy.ring``), through the
  structure constants of the generic product (:func:`structure_constants`);
  the same arithmetic, much faster than expanding expressions;
* :func:`unit_constraints` and :func:`is_zero`.

SymPy is imported by this module only; ``import dqlib`` does not load it.
"""

from functools import lru_cache

import sympy as sp
from sympy.algebras.quaternion import Quaternion

__all__ = ["EPS", "reduce_eps", "dq", "dq_mul", "dq_conj", "vec8", "vec4", "hamilton_plus", "hamilton_minus",
           "conjugation_matrix", "structure_constants", "PolynomialDQ", "unit_constraints", "is_zero"]

#: The dual unit ``eps`` (a plain symbol; products are reduced with ``eps**2 = 0``).
EPS = sp.Symbol("varepsilon")


def reduce_eps(expr):
    """Apply the rule ``eps**2 = 0``: the remainder of ``expr`` on division by ``eps**2``.

    Parameters
    ----------
    expr : sympy.Expr
        A polynomial in :data:`EPS`.

    Returns
    -------
    sympy.Expr
        ``c0 + c1 eps``.
    """
    return sp.rem(sp.expand(expr), EPS**2, EPS)


def dq(v):
    """The dual quaternion with ``vec = v``: a SymPy quaternion with coefficients ``P_n + eps D_n``.

    Parameters
    ----------
    v : sequence of 8 sympy expressions
        ``[P w, x, y, z, D w, x, y, z]``, the paper's ``vec`` order.

    Returns
    -------
    sympy.algebras.quaternion.Quaternion

    Examples
    --------
    >>> import sympy as sp
    >>> x = dq(sp.symbols("x0:8"))
    >>> list(vec8(x)) == list(sp.symbols("x0:8"))
    True
    """
    return Quaternion(*[v[n] + EPS * v[n + 4] for n in range(4)])


def dq_mul(x, y):
    """The product ``x y`` of two dual quaternions, reduced with ``eps**2 = 0``.

    Parameters
    ----------
    x, y : sympy.algebras.quaternion.Quaternion
        Dual quaternions as built by :func:`dq`.

    Returns
    -------
    sympy.algebras.quaternion.Quaternion
    """
    z = x * y
    return Quaternion(*[reduce_eps(c) for c in (z.a, z.b, z.c, z.d)])


def dq_conj(x):
    """The conjugate ``x* = P* + eps D*`` (SymPy's quaternion conjugate, coefficient-wise).

    Parameters
    ----------
    x : sympy.algebras.quaternion.Quaternion

    Returns
    -------
    sympy.algebras.quaternion.Quaternion
    """
    return x.conjugate()


def vec8(x):
    """``vec x``: the 8 real coefficients ``[P(x); D(x)]`` of a dual quaternion, eq. (1).

    Parameters
    ----------
    x : sympy.algebras.quaternion.Quaternion

    Returns
    -------
    sympy.Matrix, shape (8, 1)
    """
    coeffs = [reduce_eps(c) for c in (x.a, x.b, x.c, x.d)]
    return sp.Matrix([c.coeff(EPS, 0) for c in coeffs] + [c.coeff(EPS, 1) for c in coeffs])


def vec4(q):
    """The 4 coefficients of a quaternion, expanded.

    Parameters
    ----------
    q : sympy.algebras.quaternion.Quaternion

    Returns
    -------
    sympy.Matrix, shape (4, 1)
    """
    return sp.Matrix([sp.expand(q.a), sp.expand(q.b), sp.expand(q.c), sp.expand(q.d)])


@lru_cache(maxsize=None)
def _generic():
    a, b = sp.symbols("a0:8", real=True), sp.symbols("b0:8", real=True)
    ab = list(vec8(dq_mul(dq(a), dq(b))))                  # vec(a b): 8 bilinear forms
    plus, _ = sp.linear_eq_to_matrix(ab, b)                  # vec(a b) = H+(a) vec b
    minus, _ = sp.linear_eq_to_matrix(ab, a)                 # vec(a b) = H-(b) vec a
    c8, _ = sp.linear_eq_to_matrix(list(vec8(dq_conj(dq(a)))), a)
    return a, b, plus, minus, c8


def hamilton_plus(v):
    """``H+(x)`` at ``vec x = v``: ``vec(x y) = H+(x) vec y``, read off the generic product.

    Parameters
    ----------
    v : sequence of 8 sympy expressions

    Returns
    -------
    sympy.Matrix, shape (8, 8)
    """
    a, _, plus, _, _ = _generic()
    return plus.xreplace(dict(zip(a, v)))


def hamilton_minus(v):
    """``H-(y)`` at ``vec y = v``: ``vec(x y) = H-(y) vec x``, read off the generic product.

    Parameters
    ----------
    v : sequence of 8 sympy expressions

    Returns
    -------
    sympy.Matrix, shape (8, 8)
    """
    _, b, _, minus, _ = _generic()
    return minus.xreplace(dict(zip(b, v)))


def conjugation_matrix():
    """``C8`` with ``vec x* = C8 vec x``, read off the conjugate of a generic dual quaternion.

    Returns
    -------
    sympy.Matrix, shape (8, 8)
        ``diag(1, -1, -1, -1, 1, -1, -1, -1)``.
    """
    return _generic()[4]


@lru_cache(maxsize=None)
def structure_constants():
    """The structure constants of the product: ``vec(a b)_r = sum of c a_k b_l`` over row ``r``'s triples.

    Returns
    -------
    tuple of 8 tuples of (k, l, c)
        For each entry ``r`` of ``vec(a b)``, the triples ``(k, l, c)`` with a
        non-zero integer coefficient ``c`` of ``a_k b_l``.
    """
    a, _, plus, _, _ = _generic()
    return tuple(tuple((k, l, int(plus[r, l].coeff(a[k]))) for k in range(8) for l in range(8)
                       if plus[r, l].coeff(a[k]) != 0) for r in range(8))


class PolynomialDQ:
    """Exact dual-quaternion arithmetic on 8-tuples of polynomials in a sparse ring.

    Products use :func:`structure_constants`, so they are the product of
    :func:`dq_mul`, but on ``sympy.ring`` elements (fast exact arithmetic,
    equality decided by comparison).

    Parameters
    ----------
    symbols : sequence of sympy.Symbol
        Every symbol the calculation will use (the ring's generators).

    Examples
    --------
    >>> import sympy as sp
    >>> xs = sp.symbols("x0:8", real=True)
    >>> alg = PolynomialDQ(xs)
    >>> x = alg.dq(xs)
    >>> alg.mul(alg.conj(x), x) == alg.mul(x, alg.conj(x))
    True
    """

    def __init__(self, symbols):
        self.ring, *_ = sp.ring(list(symbols), sp.QQ)
        self.one = self.dq([1, 0, 0, 0, 0, 0, 0, 0])
        self._signs = [int(s) for s in conjugation_matrix().diagonal()]

    def dq(self, v):
        """The dual quaternion with ``vec = v`` as an 8-tuple of ring elements.

        Parameters
        ----------
        v : sequence of 8 numbers, symbols or polynomials in the ring's symbols

        Returns
        -------
        tuple of 8 ring elements
        """
        return tuple(self.ring(c) for c in v)

    def mul(self, *factors):
        """The product of the factors, left to right.

        Parameters
        ----------
        *factors : tuples of 8 ring elements

        Returns
        -------
        tuple of 8 ring elements
        """
        z = factors[0]
        for f in factors[1:]:
            z = tuple(sum((c * z[k] * f[l] for k, l, c in row), self.ring(0)) for row in structure_constants())
        return z

    def conj(self, x):
        """The conjugate, ``vec x* = C8 vec x``.

        Parameters
        ----------
        x : tuple of 8 ring elements

        Returns
        -------
        tuple of 8 ring elements
        """
        return tuple(sign * c for sign, c in zip(self._signs, x))

    def add(self, x, y):
        """``x + y``.

        Parameters
        ----------
        x, y : tuples of 8 ring elements

        Returns
        -------
        tuple of 8 ring elements
        """
        return tuple(a + b for a, b in zip(x, y))

    def sub(self, x, y):
        """``x - y``.

        Parameters
        ----------
        x, y : tuples of 8 ring elements

        Returns
        -------
        tuple of 8 ring elements
        """
        return tuple(a - b for a, b in zip(x, y))

    def scale(self, c, x):
        """``c x`` for a scalar (or ring element) ``c``.

        Parameters
        ----------
        c : number, symbol or ring element
        x : tuple of 8 ring elements

        Returns
        -------
        tuple of 8 ring elements
        """
        return tuple(self.ring(c) * a for a in x)

    def vec8(self, x):
        """``vec x`` as a SymPy column of expressions.

        Parameters
        ----------
        x : tuple of 8 ring elements

        Returns
        -------
        sympy.Matrix, shape (8, 1)
        """
        return sp.Matrix([c.as_expr() for c in x])


def unit_constraints(v):
    """``vec(x* x) - vec 1 = [|P|^2 - 1, 0, 0, 0, 2 P.D, 0, 0, 0]``: zero exactly when ``x`` is unit (page 01).

    Parameters
    ----------
    v : sequence of 8 sympy expressions
        ``vec x``.

    Returns
    -------
    sympy.Matrix, shape (8, 1)
    """
    P, D = sp.Matrix(v[:4]), sp.Matrix(v[4:])
    return sp.Matrix([(P.T * P)[0] - 1, 0, 0, 0, 2 * (P.T * D)[0], 0, 0, 0])


def is_zero(M):
    """Whether every entry of ``M`` is identically zero (polynomial entries: expanding decides it).

    Parameters
    ----------
    M : sympy.Matrix or array_like of sympy expressions

    Returns
    -------
    bool
    """
    return bool(sp.Matrix(M).expand().is_zero_matrix)
