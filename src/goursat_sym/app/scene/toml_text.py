"""Scene text -> TOML document: the nesting depth of the raw text is checked before :mod:`tomllib` reads it.

``tomllib`` recurses once per nested array or inline table, so a value nested a few
thousand deep (``U1 = [[[[...]]]]``) would raise a bare RecursionError.  The text is
scanned first (strings and comments skipped) and refused beyond :data:`MAX_TOML_DEPTH`
levels with a :class:`~goursat_sym.errors.SceneError`.

>>> read_toml('a = [[1], {b = 2}]', "<doc>", None)
{'a': [[1], {'b': 2}]}
"""

from __future__ import annotations

import tomllib

from . import build

__all__ = ["MAX_TOML_DEPTH", "toml_depth", "read_toml"]

#: Deepest nesting of arrays and inline tables a scene may have (a scene needs 3).
MAX_TOML_DEPTH = 32

_CLOSING = {'"""': '"""', "'''": "'''", '"': '"', "'": "'"}


def toml_depth(text: str) -> int:
    """Deepest nesting of [ and { outside strings and comments (table headers count as 1 or 2).

    >>> toml_depth('x = [[1, "[[["], [2]]  # [[[['), toml_depth("[[surface.pieces]]")
    (2, 2)
    """
    depth = deepest = i = 0
    n = len(text)
    while i < n:
        c = text[i]
        if c == "#":
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif c in "\"'":
            quote = text[i : i + 3] if text[i : i + 3] in _CLOSING else c
            i = _string_end(text, i + len(quote), quote)
            continue
        elif c in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif c in "]}":
            depth = max(depth - 1, 0)
        i += 1
    return deepest


def _string_end(text: str, i: int, quote: str) -> int:
    """Index just after the string that opened with ``quote`` (basic strings: backslash escapes)."""
    escapes = quote[0] == '"'
    n = len(text)
    while i < n:
        if escapes and text[i] == "\\":
            i += 2
            continue
        if text.startswith(quote, i):
            return i + len(quote)
        if len(quote) == 1 and text[i] == "\n":  # an unterminated one-line string: tomllib reports it
            return i
        i += 1
    return n


def read_toml(text: str, where: str, source: str | None) -> dict:
    """The TOML document of a scene; nesting beyond :data:`MAX_TOML_DEPTH` or a syntax error is a SceneError."""
    depth = toml_depth(text)
    if depth > MAX_TOML_DEPTH:
        raise build.scene_error(
            where,
            source,
            "(toml)",
            f"expected arrays and tables nested at most "
            f"{MAX_TOML_DEPTH} deep, got {depth} levels. Fix: remove the extra brackets "
            '(an expression is a string such as "2 + cos(u)").',
        )
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise build.scene_error(
            where,
            source,
            "(toml)",
            f"expected valid TOML, got a syntax error: {exc}. Fix: "
            "correct the file at that line (strings in double quotes, arrays in [ ]).",
        ) from None
    except (RecursionError, MemoryError) as exc:  # not reached below MAX_TOML_DEPTH; kept as a guard
        raise build.scene_error(
            where,
            source,
            "(toml)",
            f"expected a TOML document tomllib can read, got "
            f"{exc.__class__.__name__}. Fix: remove deeply nested arrays or tables.",
        ) from None
