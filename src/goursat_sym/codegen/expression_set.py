"""The symbolic inputs of one generated module and their hash.

The inputs hash covers the expressions (``sympy.srepr``), the parameter and
family lists, ``GENERATOR_VERSION`` and the source of the generator itself
(:func:`generator_fingerprint`), so any change of the generator makes every
cached module stale.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import sympy as sp

from ..kernelspec import ALL_FAMILIES

__all__ = ["GENERATOR_VERSION", "ExpressionSet", "generator_fingerprint", "inputs_hash"]

#: Bump when the generated text changes for the same inputs.
GENERATOR_VERSION = "1"

#: The files whose text determines the generated text (relative to the package).
GENERATOR_SOURCES: tuple[str, ...] = (
    "kernelspec.py",
    "codegen/printer.py",
    "codegen/emit.py",
    "symbolic/derive.py",
    "symbolic/difference.py",
    "symbolic/expressions.py",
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
        Kernel families to generate.
    name : str
        Module name (file stem).
    """

    pieces: tuple[tuple[sp.Expr, sp.Expr, sp.Expr], ...]
    V1: sp.Expr
    V2: sp.Expr
    params: tuple[str, ...]
    families: tuple[str, ...] = ALL_FAMILIES
    name: str = "surface"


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
    """SHA-256 of everything that determines the generated text (not the versions)."""
    parts = [
        f"generator={GENERATOR_VERSION}:{generator_fingerprint()}",
        f"params={','.join(es.params)}",
        f"families={','.join(es.families)}",
    ]
    for k, (a, b, c) in enumerate(es.pieces):
        parts.append(f"piece{k}:{sp.srepr(a)}|{sp.srepr(b)}|{sp.srepr(c)}")
    parts.append(f"V:{sp.srepr(es.V1)}|{sp.srepr(es.V2)}")
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()
