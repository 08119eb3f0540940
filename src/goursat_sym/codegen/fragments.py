"""Pieces of kernel source shared by the emitters: the decorator, jets, parameter lines, op counts."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from functools import cache
from typing import TYPE_CHECKING

import sympy as sp

from ..kernelspec import FAMILIES, Family, family_outputs
from ..symbolic import derive, sensitivity
from ..symbolic.expressions import family_expressions
from ..symbolic.symbols import as_sympy, u, v
from ..symbolic.treewalk import free_symbols
from .hoist import shared_roots

if TYPE_CHECKING:
    from .expression_set import ExpressionSet

__all__ = [
    "DECOR",
    "DECOR_INLINE",
    "jet_definitions",
    "rename_params",
    "ops",
    "param_lines",
    "needed_jets",
    "cse_list",
    "concrete_family",
    "piece_inputs",
    "u3_zero",
]

#: ``nogil=True`` lets :meth:`goursat_sym.runtime.kernels.Kernels.__call__` run chunks on threads.
DECOR = '@numba.njit(cache=True, nogil=True, error_model="numpy")'
DECOR_INLINE = '@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")'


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
    return sorted((s for s in free_symbols(outputs) if s in jets), key=lambda s: s.name)


def cse_list(exprs: Sequence[sp.Expr], prefix: str) -> tuple[list[tuple[sp.Symbol, sp.Expr]], list[sp.Expr]]:
    """``sympy.cse`` with canonical order and numbered symbols ``<prefix><i>`` (empty in, empty out).

    Each square root of a base is computed once (:func:`.hoist.shared_roots`).

    Cached by the expressions: the pieces of one U3 variant and the grid driver
    share their jet-level outputs, so a family's CSE runs once per variant (the costliest step of deriving).
    """
    if not exprs:
        return [], []
    pairs, red = _cse(tuple(exprs), prefix)
    return list(pairs), list(red)


@cache
def _cse(exprs: tuple[sp.Expr, ...], prefix: str) -> tuple[tuple[tuple[sp.Symbol, sp.Expr], ...], tuple[sp.Expr, ...]]:
    pairs, red = sp.cse(list(exprs), symbols=sp.numbered_symbols(prefix), order="canonical")
    pairs, red = shared_roots(pairs, red, prefix)
    return tuple(pairs), tuple(red)


def u3_zero(piece: tuple[sp.Expr, sp.Expr, sp.Expr]) -> bool:
    """Whether the piece has U3 = 0 (its kernels then carry no U3 terms)."""
    return bool(as_sympy(piece[2]) == 0)


def concrete_family(fname: str, params: tuple[str, ...]) -> Family:
    """The family with the output columns of a module with ``params`` (sensitivities in p: one set per p)."""
    return replace(FAMILIES[fname], outputs=family_outputs(fname, params))


@cache
def _zero_sensitivities(es: ExpressionSet) -> frozenset[sp.Symbol]:
    """The jet sensitivities ``<J>__<p>`` that vanish on every piece (a jet that does not depend on p)."""
    zero: set[sp.Symbol] | None = None
    for piece in es.pieces:
        d = sensitivity.jet_sensitivities(jet_definitions(piece, es.V1, es.V2), es.params)
        z = {s for s, e in d.items() if e == 0}
        zero = z if zero is None else zero & z
    return frozenset(zero or ())


def piece_inputs(fname: str, es: ExpressionSet, k: int) -> tuple[list[sp.Expr], dict[sp.Symbol, sp.Expr]]:
    """The output expressions of family ``fname`` on piece k of ``es`` (in jets) and the jets that define them.

    A sensitivity family in the parameters gets
    :func:`goursat_sym.symbolic.sensitivity.param_derivatives` of its base's
    outputs, and the jets their sensitivities ``<J>__<p>`` (those that vanish on
    every piece left out, so that every piece of one U3 variant has the same
    outputs: the grid drivers share one row loop between them).
    """
    fam = FAMILIES[fname]
    piece = es.pieces[0 if fam.axis == "v" else k]
    outputs = family_expressions(fname, u3_zero(piece))
    jets = jet_definitions(piece, es.V1, es.V2)
    if fam.wrt == "params":
        outputs = sensitivity.param_derivatives(outputs, es.params, _zero_sensitivities(es))
        jets = {**jets, **sensitivity.jet_sensitivities(jets, es.params)}
    return outputs, jets
