"""First partial derivatives of large expression trees: ``sympy.diff``'s results, node for node, in linear time.

``sympy.diff(e, x)`` builds a ``Derivative`` for ``e`` and, through each
class's ``_eval_derivative``, for every subexpression again.  Each of those
constructions walks its whole subtree twice (``free_symbols`` for the quick
zero, then ``replace`` to make any unevaluated ``Derivative`` canonical), so
differentiating a tree of depth d costs about d times its size.  The densities'
partials in the jets (:mod:`.sensitivity`) are trees of a few thousand nodes:
1270 of them took 41.6 s through ``sympy.diff`` and 7.1 s here, with equal
results (``srepr`` for ``srepr``).

:func:`partials` applies the same rules as SymPy's ``_eval_derivative`` of
``Add``, ``Mul`` (its Leibniz sum for one derivative), ``Pow``, ``Piecewise``,
``Abs`` of a real argument and every ``Function`` or ``Max``/``Min`` that
differentiates by ``fdiff``, building the result with the same constructors in
the same order, but visits each distinct subexpression once per variable and
knows from one bottom-up pass which subtrees contain it.  Any other class goes
to ``sympy.diff`` itself.  tests/test_differentiate.py checks the equality
on the library's densities and on drawn expressions.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import sympy as sp
from sympy.core.function import ArgumentIndexError, Function
from sympy.functions.elementary.miscellaneous import MinMaxBase
from sympy.ntheory.multinomial import multinomial_coefficients_iterator

from .treewalk import unions_free_symbols

__all__ = ["partial", "partials"]

_FUNCTION_RULE = Function._eval_derivative
_MINMAX_RULE = MinMaxBase._eval_derivative


def _containing(wrt: frozenset[sp.Symbol]) -> Callable[[sp.Basic], frozenset[sp.Symbol]]:
    """A function: subexpression -> the variables of ``wrt`` it contains (memoised, shared subtrees once)."""
    seen: dict[sp.Basic, frozenset[sp.Symbol]] = {}
    empty: frozenset[sp.Symbol] = frozenset()

    def visit(e: sp.Basic) -> frozenset[sp.Symbol]:
        r = seen.get(e)
        if r is None:
            if e.is_Atom or not unions_free_symbols(type(e)):
                r = frozenset(e.free_symbols & wrt) or empty
            else:
                r = empty
                for a in e.args:
                    ra = visit(a)
                    if ra:
                        r = r | ra
            seen[e] = r
        return r

    return visit


def _derivative(expr: sp.Expr, x: sp.Symbol, containing: Callable[[sp.Basic], frozenset[sp.Symbol]]) -> sp.Expr:
    memo: dict[sp.Basic, sp.Expr] = {}

    def d(e: sp.Basic) -> sp.Expr:
        r = memo.get(e)
        if r is not None:
            return r
        t = type(e)
        if x not in containing(e):
            r = sp.S.Zero
        elif e == x:
            r = sp.S.One
        elif t is sp.Add:
            r = sp.Add(*[d(a) for a in e.args])
        elif t is sp.Mul:
            args = e.args
            terms = []
            for kvals, c in multinomial_coefficients_iterator(len(args), 1):
                terms.append(c * sp.Mul(*[d(a) if k else a for k, a in zip(kvals, args)]))
            r = sp.Add(*terms)
        elif t is sp.Pow:
            b, ex = e.args
            r = e * (d(ex) * sp.log(b) + d(b) * ex / b)
        elif t is sp.Piecewise:
            r = sp.Piecewise(*[(d(v), c) for v, c in e.args])
        elif t is sp.Abs and (e.args[0].is_extended_real or e.args[0].is_imaginary):
            r = d(e.args[0]) * sp.sign(sp.conjugate(e.args[0]))
        elif t._eval_derivative is _FUNCTION_RULE or t._eval_derivative is _MINMAX_RULE:
            try:
                terms = []
                for i, a in enumerate(e.args, 1):
                    da = d(a)
                    if not da.is_zero:
                        terms.append(e.fdiff(i) * da)
                r = sp.Add(*terms)
            except ArgumentIndexError:  # SymPy then differentiates by its generic rule: let it
                r = sp.diff(e, x)
        else:
            r = sp.diff(e, x)
        memo[e] = r
        return r

    return d(expr)


def partials(expr: sp.Expr, wrt: Iterable[sp.Symbol]) -> dict[sp.Symbol, sp.Expr]:
    """``{x: sympy.diff(expr, x)}`` for each symbol ``x`` of ``wrt``, equal to SymPy's results.

    Parameters
    ----------
    expr : sympy.Expr
        The expression (a tree of any size; shared subtrees are differentiated once).
    wrt : iterable of sympy.Symbol
        The variables, each differentiated once.

    Returns
    -------
    dict
        Each variable to its first partial derivative (0 for one ``expr`` does not contain).

    Examples
    --------
    >>> import sympy as sp
    >>> x, y = sp.symbols("x y")
    >>> partials(sp.sin(x * y) + x**2, [x, y])
    {x: 2*x + y*cos(x*y), y: x*cos(x*y)}
    """
    xs = list(wrt)
    bad = [x for x in xs if not isinstance(x, sp.Symbol)]
    if bad:
        raise TypeError(f"wrt: expected SymPy symbols, got {bad[0]!r} ({type(bad[0]).__name__}). Pass sympy.Symbol.")
    containing = _containing(frozenset(xs))
    return {x: _derivative(expr, x, containing) for x in xs}


def partial(expr: sp.Expr, x: sp.Symbol) -> sp.Expr:
    """``sympy.diff(expr, x)`` for one symbol, by :func:`partials`.

    >>> import sympy as sp
    >>> x = sp.Symbol("x")
    >>> partial(sp.sqrt(1 + x**2), x)
    x/sqrt(x**2 + 1)
    """
    return partials(expr, [x])[x]
