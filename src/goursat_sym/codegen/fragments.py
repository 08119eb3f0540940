"""Pieces of kernel source shared by the emitters: the decorator, jets, parameter lines, op counts."""

from __future__ import annotations

from collections.abc import Sequence

import sympy as sp

from ..symbolic import derive
from ..symbolic.symbols import u, v

__all__ = ["DECOR", "jet_definitions", "rename_params", "ops", "param_lines", "needed_jets", "cse_list"]

#: ``nogil=True`` lets :meth:`goursat_sym.runtime.kernels.Kernels.__call__` run chunks on threads.
DECOR = '@numba.njit(cache=True, nogil=True, error_model="numpy")'


def jet_definitions(piece: tuple[sp.Expr, sp.Expr, sp.Expr], V1: sp.Expr, V2: sp.Expr) -> dict[sp.Symbol, sp.Expr]:
    """Jet symbol (``U1_2`` ...) -> its expression in u (v) and the parameters, for one piece."""
    js = derive.jet_symbols()
    defs: dict[sp.Symbol, sp.Expr] = {}
    for name, expr in zip(("U1", "U2", "U3"), piece):
        for k, s in enumerate(js[name]):
            defs[s] = sp.diff(expr, u, k)
    for name, expr in (("V1", V1), ("V2", V2)):
        for k, s in enumerate(js[name]):
            defs[s] = sp.diff(expr, v, k)
    return defs


def rename_params(expr: sp.Expr, names: Sequence[str]) -> sp.Expr:
    """Parameters ``a`` -> ``p_a`` (so that they cannot clash with kernel locals)."""
    rep = {s: sp.Symbol(f"p_{s.name}") for s in expr.free_symbols if s.name in set(names)}
    return expr.xreplace(rep)


def ops(pairs: Sequence[tuple[sp.Symbol, sp.Expr]], exprs: Sequence[sp.Expr]) -> int:
    """SymPy's operation count of CSE replacements and reduced expressions."""
    return int(sum(sp.count_ops(e) for _, e in pairs) + sum(sp.count_ops(e) for e in exprs))


def param_lines(exprs: Sequence[sp.Expr], params: tuple[str, ...], indent: str = "    ") -> list[str]:
    """``p_a = params[i]`` for every parameter the expressions use, in name order."""
    used = sorted({x.name[2:] for e in exprs for x in e.free_symbols if x.name.startswith("p_")})
    return [f"{indent}p_{n} = params[{params.index(n)}]" for n in used]


def needed_jets(outputs: Sequence[sp.Expr], jets: dict[sp.Symbol, sp.Expr]) -> list[sp.Symbol]:
    """The jet symbols the outputs use, in name order."""
    return sorted({s for e in outputs for s in e.free_symbols if s in jets}, key=lambda s: s.name)


def cse_list(exprs: Sequence[sp.Expr], prefix: str) -> tuple[list[tuple[sp.Symbol, sp.Expr]], list[sp.Expr]]:
    """``sympy.cse`` with canonical order and numbered symbols ``<prefix><i>`` (empty in, empty out)."""
    if not exprs:
        return [], []
    return sp.cse(list(exprs), symbols=sp.numbered_symbols(prefix), order="canonical")
