"""The parse of each input field, as module-level functions that :class:`~.lazyexpr.LazyExpr` calls.

The eager route (a surface seen for the first time) and the lazy one (found
by its text key) call the same functions on the same values, so ``s.U1`` is
the same expression either way.  SymPy is imported on the first call.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from .lazyexpr import LazyExpr

__all__ = ["parse_piece_field", "parse_bound_piece_field", "parse_meridian_field", "lazy"]

#: What a piece's U1, U2, U3 may not contain (they are functions of u and the parameters).
PIECE_FORBIDDEN = ("v", "h", "eps")


def parse_piece_field(value: Any, what: str) -> Any:
    """U1, U2 or U3 of a :class:`~.piece.Piece`: a real expression of u and free symbols."""
    from ..symbolic.symbols import to_expr

    return to_expr(value, what, allowed=None, forbidden=PIECE_FORBIDDEN)


def rebind(expr: Any, param_names: Sequence[str]) -> Any:
    """``expr`` with every free symbol other than u replaced by the real parameter symbol of its name."""
    import sympy as sp

    from ..symbolic.symbols import u

    allowed = {u, *(sp.Symbol(n, real=True) for n in param_names)}
    rep = {s: sp.Symbol(s.name, real=True) for s in expr.free_symbols if s not in allowed}
    return expr.xreplace(rep) if rep else expr


def parse_bound_piece_field(value: Any, what: str, param_names: tuple[str, ...]) -> Any:
    """A piece field of a surface: :func:`parse_piece_field`, its symbols bound to the real parameters."""
    inner = value.value if isinstance(value, LazyExpr) else parse_piece_field(value, what)
    return rebind(inner, param_names)


def parse_meridian_field(value: Any, what: str, param_names: tuple[str, ...]) -> Any:
    """V1 or V2: a real expression of v and the parameters."""
    import sympy as sp

    from ..symbolic.symbols import to_expr, v

    raw = value.value if isinstance(value, LazyExpr) else value
    return to_expr(raw, what, allowed=[v, *(sp.Symbol(n, real=True) for n in param_names)])


def lazy(text: str, make: Any, *args: Any) -> LazyExpr:
    """``LazyExpr(text, make, *args)``."""
    return LazyExpr(text, make, *args)
