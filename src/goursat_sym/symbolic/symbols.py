"""The coordinate symbols and the parsing of user expressions.

``u`` runs along the profile (U1, U2, U3), ``v`` along the meridian (V1, V2),
``h`` is the deformation parameter and ``eps`` the fold sign epsilon = +-1.
"""

from __future__ import annotations

from collections.abc import Iterable

import sympy as sp

from ..errors import ExpressionError, UnknownSymbolError
from .names import RESERVED, check_param_name

__all__ = ["u", "v", "h", "eps", "RESERVED", "to_expr", "check_param_name"]

u = sp.Symbol("u", real=True)
v = sp.Symbol("v", real=True)
h = sp.Symbol("h", nonnegative=True)
eps = sp.Symbol("eps", real=True)


def to_expr(
    value: object, what: str, allowed: Iterable[sp.Symbol] | None, forbidden: Iterable[str] = ()
) -> sp.Expr:
    """Turn a SymPy expression, number or string into a real SymPy expression.

    Parameters
    ----------
    value : sympy.Expr, int, float or str
        The user's expression.  Strings are parsed with :func:`sympy.sympify`,
        in which ``u``, ``v`` and the parameter names are the real symbols of
        this package.
    what : str
        Name used in error messages, e.g. ``"U1"``.
    allowed : iterable of sympy.Symbol or None
        Symbols the expression may contain; ``None`` allows any symbol
        whose name is not in ``forbidden`` (checked later against params).
    forbidden : iterable of str
        Names that may not appear (with ``allowed=None``).

    Returns
    -------
    sympy.Expr

    Examples
    --------
    >>> to_expr("2 + cos(u)", "U1", [u])
    cos(u) + 2
    """
    allowed = None if allowed is None else list(allowed)
    local = {s.name: s for s in (allowed or [])}
    local.update({"u": u, "v": v})
    if isinstance(value, bool) or value is None:
        raise ExpressionError(
            f"{what}: expected a SymPy expression, a number or a string, got {value!r}. "
            f"Give {what} as e.g. 'cos(u)'."
        )
    if isinstance(value, str):
        try:
            expr = sp.sympify(value, locals=local, rational=False)
        except (sp.SympifyError, SyntaxError, TypeError, ValueError, AttributeError) as exc:
            raise ExpressionError(
                f"{what}: expected an expression SymPy can parse, got {value!r} ({exc.__class__.__name__}). "
                "Check the spelling and use ** for powers."
            ) from None
    elif isinstance(value, (int, float, sp.Basic)):
        expr = sp.sympify(value)
        # Re-bind symbols that merely share a name with ours (different assumptions).
        rebind = {s: local[s.name] for s in expr.free_symbols if s.name in local and s != local[s.name]}
        if rebind:
            expr = expr.xreplace(rebind)
    else:
        raise ExpressionError(
            f"{what}: expected a SymPy expression, a number or a string, got {type(value).__name__}. "
            f"Give {what} as e.g. 'cos(u)'."
        )
    if not isinstance(expr, sp.Expr):
        raise ExpressionError(
            f"{what}: expected a scalar expression, got {expr!r} of type {type(expr).__name__}. "
            "Give one real-valued expression."
        )
    if allowed is None:
        bad = sorted(s.name for s in expr.free_symbols if s.name in set(forbidden))
        if bad:
            raise UnknownSymbolError(
                f"{what}: expected no {sorted(forbidden)} here, got {bad} in {expr}. "
                f"{what} is a function of u (and parameters) only."
            )
        unknown = []
    else:
        unknown = sorted(s.name for s in expr.free_symbols if s not in set(allowed))
    if unknown:
        raise UnknownSymbolError(
            f"{what}: expected only the symbols {sorted(s.name for s in allowed)}, got {unknown} in {expr}. "
            "Add the missing names to params=... with a value, or fix the expression."
        )
    if expr.has(sp.I) or expr.has(sp.zoo) or expr.has(sp.nan) or expr.has(sp.oo):
        raise ExpressionError(
            f"{what}: expected a finite real expression, got {expr}. Remove I, oo or nan."
        )
    undefined = [f for f in expr.atoms(sp.Function) if isinstance(f.func, sp.core.function.UndefinedFunction)]
    if undefined:
        raise ExpressionError(
            f"{what}: expected explicit functions, got undefined {sorted(map(str, undefined))}. "
            "Write the function out, e.g. 'cos(u)'."
        )
    return expr
