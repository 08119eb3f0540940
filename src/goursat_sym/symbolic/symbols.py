"""The coordinate symbols and the parsing of user expressions.

``u`` runs along the profile (U1, U2, U3), ``v`` along the meridian (V1, V2),
``h`` is the deformation parameter and ``eps`` the fold sign epsilon = +-1.
Strings are parsed by the grammar of :mod:`.grammar` (never evaluated as Python);
decimals and floats become exact rationals.
"""

from __future__ import annotations

from collections.abc import Iterable

import sympy as sp

from ..errors import ExpressionError, UnknownSymbolError
from . import grammar
from .names import RESERVED, check_param_name

__all__ = ["u", "v", "h", "eps", "RESERVED", "to_expr", "as_sympy", "check_param_name"]

u = sp.Symbol("u", real=True)
v = sp.Symbol("v", real=True)
h = sp.Symbol("h", nonnegative=True)
eps = sp.Symbol("eps", real=True)


def as_sympy(value: object) -> sp.Basic:
    """A SymPy object for an expression or a number the package built; never text.

    ``sympy.sympify(value, strict=True)``: a string is refused (``SympifyError``), so no text reaches
    SymPy's ``eval``-based parser here; the user's text goes through :func:`to_expr` (our grammar).

    >>> as_sympy(0), as_sympy(u + 1)
    (0, u + 1)
    """
    return sp.sympify(value, strict=True)


def to_expr(value: object, what: str, allowed: Iterable[sp.Symbol] | None, forbidden: Iterable[str] = ()) -> sp.Expr:
    """Turn a SymPy expression, number or string into a real SymPy expression.

    Parameters
    ----------
    value : sympy.Expr, int, float or str
        The user's expression.  Strings are parsed by :func:`.grammar.parse`
        (no ``eval``: numbers, names, + - * / ** and a list of functions), in
        which ``u``, ``v`` and the parameter names are the real symbols of this
        package and a decimal such as ``0.3`` is the exact rational 3/10.  A
        float, or a SymPy ``Float`` inside an expression, becomes the exact
        rational of its binary value (``sympy.Rational(x)``), so proofs on it
        are exact and the kernels compute with the same double.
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
            f"{what}: expected a SymPy expression, a number or a string, got {value!r}. Give {what} as e.g. 'cos(u)'."
        )
    if isinstance(value, str):
        expr = grammar.parse(value, what, local)
    elif isinstance(value, (int, float, sp.Basic)):
        expr = _exact(value, what)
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
    else:
        unknown = sorted(s.name for s in expr.free_symbols if s not in set(allowed))
        if unknown:
            raise UnknownSymbolError(
                f"{what}: expected only the symbols {sorted(s.name for s in allowed)}, got {unknown} in {expr}. "
                "Add the missing names to params=... with a value, or fix the expression."
            )
    if expr.has(sp.I) or expr.has(sp.zoo) or expr.has(sp.nan) or expr.has(sp.oo):
        raise ExpressionError(f"{what}: expected a finite real expression, got {expr}. Remove I, oo or nan.")
    undefined = [f for f in expr.atoms(sp.Function) if isinstance(f.func, sp.core.function.UndefinedFunction)]
    if undefined:
        raise ExpressionError(
            f"{what}: expected explicit functions, got undefined {sorted(map(str, undefined))}. "
            "Write the function out, e.g. 'cos(u)'."
        )
    return expr


def _exact(value: int | float | sp.Basic, what: str) -> sp.Basic:
    """A number or SymPy object with every float replaced by the exact rational of its binary value."""
    if isinstance(value, int):
        return sp.Integer(value)
    if isinstance(value, float):
        value = sp.Float(value)
    floats = value.atoms(sp.Float)
    bad = [f for f in floats if not f.is_finite]
    if bad:
        raise ExpressionError(
            f"{what}: expected a finite real expression, got the float {bad[0]} in {value}. Remove inf and nan."
        )
    return value.xreplace({f: sp.Rational(f) for f in floats}) if floats else value
