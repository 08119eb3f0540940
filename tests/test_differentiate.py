"""symbolic/differentiate.py: first partials equal to ``sympy.diff``'s, node for node (``srepr``).

Drawn expressions cover every rule the module mirrors (Add, Mul, Pow with a
number or a symbol as exponent, Piecewise, Abs of a real and of a complex
argument, functions of one and two arguments, Max/Min, a function defined by
its ``fdiff`` as :mod:`goursat_sym.symbolic.sensitivity` defines one, an
undefined function) and classes it leaves to SymPy (``Derivative``, ``Subs``,
``Integral``).
"""

from __future__ import annotations

import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from goursat_sym.symbolic.differentiate import partial, partials

X, Y = sp.symbols("x y", real=True)
Z = sp.Symbol("z")  # no assumptions: Abs(z) takes SymPy's complex rule
F = sp.Function("f")


class _root_pos(sp.Function):
    """A function known only by its derivative, like sensitivity's ``_sqrt_pos``."""

    def fdiff(self, argindex: int = 1) -> sp.Expr:
        return sp.Piecewise((sp.Integer(0), sp.Eq(self, 0)), (1 / (2 * self), True))


_LEAVES = st.sampled_from([X, Y, Z, sp.Integer(2), sp.Integer(-1), sp.Rational(3, 7), sp.pi])
_UNARY = [sp.sin, sp.cos, sp.exp, sp.log, sp.sqrt, sp.Abs, sp.sign, sp.atan, sp.tanh, _root_pos, F]


def _binary(p: tuple[sp.Expr, sp.Expr, int]) -> sp.Expr:
    a, b, k = p
    real = all(e.is_extended_real for e in (a, b)) and all(e.is_comparable or not e.is_number for e in (a, b))
    if k == 0:
        return a + b
    if k == 1:
        return a * b
    if k == 2:
        return a / (b + 3)
    if k == 3:
        return a**b
    if k == 4:
        return sp.atan2(a, b) if real else a - b
    if k == 5:
        return sp.Max(a, b, 0) if real else a * b
    if k == 6:
        return sp.Min(a, b) if real else a + 2 * b
    if k == 7:
        return sp.Piecewise((a, X > 0), (b, True))
    return sp.Integral(a * b, (Y, 0, 1))


def _trees(leaves: st.SearchStrategy) -> st.SearchStrategy:
    return st.one_of(
        st.tuples(leaves, leaves, st.integers(0, 8)).map(_binary),
        st.tuples(st.sampled_from(_UNARY), leaves).map(lambda p: p[0](p[1])),
        st.tuples(leaves, st.sampled_from([2, 3, -1, sp.Rational(1, 2), sp.Rational(-3, 2)])).map(
            lambda p: p[0] ** p[1]
        ),
    )


_EXPRS = st.recursive(_LEAVES, _trees, max_leaves=10)


@settings(max_examples=100, deadline=None)
@given(_EXPRS)
def test_drawn_expressions_differentiate_as_sympy_does(expr: sp.Expr) -> None:
    if expr.has(sp.zoo, sp.nan):
        return
    got = partials(expr, [X, Y, Z])
    for s in (X, Y, Z):
        assert sp.srepr(got[s]) == sp.srepr(sp.diff(expr, s)), (expr, s)


def test_shared_subtrees_and_unevaluated_derivatives() -> None:
    """A subtree shared by many parents; an undefined function's derivative (a Derivative and a Subs)."""
    e = X * Y
    for _ in range(6):
        e = sp.sin(e) * e + sp.sqrt(e**2 + 1)
    assert sp.srepr(partial(e, X)) == sp.srepr(sp.diff(e, X))
    g = F(X**2 + Y) * F(X) + sp.Derivative(F(X), X) * Y
    assert sp.srepr(partial(g, X)) == sp.srepr(sp.diff(g, X))


def test_the_densities_partials_in_the_jets_equal_sympys() -> None:
    """One family's outputs as :mod:`goursat_sym.symbolic.sensitivity` differentiates them."""
    from goursat_sym.symbolic import sensitivity
    from goursat_sym.symbolic.expressions import family_expressions

    jets = set(sensitivity._jets())
    n = 0
    for e in family_expressions("fold", True):
        pe = sensitivity._protect(e)
        used = sorted((s for s in pe.free_symbols if s in jets), key=lambda s: s.name)
        for J, d in partials(pe, used).items():
            assert sp.srepr(d) == sp.srepr(sp.diff(pe, J)), J
            n += 1
    assert n >= 10


def test_a_variable_must_be_a_symbol() -> None:
    with pytest.raises(TypeError, match=r"wrt: expected SymPy symbols, got 2\*x \(Mul\)\. Pass sympy\.Symbol\."):
        partials(X**2, [X, 2 * X])
