"""The expressions a user would hand to ``sympy.lambdify`` or SymEngine, and the peers built from them."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from goursat_sym.codegen.fragments import jet_definitions as _jet_definitions
from goursat_sym.model.surface import GoursatSurface
from goursat_sym.symbolic.expressions import family_expressions
from goursat_sym.symbolic.symbols import eps, h, u, v

from .cases import param_symbols

__all__ = ["family_exprs", "cse_ops", "symengine_lambdify"]


def family_exprs(s: GoursatSurface, k: int, family: str) -> list[Any]:
    """``family``'s outputs on piece ``k`` as explicit SymPy expressions in u, v, h, eps (parameters substituted).

    The generic jet expressions of ``symbolic.expressions.family_expressions``
    with the piece's derivatives and the parameter values put in; this is what
    a user would lambdify.
    """
    import sympy as sp

    piece = s.pieces[k]
    pvals = param_symbols(s)
    jets = _jet_definitions((piece.U1, piece.U2, piece.U3), s.V1, s.V2)
    jets = {j: e.xreplace(pvals) for j, e in jets.items()}
    u3_zero = bool(sp.sympify(piece.U3) == 0)  # piece.U3 is a parsed SymPy expression, never a string
    exprs = [_substituted(e, jets) for e in family_expressions(family, u3_zero=u3_zero)]
    extra = set().union(*(e.free_symbols for e in exprs)) - {u, v, h, eps}
    if extra:
        raise RuntimeError(f"{family}: expected expressions in u, v, h, eps only, got also {sorted(map(str, extra))}")
    return exprs


def _substituted(expr: Any, jets: dict[Any, Any]) -> Any:
    """``expr.xreplace(jets)`` with its ``Max`` nodes rebuilt unevaluated.

    An evaluated ``sympy.Max`` of the substituted discriminant searches for a
    proof that one argument dominates (``factor_terms``: seconds per piece) and
    finds none, as in ``symbolic.expressions._sqrt_max0``; holding each Max as an
    undefined function through the substitution gives the same expression.
    """
    import sympy as sp

    held = sp.Function("_held_max")
    maxes = {m: held(*m.args) for m in expr.atoms(sp.Max)}
    out = expr.xreplace(maxes).xreplace(jets)
    return out.replace(held, lambda *args: sp.Max(*args, evaluate=False)) if maxes else out


def cse_ops(exprs: list[Any]) -> tuple[int, int]:
    """Operations NumPy runs for ``lambdify(..., cse=True)`` (``count_ops`` after ``sympy.cse``), and its sin/cos."""
    import sympy as sp

    repl, red = sp.cse(exprs)
    parts = [e for _, e in repl] + list(red)
    trig = sum(len(e.atoms(sp.sin, sp.cos)) for e in parts)
    return int(sum(sp.count_ops(e) for e in parts)), int(trig)


def symengine_lambdify(args: list[Any], exprs: list[Any], build: dict[str, float]) -> Callable[..., Any] | None:
    """SymEngine's ``Lambdify(..., backend="llvm", cse=True)``, or None without SymEngine or its LLVM backend.

    The build time is stored in ``build["SymEngine Lambdify llvm"]``; the function is
    called once on a (2, 4) array so that a backend failure shows here, not in a timing loop.
    """
    try:
        import symengine as se
    except ImportError:
        return None
    if not getattr(se, "have_llvm", False):
        return None
    try:
        t0 = time.perf_counter()
        f = se.Lambdify(args, exprs, backend="llvm", cse=True)
        build["SymEngine Lambdify llvm"] = time.perf_counter() - t0
        f(np.zeros((2, 4)) + 0.5)
        return f
    except Exception:  # any backend failure means "not available"
        return None
