"""Rewrites of a kernel's expressions before printing: hoisted constants and staged sin/cos.

Two transformations that let a point loop run near the machine's limit:

* :func:`hoist_constants`: every maximal subexpression of the parameters only
  (``p_R1/cos(p_alpha1)``, ``1/p_R1`` ...) becomes a symbol ``_c<i>``
  computed once per call, before the loop.  Inside a sum or a product the
  parameter-only terms (factors) are grouped into one constant.  LLVM does
  not hoist such sin/cos calls out of the point loop by itself.
* :func:`stage_trig`: every ``sin(a)`` / ``cos(a)`` whose argument depends on
  the point becomes a pair of symbols computed by one vectorisable
  :func:`goursat_sym.runtime.vecmath.sincos` call on a named argument
  ``_t<i>``; nested calls are staged innermost first.

Both are pure functions of the expressions (deterministic: symbols are
numbered in the order of a canonical traversal).

>>> import sympy as sp
>>> p, x = sp.symbols("p_a x")
>>> consts, (e,) = hoist_constants([x * sp.cos(p) + 1 / p], {p})
>>> consts
[(_c0, cos(p_a)), (_c1, 1/p_a)]
>>> e
_c0*x + _c1
>>> stages, (f,) = stage_trig([sp.sin(2 * x) + sp.cos(2 * x)], set())
>>> stages
[[(_t0, 2*x, _s0, _k0)]]
>>> f
_k0 + _s0
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence

import sympy as sp
from sympy.functions.elementary.miscellaneous import MinMaxBase

from ..symbolic.symbols import as_sympy
from ..symbolic.treewalk import replace

__all__ = ["hoist_constants", "stage_trig", "shared_reciprocals", "shared_roots", "RECIP", "RSQRT"]

#: 1/x and 1/sqrt(x) as functions, so that CSE shares one division among all negative powers of x.
RECIP = sp.Function("_recip")
RSQRT = sp.Function("_rsqrt")


def _is_const(e: sp.Expr, params: set[sp.Symbol]) -> bool:
    """An expression of the parameters (and numbers) only, worth computing once: not an atom."""
    return not e.is_Atom and e.free_symbols <= params


def hoist_constants(
    exprs: Sequence[sp.Expr], params: Iterable[sp.Symbol], prefix: str = "_c"
) -> tuple[list[tuple[sp.Symbol, sp.Expr]], list[sp.Expr]]:
    """Replace maximal parameter-only subexpressions by symbols ``<prefix><i>``.

    Returns the ``(symbol, expression)`` definitions in order of first use and
    the rewritten expressions.  Numbers and bare parameters are left alone.
    """
    P = set(params)
    defs: dict[sp.Expr, sp.Symbol] = {}
    order: list[tuple[sp.Symbol, sp.Expr]] = []

    def name(e: sp.Expr) -> sp.Symbol:
        if e not in defs:
            defs[e] = sp.Symbol(f"{prefix}{len(defs)}")
            order.append((defs[e], e))
        return defs[e]

    def visit(e: sp.Expr) -> sp.Expr:
        if e.is_Atom:
            return e
        if _is_const(e, P):
            return name(e)
        if isinstance(e, (sp.Add, sp.Mul)):
            const = [a for a in e.args if a.free_symbols <= P and not a.is_Number]
            rest = [visit(a) for a in e.args if not (a.free_symbols <= P and not a.is_Number)]
            if len(const) == 1 and const[0].is_Atom:
                return e.func(*rest, const[0], evaluate=False) if rest else const[0]
            if const:
                grouped = name(e.func(*const))
                return e.func(*rest, grouped, evaluate=False)
            return e.func(*rest, evaluate=False)
        return e.func(*[visit(a) for a in e.args])

    out = [visit(as_sympy(e)) for e in exprs]
    return order, [as_sympy(e) for e in out]


def _innermost_trig(exprs: Sequence[sp.Expr], params: set[sp.Symbol]) -> list[sp.Expr]:
    """Arguments of sin/cos calls that contain no other sin/cos and depend on more than the parameters."""
    found: list[sp.Expr] = []
    seen: set[sp.Expr] = set()
    for e in exprs:
        for node in sp.preorder_traversal(e):
            if isinstance(node, (sp.sin, sp.cos)):
                a = node.args[0]
                if a.has(sp.sin, sp.cos) or a.free_symbols <= params or a in seen:
                    continue
                seen.add(a)
                found.append(a)
    return found


def stage_trig(
    exprs: Sequence[sp.Expr], params: Iterable[sp.Symbol]
) -> tuple[list[list[tuple[sp.Symbol, sp.Expr, sp.Symbol, sp.Symbol]]], list[sp.Expr]]:
    """Stage the point-dependent sin/cos calls of ``exprs``, innermost first.

    Returns ``stages``: a list of stages, each a list of ``(t, arg, s, c)``
    meaning ``t = arg; s, c = sincos(t)`` (an argument only refers to symbols
    of earlier stages), and the expressions with ``sin(arg) -> s``,
    ``cos(arg) -> c``.
    """
    P = set(params)
    cur = [as_sympy(e) for e in exprs]
    stages: list[list[tuple[sp.Symbol, sp.Expr, sp.Symbol, sp.Symbol]]] = []
    n = 0
    while True:
        args = _innermost_trig(cur, P)
        if not args:
            return stages, cur
        stage = []
        rep: dict[sp.Expr, sp.Symbol] = {}
        for a in args:
            t, s, c = sp.Symbol(f"_t{n}"), sp.Symbol(f"_s{n}"), sp.Symbol(f"_k{n}")
            n += 1
            stage.append((t, a, s, c))
            rep[sp.sin(a)] = s
            rep[sp.cos(a)] = c
        stages.append(stage)
        cur = [e.xreplace(rep) for e in cur]


def shared_reciprocals(exprs: Sequence[sp.Expr]) -> list[sp.Expr]:
    """Negative powers as powers of one reciprocal: x**-n -> RECIP(x)**n, x**(-n/2) -> RSQRT(x)**n.

    After CSE every base is divided once: ``1/(V**4 W**2)``, ``1/V**2`` and
    ``1/sqrt(W)`` cost two divisions instead of three (the divider, not the
    multipliers, bounds the vectorised loops).  The printer
    writes RECIP(x) as ``(1.0/(x))`` and RSQRT(x) as ``(1.0/math.sqrt(x))``.
    A base that also has a half-integer power gets only RSQRT (1/x = RSQRT(x)**2),
    and 1/|x| becomes |RECIP(x)|.

    >>> x, y = sp.symbols("x y", positive=True)
    >>> shared_reciprocals([1 / (x**2 * y), 1 / y**3])
    [_recip(x)**2*_recip(y), _recip(y)**3]
    >>> shared_reciprocals([1 / (x**2 * y), y / sp.sqrt(x) ** 3])
    [_recip(y)*_rsqrt(x)**4, y*_rsqrt(x)**3]
    """
    out = [as_sympy(e) for e in exprs]
    halves = {p.base for e in out for p in e.atoms(sp.Pow) if p.exp.is_Rational and p.exp.is_negative and p.exp.q == 2}

    def rewrite(e: sp.Expr) -> sp.Expr:
        b, n = e.args
        if b in halves:  # 1/b = (1/sqrt(b))**2: one division serves both
            return RSQRT(b) ** int(-2 * n)
        if isinstance(b, sp.Abs):  # 1/|x| = |1/x|: shares 1/x
            return sp.Abs(RECIP(b.args[0]), evaluate=False) ** int(-n)
        return RECIP(b) ** int(-n)

    def is_neg_power(e: sp.Expr) -> bool:
        return bool(e.is_Pow and e.exp.is_Rational and e.exp.is_negative and (e.exp.q in (1, 2)))

    def rebuild(node: sp.Basic, args: tuple[sp.Basic, ...]) -> sp.Basic:
        # Max/Min as they are: CSE's rebuild already compared their arguments (factor_terms of each
        # difference, the dearest step here), and RECIP/RSQRT make no sign known that was not.
        return node.func(*args, evaluate=False) if isinstance(node, MinMaxBase) else node.func(*args)

    return [replace(e, is_neg_power, rewrite, rebuild) for e in out]


def _half_power(e: sp.Expr) -> tuple[sp.Symbol, sp.Rational] | None:
    """(b, n) if ``e`` is b**n of a symbol b with n = k/2, k odd, else None."""
    if e.is_Pow and e.base.is_Symbol and e.exp.is_Rational and e.exp.q == 2:
        return e.base, e.exp
    return None


def _from_root(e: sp.Expr, b: sp.Symbol, n: sp.Rational, r: sp.Symbol) -> sp.Expr:
    """``e`` = b**n (or RSQRT(b)) from r = sqrt(b), in the printer's own forms (the same bits).

    sqrt(b) -> r, b**(3/2) -> b*r, 1/sqrt(b) -> 1/r, b**(-3/2) -> 1/(b*r), and
    RSQRT(b) -> RECIP(r) (``1.0/math.sqrt(b)`` -> ``1.0/(r)``).
    """
    if isinstance(e, RSQRT):
        return RECIP(r)
    k = abs(n) - sp.S.Half
    whole = r * b ** int(k) if k else r
    return whole if n > 0 else 1 / whole


def _roots_of(e: sp.Expr) -> Iterator[tuple[sp.Expr, sp.Symbol, sp.Rational]]:
    """The half-integer powers of symbols in ``e``: (node, base, exponent); ``RSQRT(b)`` as b**(-1/2)."""
    for node in sp.preorder_traversal(e):
        if isinstance(node, RSQRT) and node.args[0].is_Symbol:
            yield node, node.args[0], sp.Rational(-1, 2)
        else:
            hp = _half_power(node)
            if hp is not None:
                yield node, *hp


def shared_roots(
    pairs: Sequence[tuple[sp.Symbol, sp.Expr]], red: Sequence[sp.Expr], prefix: str
) -> tuple[list[tuple[sp.Symbol, sp.Expr]], list[sp.Expr]]:
    """CSE output with one square root per base: ``sqrt(x)``, ``1/sqrt(x)``, ``x**(3/2)`` read one ``<prefix>r<i>``.

    CSE shares equal subexpressions, but ``sqrt(W)``, ``1/sqrt(W)`` and
    ``W**(3/2)`` are different powers of W, each printed with its own
    ``math.sqrt(W)``: the divider computes the same root two or three times.
    For every base (a CSE symbol, since it is used more than once) with
    half-integer powers of two exponents or more, a new replacement
    ``<prefix>r<i> = sqrt(W)`` goes just before the first replacement that uses
    a root of W, and the powers read it (:func:`_from_root`: the bits of the
    printer's forms, ``1.0/math.sqrt(W)``, ``W*math.sqrt(W)``...).  Done on CSE's
    output, not its input: the input expressions are trees too large to
    traverse again (the gradient families).

    >>> x, y, z = sp.symbols("x y z")
    >>> shared_roots([(x, y + 1)], [sp.sqrt(x) + z / sp.sqrt(x), x ** sp.Rational(3, 2), sp.sqrt(y)], "_x")
    ([(x, y + 1), (_xr0, sqrt(x))], [_xr0 + z/_xr0, _xr0*x, sqrt(y)])
    """
    exprs = [e for _, e in pairs] + list(red)
    kinds: dict[sp.Symbol, set[sp.Rational]] = {}
    first: dict[sp.Symbol, int] = {}
    for i, e in enumerate(exprs):
        for _, b, n in _roots_of(e):
            kinds.setdefault(b, set()).add(n)
            first.setdefault(b, i)
    rooted = sorted((b for b, k in kinds.items() if len(k) > 1), key=lambda b: (first[b], b.name))
    if not rooted:
        return list(pairs), list(red)
    roots = {b: sp.Symbol(f"{prefix}r{i}") for i, b in enumerate(rooted)}

    def swap(e: sp.Expr) -> sp.Expr:
        table = {node: _from_root(node, b, n, roots[b]) for node, b, n in _roots_of(e) if b in roots}
        return e.xreplace(table) if table else e

    new_pairs: list[tuple[sp.Symbol, sp.Expr]] = []
    for i, (a, e) in enumerate(pairs):
        new_pairs += [(roots[b], sp.sqrt(b)) for b in rooted if first[b] == i]
        new_pairs.append((a, swap(e)))
    new_pairs += [(roots[b], sp.sqrt(b)) for b in rooted if first[b] >= len(pairs)]
    return new_pairs, [swap(e) for e in red]
