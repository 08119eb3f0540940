"""The limits of the expression grammar and the text of one expression (no SymPy): places, messages, size.

:mod:`.grammar` documents the grammar; this module holds its limits (re-exported there), the
:class:`Source` of one expression (its text as Python reads it, ``^`` spelt ``**``; 1-based
columns of the text; the message of a refusal) and the checks of the raw text made before
Python's parser sees it (:func:`check_text`: length, brackets, runs of signs).
"""

from __future__ import annotations

import ast
import re

from ..errors import ExpressionError

__all__ = [
    "MAX_LENGTH",
    "MAX_NODES",
    "MAX_DEPTH",
    "MAX_EXPONENT",
    "MAX_LITERAL_DIGITS",
    "MAX_LITERAL_EXPONENT",
    "MAX_NUMBER_DIGITS",
    "MAX_CONSTANT_CALLS",
    "Source",
    "check_text",
]

#: Longest expression text, in characters.
MAX_LENGTH = 5000
#: Most syntax nodes (numbers, names, operators, calls) in one expression.
MAX_NODES = 2000
#: Deepest nesting: parentheses, calls, unary signs and powers (a chain of + and - counts once, of * and / too).
MAX_DEPTH = 100
#: Largest |numeric exponent| of a power (of its constant term, for an exponent such as u + 3).
MAX_EXPONENT = 100
#: Most digits written in one number (before its exponent).
MAX_LITERAL_DIGITS = 50
#: Largest |decimal exponent| written in one number (1e-100 is allowed, 1e101 is not).
MAX_LITERAL_EXPONENT = 100
#: Most digits of a numerator or denominator in the result, and of a power of two numbers before it is computed.
MAX_NUMBER_DIGITS = 300

#: Most distinct function values and fractional powers of numbers only (SymPy looks for closed forms: up to
#: 0.15 s each).
MAX_CONSTANT_CALLS = 12

_LINES = re.compile(r"\r\n|\r|\n")  # the line ends of Python's tokenizer
_EXPECTED = "an expression of numbers, names, + - * / ** and the functions of goursat_sym.symbolic.grammar"


class Source:
    """The text of one expression, as Python reads it (``^`` spelt ``**``), and how to name a place in it."""

    def __init__(self, text: str, what: str) -> None:
        self.text, self.what = text, what
        #: leading spaces and tabs are not part of the expression (Python's parser would read an indent)
        self.lead = len(text) - len(text.lstrip(" \t"))
        body = text[self.lead :]
        #: ``^`` is a power with the precedence of ``**`` (as in SymPy), so it is rewritten before parsing; a string,
        #: the only other place it could stand, is refused anyway.
        self.python = body.replace("^", "**")
        self.lines = [line.encode("utf-8") for line in _LINES.split(self.python)]
        #: per line, the character columns (0-based, in the rewritten line) where a ``^`` became ``**``.
        self.xors = [[m.start() + k for k, m in enumerate(re.finditer(r"\^", line))] for line in _LINES.split(body)]

    def column(self, lineno: int, col: int) -> int:
        """The 1-based column in the text of the 0-based character column ``col`` of the rewritten line."""
        lead = self.lead if lineno == 1 else 0
        return lead + (
            col + 1 - sum(1 for x in self.xors[lineno - 1] if x < col) if 0 < lineno <= len(self.xors) else col + 1
        )

    def where(self, node: ast.AST) -> str:
        """``column C`` (1-based, in characters), with the line when the text has several."""
        lineno, offset = node.lineno, node.col_offset  # type: ignore[attr-defined]  # an expression or a keyword
        line = self.lines[lineno - 1] if 0 < lineno <= len(self.lines) else b""
        col = self.column(lineno, len(line[:offset].decode("utf-8", errors="ignore")))
        return f"line {lineno}, column {col}" if len(self.lines) > 1 else f"column {col}"

    def segment(self, node: ast.AST) -> str:
        """The source text of a one-line node (a number)."""
        expr: ast.expr = node  # type: ignore[assignment]  # a number: an ast.Constant
        return self.lines[expr.lineno - 1][expr.col_offset : expr.end_col_offset].decode("utf-8")

    def shown(self) -> str:
        return repr(self.text if len(self.text) <= 60 else self.text[:57] + "...")

    def error(self, got: str, fix: str, node: ast.AST | None = None) -> ExpressionError:
        at = f" at {self.where(node)}" if node is not None else ""
        return ExpressionError(f"{self.what}: expected {_EXPECTED}, got {got}{at} of {self.shown()}. Fix: {fix}.")


def check_text(src: Source) -> None:
    """Length and lexical nesting (brackets, runs of signs), before Python's parser sees the text."""
    text = src.text
    if len(text) > MAX_LENGTH:
        raise src.error(
            f"{len(text)} characters (at most {MAX_LENGTH})", "shorten the expression, e.g. with parameters or pieces"
        )
    depth = deepest = run = longest = 0
    for c in text:
        if c in "([{":
            depth += 1
            deepest = max(deepest, depth)
        elif c in ")]}":
            depth -= 1
        if c in "+-~":
            run += 1
            longest = max(longest, run)
        elif not c.isspace():
            run = 0
    if max(deepest, longest) > MAX_DEPTH:
        what = f"{deepest} nested brackets" if deepest > MAX_DEPTH else f"a run of {longest} signs"
        raise src.error(f"{what} (at most {MAX_DEPTH} levels of nesting)", "simplify the nesting")
