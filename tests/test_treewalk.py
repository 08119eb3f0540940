"""symbolic/treewalk.py: free symbols and ``replace`` equal to SymPy's, each distinct subexpression visited once."""

from __future__ import annotations

import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from goursat_sym.symbolic.treewalk import free_symbols, replace, unions_free_symbols

X, Y = sp.symbols("x y", real=True)
Z = sp.Symbol("z")

_LEAVES = st.sampled_from([X, Y, Z, sp.Integer(2), sp.Integer(-3), sp.Rational(1, 2), sp.pi])


def _trees(leaves: st.SearchStrategy) -> st.SearchStrategy:
    return st.one_of(
        st.tuples(leaves, leaves).map(lambda p: p[0] + p[1]),
        st.tuples(leaves, leaves).map(lambda p: p[0] * p[1]),
        st.tuples(leaves, leaves).map(lambda p: p[0] / (p[1] ** 2 + 1)),
        st.tuples(leaves, st.sampled_from([-1, -2, sp.Rational(-1, 2), 3])).map(lambda p: p[0] ** p[1]),
        st.tuples(st.sampled_from([sp.sin, sp.cos, sp.Abs, sp.sqrt, sp.exp]), leaves).map(lambda p: p[0](p[1])),
        st.tuples(leaves, leaves).map(lambda p: sp.Integral(p[0] * p[1], (X, 0, 1))),  # X bound inside
        st.tuples(leaves, leaves).map(lambda p: sp.Lambda(Y, p[0] + Y)(p[1])),
    )


_EXPRS = st.recursive(_LEAVES, _trees, max_leaves=10)

#: (query, value) pairs: a function renamed, negative powers rewritten, a symbol replaced by a sum.
RULES = [
    (lambda e: isinstance(e, sp.sin), lambda e: sp.cos(e.args[0])),
    (lambda e: e.is_Pow and e.exp.is_negative, lambda e: sp.Function("recip")(e.base) ** (-e.exp)),
    (lambda e: e == Z, lambda e: Y + 2),
    (lambda e: e.is_Add, lambda e: sp.Mul(*e.args)),
]


@settings(max_examples=60, deadline=None)
@given(st.lists(_EXPRS, min_size=1, max_size=3), st.integers(0, len(RULES) - 1))
def test_drawn_expressions_walk_as_sympy_does(exprs: list[sp.Expr], k: int) -> None:
    assert free_symbols(exprs) == set().union(*(e.free_symbols for e in exprs))
    query, value = RULES[k]
    for e in exprs:
        assert sp.srepr(replace(e, query, value)) == sp.srepr(e.replace(query, value)), e


def test_a_function_class_is_asked_by_its_instances_rule() -> None:
    """``type(Abs(x)).free_symbols`` is the metaclass's property: the rule is looked up in the MRO."""
    assert unions_free_symbols(sp.Abs) and unions_free_symbols(sp.Max) and unions_free_symbols(sp.Add)
    assert not unions_free_symbols(sp.Integral) and not unions_free_symbols(sp.Lambda)
    assert free_symbols([sp.Abs(X) + sp.Integral(X * Y, (X, 0, 1))]) == {X, Y}


def test_rebuild_decides_how_a_changed_node_is_made() -> None:
    """The hook that keeps Max unevaluated where its arguments change (codegen/hoist.py)."""
    e = sp.Max(X, Y) + sp.sin(Y)
    kept = replace(
        e,
        lambda n: n == Y,
        lambda n: X + 1,
        lambda n, args: n.func(*args, evaluate=False) if isinstance(n, sp.Max) else n.func(*args),
    )
    assert kept == sp.Max(X, X + 1, evaluate=False) + sp.sin(X + 1)
    assert replace(e, lambda n: n == Y, lambda n: X + 1) == X + 1 + sp.sin(X + 1)  # evaluated, as SymPy's


def test_a_shared_subtree_is_visited_once() -> None:
    """A chain whose tree has 2**30 leaves and whose DAG has 31 distinct nodes."""
    e = X
    for _ in range(30):
        e = sp.Add(e, sp.Mul(e, Y, evaluate=False), evaluate=False)
    calls = []
    assert free_symbols([e]) == {X, Y}
    replace(e, lambda n: calls.append(n) or False, lambda n: n)
    assert len(calls) == len(set(calls)) <= 2 * 31 + 2
