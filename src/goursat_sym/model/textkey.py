"""The text key of a surface: SHA-256 of the input text that determines its kernel module, without SymPy.

The module of a user surface is named by the inputs hash of its SymPy
expressions; computing that means importing SymPy (~0.3-0.6 s) and parsing.
The text key is formed from what the user typed instead: each expression as
given (a string, an int or a float; type-tagged), the parameter names, and
the sources of everything that turns that text into the module (the
generator, :func:`~goursat_sym.codegen.expression_set.generator_fingerprint`,
and the parser, :data:`PARSER_SOURCES`), so editing either gives new keys.
Built-in families key their expressions by the source file that builds them
(``LazyExpr`` texts ``builtin:...``).  SymPy objects have no text: a surface
given them takes the SymPy route.  Texts are keyed by their spelling under the
grammar (spacing and the written form of numbers do not count); two different
trees for one expression ("2 + cos(u)", "cos(u) + 2") have two keys and two
module files, each with its key in its header (the index checks it); in one
process they share the loaded kernels.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Sequence
from fractions import Fraction
from functools import cache
from pathlib import Path
from typing import Any

from ..codegen.expression_set import generator_fingerprint
from ..symbolic.grammar_tree import canonical_text
from .lazyexpr import LazyExpr

__all__ = ["PARSER_SOURCES", "parser_fingerprint", "text_of", "text_key", "source_fingerprint"]

#: The files (relative to the package) whose text decides how input text becomes expressions and keys.
PARSER_SOURCES: tuple[str, ...] = (
    "symbolic/symbols.py",
    "symbolic/grammar.py",
    "symbolic/grammar_source.py",
    "symbolic/grammar_tree.py",
    "symbolic/names.py",
    "model/parsing.py",
    "model/textkey.py",
)

_ROOT = Path(__file__).resolve().parents[1]


@cache
def source_fingerprint(names: tuple[str, ...]) -> str:
    """SHA-256 of the package files ``names`` (paths relative to the package)."""
    h = hashlib.sha256()
    for name in names:
        h.update(name.encode() + b"\0" + (_ROOT / name).read_bytes())
    return h.hexdigest()


def parser_fingerprint() -> str:
    """SHA-256 of :data:`PARSER_SOURCES`."""
    return source_fingerprint(PARSER_SOURCES)


def text_of(value: Any) -> str | None:
    """The canonical text of one expression input, or None if it has none (a SymPy object, anything else).

    A string is keyed by its spelling under the grammar
    (:func:`~goursat_sym.symbolic.grammar_tree.canonical_text`, no SymPy), so spacing, ``^`` for
    ``**`` and the written form of a number do not give a surface a second module; an int, and a
    float whose exact binary value is its decimal ``repr`` (0.5, 2.0, ...), are keyed as that
    number written in a string, since they parse to the same expression.  Other floats (0.3 given
    as a float is its exact binary value, not 3/10) and text the grammar refuses keep their own tag.

    >>> text_of("2 + cos(u)") == text_of("2+cos(u)"), text_of(0) == text_of("0") == text_of(0.0)
    (True, True)
    >>> text_of(0.3) == text_of("0.3"), text_of(0.3), text_of(True)
    (False, 'f0.3', None)
    """
    if isinstance(value, LazyExpr):
        return value.text
    if isinstance(value, bool):
        return None
    if isinstance(value, str):
        canon = canonical_text(value)
        return "s" + repr(value) if canon is None else "e" + canon
    if isinstance(value, int):
        canon = canonical_text(repr(int(value)))
        return f"i{int(value)!r}" if canon is None else "e" + canon
    if isinstance(value, float):
        exact = math.isfinite(value) and Fraction(repr(value)) == Fraction(value)
        canon = canonical_text(repr(value)) if exact else None
        return f"f{float(value)!r}" if canon is None else "e" + canon
    return None


def texts_of(values: Sequence[Any]) -> list[str] | None:
    """The text of each of ``values`` (see :func:`text_of`), or None when one of them has no text."""
    texts = [text_of(x) for x in values]
    known = [t for t in texts if t is not None]
    return known if len(known) == len(texts) else None


def text_key(
    pieces: Sequence[tuple[Any, Any, Any]], V1: Any, V2: Any, param_names: Sequence[str], name: str | None
) -> str | None:
    """The text key of a surface's inputs, or None when one of them has no text (see :func:`text_of`).

    ``pieces`` holds (U1, U2, U3) per piece as given; ``param_names`` the
    normalised (sorted) names; ``name`` the built-in module name or None.
    """
    texts = [texts_of(p) for p in [*pieces, (V1, V2)]]
    rows = [row for row in texts if row is not None]
    if len(rows) < len(texts):
        return None
    parts = [
        f"text-key 1 generator {generator_fingerprint()} parser {parser_fingerprint()}",
        f"name={name or ''}",
        f"params={','.join(param_names)}",
    ]
    parts += [f"piece{k}:" + "|".join(row) for k, row in enumerate(rows[:-1])]
    parts.append("V:" + "|".join(rows[-1]))
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()
