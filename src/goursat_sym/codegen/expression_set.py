"""The symbolic inputs of one generated module and their hash.

The inputs hash covers the expressions (``sympy.srepr``), the parameter
list, ``GENERATOR_VERSION`` and the source of the generator itself
(:func:`generator_fingerprint`), so any change of the generator makes every
cached module stale.  It does not cover the families: one module serves an
expression set, whichever of its families have been generated so far (a
module file holds some; the others are derived into family files on first
use, see :mod:`.store`).  Importing this module does not import SymPy.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import ExpressionError
from ..kernelspec import ALL_FAMILIES, CHAINED_FAMILIES, FAMILIES, JET_ORDER

if TYPE_CHECKING:
    import sympy as sp

__all__ = ["GENERATOR_VERSION", "ExpressionSet", "generator_fingerprint", "inputs_hash", "chain_inputs_hash"]

#: Bump when the generated text changes for the same inputs.
GENERATOR_VERSION = "5"

#: The files whose text determines the generated text (relative to the package).
GENERATOR_SOURCES: tuple[str, ...] = (
    "kernelspec.py",
    "codegen/printer.py",
    "codegen/emit.py",
    "codegen/fragments.py",
    "codegen/hoist.py",
    "codegen/jetcode.py",
    "codegen/pointwise.py",
    "codegen/grid_driver.py",
    "codegen/arrays.py",
    "codegen/jet_kernels.py",
    "codegen/layout.py",
    "runtime/blocks.py",
    "runtime/vecmath.py",
    "runtime/libm_arrays.py",
    "symbolic/derive.py",
    "symbolic/difference.py",
    "symbolic/differentiate.py",
    "symbolic/treewalk.py",
    "symbolic/expressions.py",
    "symbolic/sensitivity.py",
)


@dataclass(frozen=True)
class ExpressionSet:
    """The symbolic inputs of one generated module.

    Parameters
    ----------
    pieces : tuple of (U1, U2, U3)
        SymPy expressions in ``u`` and the parameters, one triple per piece.
    V1, V2 : sympy.Expr
        Expressions in ``v`` and the parameters.
    params : tuple of str
        Parameter names in the order of the kernels' ``params`` array.
    families : tuple of str
        Kernel families to generate (not part of the inputs hash).
    name : str
        Module name (file stem).
    text_key : str, optional
        The key of the input text this set was built from, written in the
        module header: a process finds the module from the text without SymPy
        (built-ins: :func:`goursat_sym.codegen.store.find_builtin`; user
        surfaces: the index, :func:`goursat_sym.codegen.index.lookup`, which
        checks it).  Not part of the inputs hash nor of equality.
    """

    pieces: tuple[tuple[sp.Expr, sp.Expr, sp.Expr], ...]
    V1: sp.Expr
    V2: sp.Expr
    params: tuple[str, ...]
    families: tuple[str, ...] = ALL_FAMILIES
    name: str = "surface"
    text_key: str | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        # The generator calls sympy.sympify on these fields: a string there would be evaluated as Python.
        fields = [("V1", self.V1), ("V2", self.V2)] + [
            (f"piece {k} {n}", x) for k, p in enumerate(self.pieces) for n, x in zip(("U1", "U2", "U3"), p)
        ]
        for what, x in fields:
            if isinstance(x, str):
                raise ExpressionError(
                    f"ExpressionSet {what}: expected a SymPy expression, got the string {x!r}. "
                    "Parse text with goursat_sym.symbolic.symbols.to_expr (or build a "
                    "GoursatSurface) first."
                )


@cache
def generator_fingerprint() -> str:
    """SHA-256 of the generator's own source (:data:`GENERATOR_SOURCES`).

    Part of every inputs hash, so that a change of the generator makes every
    cached module stale without anyone having to remember to bump
    ``GENERATOR_VERSION``.
    """
    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for name in GENERATOR_SOURCES:
        h.update((root / name).read_bytes())
    return h.hexdigest()


def inputs_hash(es: ExpressionSet) -> str:
    """SHA-256 of everything that determines the generated kernels (not the versions, not the families)."""
    import sympy as sp

    parts = [
        f"generator={GENERATOR_VERSION}:{generator_fingerprint()}",
        f"params={','.join(es.params)}",
    ]
    for k, (a, b, c) in enumerate(es.pieces):
        parts.append(f"piece{k}:{sp.srepr(a)}|{sp.srepr(b)}|{sp.srepr(c)}")
    parts.append(f"V:{sp.srepr(es.V1)}|{sp.srepr(es.V2)}")
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()


@cache
def chain_inputs_hash() -> str:
    """SHA-256 of what determines the shared jet kernels (:mod:`.jet_kernels`), without SymPy.

    The generator (version and source, which holds the derivation) and the chained families'
    declarations: their bases, outputs and the jets.
    """
    spec = [(f, FAMILIES[f].base, FAMILIES[f].wrt, FAMILIES[f].outputs, FAMILIES[f].axis) for f in CHAINED_FAMILIES]
    text = f"jet-kernels\ngenerator={GENERATOR_VERSION}:{generator_fingerprint()}\njets={JET_ORDER!r}\n{spec!r}"
    return hashlib.sha256(text.encode()).hexdigest()
