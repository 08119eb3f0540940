"""Cancellation-free differences e(h) - e(0), by a rewrite of the expression tree.

For small h, L(h) - L(0) computed as a subtraction of two nearly equal
numbers keeps only ~16 + log10(h) digits.  ``delta(e)`` instead rewrites the
difference with the rules

    D(a + b)   = Da + Db
    D(a b)     = Da b_h + a_0 Db
    D(sqrt a)  = Da / (sqrt a_h + sqrt a_0)
    D(a^n)     = Da sum_k a_h^k a_0^(n-1-k)           (integer n > 0)
    D(a^-n)    = -D(a^n) / (a_h^n a_0^n)
    D(a^(p/2)) = D(a^((p-1)/2) sqrt a)                 (odd p)
    D|a|       = Da (a_h + a_0) / (|a_h| + |a_0|)
    D(h)       = h,   D(c) = 0 for c free of h,

so that every subtraction left is one of exact zeros (terms free of h
cancel symbolically).  For instance sqrt(w^2 + h c) - |w| becomes
h c / (sqrt(w^2 + h c) + |w|).  The result is exact algebra: tests compare
it with the plain difference at moderate h and with 30-digit mpmath at
tiny h.
"""

from __future__ import annotations

import sympy as sp

from .symbols import as_sympy
from .symbols import h as h_sym

__all__ = ["delta", "delta_triple"]

Triple = tuple[sp.Expr, sp.Expr, sp.Expr]


def delta_triple(e: sp.Expr, h: sp.Symbol = h_sym, _memo: dict | None = None) -> Triple:
    """(e(h), e(0), e(h) - e(0)) with the difference in cancellation-free form."""
    memo = {} if _memo is None else _memo
    if e in memo:
        return memo[e]
    if not e.has(h):
        out: Triple = (e, e, sp.Integer(0))
    elif e == h:
        out = (h, sp.Integer(0), h)
    elif e.is_Add:
        parts = [delta_triple(a, h, memo) for a in e.args]
        out = (e, sp.Add(*[p[1] for p in parts]), sp.Add(*[p[2] for p in parts]))
    elif e.is_Mul:
        parts = [delta_triple(a, h, memo) for a in e.args]
        eh, e0, d = parts[0]
        for ah, a0, da in parts[1:]:
            d = d * ah + e0 * da if d != 0 else e0 * da
            eh, e0 = eh * ah, e0 * a0
        out = (e, e0, d)
    elif e.is_Pow and not e.exp.has(h):
        out = _pow(e, h, memo)
    elif isinstance(e, sp.Abs):
        ah, a0, da = delta_triple(e.args[0], h, memo)
        out = (e, sp.Abs(a0), da * (ah + a0) / (sp.Abs(ah) + sp.Abs(a0)))
    else:
        e0 = e.subs(h, 0)
        out = (e, e0, e - e0)  # no rule: plain difference (not met in the kernels)
    memo[e] = out
    return out


def _pow(e: sp.Pow, h: sp.Symbol, memo: dict) -> Triple:
    b, n = e.args
    bh, b0, db = delta_triple(b, h, memo)
    e0 = b0**n
    if db == 0:
        return (e, e0, sp.Integer(0))
    if n == sp.Rational(1, 2):
        return (e, e0, db / (sp.sqrt(bh) + sp.sqrt(b0)))
    if n.is_Integer and n > 0:
        k = int(n)
        s = sp.Add(*[bh**i * b0 ** (k - 1 - i) for i in range(k)])
        return (e, e0, db * s)
    if n.is_Rational and n.q == 2 and n > 0:
        # a^(p/2) = a^((p-1)/2) * sqrt(a)
        m = (n.p - 1) // 2
        return delta_triple(sp.Mul(sp.Pow(b, m, evaluate=False), sp.sqrt(b), evaluate=False), h, memo)[:1] + (
            e0,
            _product_delta(
                [
                    (bh**m, b0**m, _pow(sp.Pow(b, m, evaluate=False), h, memo)[2]),
                    (sp.sqrt(bh), sp.sqrt(b0), db / (sp.sqrt(bh) + sp.sqrt(b0))),
                ]
            ),
        )
    if n.is_Rational and n < 0:
        pos = _pow(sp.Pow(b, -n, evaluate=False), h, memo)
        return (e, e0, -pos[2] / (bh ** (-n) * b0 ** (-n)))
    return (e, e0, e - e0)


def _product_delta(parts: list[Triple]) -> sp.Expr:
    eh, e0, d = parts[0]
    for ah, a0, da in parts[1:]:
        d = d * ah + e0 * da
        eh, e0 = eh * ah, e0 * a0
    return d


def delta(e: sp.Expr, h: sp.Symbol = h_sym) -> sp.Expr:
    """e(h) - e(0) in cancellation-free form.

    Examples
    --------
    >>> w, c = sp.symbols("w c", positive=True)
    >>> delta(sp.sqrt(w**2 + h_sym * c))
    c*h/(w + sqrt(c*h + w**2))
    """
    return delta_triple(as_sympy(e), h)[2]
