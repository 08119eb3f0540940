"""Traversals that visit each distinct subexpression once: free symbols and ``replace``.

SymPy's ``free_symbols`` and ``Basic.replace`` walk an expression as a tree:
a subexpression shared by n parents is visited n times, and so are its own
shared parts.  The derived densities and their CSE'd outputs share a great
deal (the same square root under many products), so these walks took 24 s
and 22 s of the 117 s (profiled) it took to derive generated/.  The
functions here memoise on the subexpression (SymPy expressions are immutable
and compare structurally), so each distinct one is visited once; the results
equal SymPy's, and tests/test_treewalk.py checks that.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import sympy as sp

__all__ = ["free_symbols", "replace", "unions_free_symbols"]


_UNIONS: dict[type, bool] = {}


def unions_free_symbols(cls: type) -> bool:
    """Whether ``cls``'s ``free_symbols`` is SymPy's default, the union over the arguments.

    Looked up in the class's own MRO: ``type(e).free_symbols`` would give the value of the
    metaclass's property for a function class (``Abs``, ``Max``), not the instances' rule.
    """
    known = _UNIONS.get(cls)
    if known is None:
        known = _UNIONS[cls] = next(k for k in cls.__mro__ if "free_symbols" in vars(k)) is sp.Basic
    return known


def free_symbols(exprs: Iterable[sp.Basic]) -> set[sp.Symbol]:
    """The union of ``e.free_symbols`` over ``exprs``, each distinct subexpression visited once.

    Parameters
    ----------
    exprs : iterable of sympy.Basic

    Returns
    -------
    set of sympy.Symbol

    Examples
    --------
    >>> import sympy as sp
    >>> x, y = sp.symbols("x y")
    >>> sorted(free_symbols([sp.sin(x) * y, x + 1]), key=str)
    [x, y]
    """
    seen: set[sp.Basic] = set()
    out: set[sp.Symbol] = set()
    stack = list(exprs)
    while stack:
        e = stack.pop()
        if e in seen:
            continue
        seen.add(e)
        if e.is_Atom or not unions_free_symbols(type(e)):  # an atom, or bound variables: ask it
            out |= e.free_symbols
        else:
            stack.extend(e.args)
    return out


def replace(
    expr: sp.Basic,
    query: Callable[[sp.Basic], object],
    value: Callable[[sp.Basic], sp.Basic | None],
    rebuild: Callable[[sp.Basic, tuple[sp.Basic, ...]], sp.Basic] | None = None,
) -> sp.Basic:
    """``expr.replace(query, value)`` for a callable query and value, each distinct subexpression visited once.

    The same bottom-up rule as ``Basic.replace`` (simultaneous): the arguments
    first, the node rebuilt with ``func(*args)`` if one changed, then the node
    replaced by ``value(node)`` where ``query(node)`` holds.  ``query`` and
    ``value`` must be pure (the same node, the same answer), as they are for
    a rewrite rule.

    Parameters
    ----------
    expr : sympy.Basic
    query : callable
        node -> truthy where the node is to be replaced.
    value : callable
        node -> its replacement (``None`` or the node itself: kept).
    rebuild : callable, optional
        (node, new arguments) -> the rebuilt node; default ``node.func(*args)``, as SymPy.

    Returns
    -------
    sympy.Basic

    Examples
    --------
    >>> import sympy as sp
    >>> x = sp.Symbol("x")
    >>> replace(sp.sin(x) ** 2 + sp.sin(x), lambda e: isinstance(e, sp.sin), lambda e: sp.cos(e.args[0]))
    cos(x)**2 + cos(x)
    """
    memo: dict[sp.Basic, sp.Basic] = {}
    make = rebuild or (lambda node, args: node.func(*args))

    def walk(node: sp.Basic) -> sp.Basic:
        done = memo.get(node)
        if done is not None:
            return done
        rv = node
        args = node.args
        if args:
            new = tuple(walk(a) for a in args)
            if args != new:
                rv = make(node, new)
                if any(rv == a and a != b for a, b in zip(args, new)):  # already replaced: not again
                    memo[node] = rv
                    return rv
        result = query(rv)
        if result or result == {}:
            v = value(rv)
            if v is not None and v != rv:
                rv = v
        memo[node] = rv
        return rv

    return walk(expr)
