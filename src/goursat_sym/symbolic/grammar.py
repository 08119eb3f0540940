"""The grammar of expression strings: Python syntax read by :mod:`ast`, built into SymPy from an allow-list.

Every expression string (``U1="2 + cos(u)"`` in the API, a scene file, the CLI) goes
through :func:`parse`.  Nothing is evaluated as Python: the text is parsed with
``ast.parse(text, mode="eval")``, every node is checked against the grammar below, and
only then is the SymPy expression built, node by node.  A string outside the grammar
raises :class:`~goursat_sym.errors.ExpressionError` naming the construct and its column
(1-based) before anything is computed.

The grammar
-----------
* **numbers**: integers (``2``, ``10_000``, ``0x1f``) and decimals (``0.3``, ``.5``, ``5.``,
  ``1e-3``, ``2.5E+2``).  A decimal becomes the exact rational of its text (``0.3`` is
  3/10, ``1e-3`` is 1/1000), so a proof on it is exact and the kernels compute the same
  doubles as the decimal would;
* **names**: ``u``, ``v``, the parameters, and any other identifier that can name a
  parameter (:func:`~.names.is_param_name`; it becomes a real symbol, checked against the
  parameters later), the constants ``pi`` and ``E`` (Euler's number);
* **operators**: ``+ - * / **``, ``^`` (a power, as in SymPy), unary ``+`` and ``-``,
  parentheses;
* **functions** (positional arguments only): ``sin cos tan cot sec csc``, ``asin acos atan
  acot asec acsc``, ``atan2(y, x)``, ``sinh cosh tanh coth sech csch``, ``asinh acosh atanh
  acoth asech acsch``, ``exp``, ``log(x)`` or ``log(x, base)`` (``ln`` = ``log``), ``sqrt``,
  ``cbrt``, ``Abs`` (or ``abs``), ``sign``, ``Min(a, b, ...)``, ``Max(a, b, ...)``.  Kernels
  need U'' and V'': ``Abs``, ``sign``, ``Min`` and ``Max`` are usable only where their
  argument keeps one sign (their derivatives are distributions at a kink).

Everything else is refused: attributes, subscripts, lambdas, comprehensions, keyword
arguments, comparisons, boolean operators, conditional expressions, strings, ``//``, ``%``,
unknown function names, ``I``, ``oo``, ``nan``, ``inf`` and imaginary literals (``1j``).

Limits (module constants, in :mod:`.grammar_source`)
----------------------------------------------------
* :data:`MAX_LENGTH` = 5000 characters of text;
* :data:`MAX_NODES` = 2000 syntax nodes (numbers, names, operators, calls);
* :data:`MAX_DEPTH` = 100 levels of nesting: brackets, calls, unary signs, powers (a
  chain ``a + b - c + ...`` or ``a * b / c * ...`` is one level);
* :data:`MAX_LITERAL_DIGITS` = 50 digits written in one number, and
  :data:`MAX_LITERAL_EXPONENT` = 100 for its decimal exponent (``1e-100`` is allowed);
* :data:`MAX_EXPONENT` = 100 for the absolute value of a numeric exponent (of the
  constant term of a symbolic one, as in ``2**(u + 3)``);
* :data:`MAX_NUMBER_DIGITS` = 300 digits of any numerator or denominator of the result,
  and of a power of two numbers, bounded before SymPy computes it (``9**9**9`` is
  refused, not computed);
* :data:`MAX_CONSTANT_CALLS` = 12 distinct function values and fractional powers of
  numbers only (``cos(pi/7)``, ``2**0.5``: SymPy looks for their closed forms, up to
  0.15 s each).

The raw text is checked first (length, brackets, runs of signs), the syntax tree next
(:mod:`.grammar_tree`: the allow-list, node count, depth), the numbers while the
expression is built and the result last.  So no string can hang the process or exhaust
its memory: a refusal comes in well under a second, a typical parse takes 0.05-0.2 ms.

>>> u = sp.Symbol("u", real=True)
>>> parse("2 + 0.3*cos(u)", "U1", {"u": u})
3*cos(u)/10 + 2
>>> parse("2 + u.real", "U1", {"u": u})  # doctest: +NORMALIZE_WHITESPACE
Traceback (most recent call last):
...
goursat_sym.errors.ExpressionError: U1: expected an expression of numbers, names, + - * / ** and the functions
of goursat_sym.symbolic.grammar, got an attribute access at column 5 of '2 + u.real'. Fix: write plain names and
calls of the listed functions only.
"""

from __future__ import annotations

import ast
from collections.abc import Callable, Mapping
from typing import cast

import sympy as sp

from ..errors import ExpressionError
from .grammar_source import (
    MAX_CONSTANT_CALLS,
    MAX_DEPTH,
    MAX_EXPONENT,
    MAX_LENGTH,
    MAX_LITERAL_DIGITS,
    MAX_LITERAL_EXPONENT,
    MAX_NODES,
    MAX_NUMBER_DIGITS,
    Source,
)
from .grammar_tree import ADD, ARITY, MUL, decimal_parts, syntax_tree
from .names import CONSTANT_NAMES

__all__ = [
    "parse",
    "decimal",
    "FUNCTIONS",
    "MAX_LENGTH",
    "MAX_NODES",
    "MAX_DEPTH",
    "MAX_EXPONENT",
    "MAX_LITERAL_DIGITS",
    "MAX_LITERAL_EXPONENT",
    "MAX_NUMBER_DIGITS",
    "MAX_CONSTANT_CALLS",
]

#: name -> (SymPy function, fewest arguments, most arguments or None for no limit).
FUNCTIONS: dict[str, tuple[Callable[..., sp.Expr], int, int | None]] = {
    n: ({"abs": sp.Abs, "ln": sp.log}.get(n) or getattr(sp, n), *ARITY[n]) for n in ARITY
}
_CONSTANTS: dict[str, sp.Expr] = {"pi": sp.pi, "E": sp.E}
assert tuple(_CONSTANTS) == CONSTANT_NAMES


def parse(text: str, what: str, symbols: Mapping[str, sp.Symbol]) -> sp.Expr:
    """The SymPy expression of ``text`` under the grammar of this module (no ``eval``).

    Parameters
    ----------
    text : str
        The expression, e.g. ``"2 + cos(u)"``.
    what : str
        Name used in error messages, e.g. ``"U1"``.
    symbols : mapping of str to sympy.Symbol
        The symbols of known names (u, v, declared parameters).  Another name that can
        name a parameter, or ``h``/``eps``, becomes ``Symbol(name, real=True)``; the caller
        checks it against the parameters.

    Returns
    -------
    sympy.Expr

    Raises
    ------
    ExpressionError
        Outside the grammar or its limits; nothing was evaluated.
    """
    src, tree = syntax_tree(text, what)
    try:
        expr = _Builder(src, symbols).build(tree.body)
    except ExpressionError:
        raise
    except (ArithmeticError, ValueError, TypeError, NotImplementedError, RecursionError, MemoryError) as exc:
        raise src.error(
            f"an expression SymPy cannot build ({exc.__class__.__name__}: {str(exc)[:80]})", "simplify the expression"
        ) from None
    _check_result(expr, src)
    return expr


def decimal(text: str) -> sp.Rational:
    """The exact rational of a decimal literal's text (checked by :func:`.grammar_tree.check_tree`).

    >>> decimal("0.3"), decimal("1e-3"), decimal("2.5E+2"), decimal(".5"), decimal("5.")
    (3/10, 1/1000, 250, 1/2, 5)
    """
    parts = decimal_parts(text)
    assert parts is not None, text
    mant, e = parts[:2]
    return sp.Rational(mant * 10**e) if e >= 0 else sp.Rational(mant, 10**-e)


def _digits(x: sp.Expr) -> int:
    """Most decimal digits of a numerator or denominator among the rationals of ``x`` (at least 1; from bit lengths)."""
    bits = max([1] + [abs(n).bit_length() for r in x.atoms(sp.Rational) for n in (r.p, r.q)])
    return int(bits * 0.30103) + 1


def _exponent_constant(e: sp.Expr) -> sp.Expr:
    """The rational part of an exponent that SymPy may compute with: ``e`` itself, or the constant of
    ``e = c + ...``.
    """
    if e.is_Rational:
        return e
    if e.is_Add:
        return e.as_coeff_Add()[0]
    return sp.Integer(0)


class _Builder:
    """SymPy from a checked tree, with the operators SymPy's own ``sympify`` would apply."""

    def __init__(self, src: Source, symbols: Mapping[str, sp.Symbol]) -> None:
        self.src, self.symbols = src, symbols
        self.constants: set[tuple[object, ...]] = set()

    def constant(self, key: tuple[object, ...], node: ast.AST) -> None:
        """Count a function value or fractional power of numbers (SymPy evaluates it in closed form); repeats are
        free.
        """
        self.constants.add(key)
        if len(self.constants) > MAX_CONSTANT_CALLS:
            raise self.src.error(
                f"more than {MAX_CONSTANT_CALLS} distinct functions or roots of numbers only (such as "
                "cos(pi/7) or 2**0.5)",
                "use a parameter for such constants",
                node,
            )

    @staticmethod
    def chain(node: ast.BinOp, ops: tuple[type, ...]) -> list[ast.BinOp]:
        """The links of a left-leaning chain ``a + b - c ...`` (found iteratively: any length is safe), first first."""
        links = []
        link: ast.expr = node
        while isinstance(link, ast.BinOp) and isinstance(link.op, ops):
            links.append(link)
            link = link.left
        return links[::-1]

    def build(self, node: ast.AST) -> sp.Expr:
        if isinstance(node, ast.BinOp):
            if isinstance(node.op, ADD):
                links = self.chain(node, ADD)
                terms = [self.build(links[0].left)]
                for link in links:  # left to right, as written
                    t = self.build(link.right)
                    terms.append(t if isinstance(link.op, ast.Add) else -t)
                return sp.Add(*terms)
            if isinstance(node.op, MUL):
                links = self.chain(node, MUL)
                acc = self.build(links[0].left)
                for link in links:  # left to right, as Python evaluates a * b / c
                    rhs = self.build(link.right)
                    acc = acc * rhs if isinstance(link.op, ast.Mult) else acc / rhs
                return acc
            return self.power(self.build(node.left), self.build(node.right), node)
        if isinstance(node, ast.UnaryOp):
            x = self.build(node.operand)
            return -x if isinstance(node.op, ast.USub) else x
        if isinstance(node, ast.Call):
            fn = FUNCTIONS[cast(ast.Name, node.func).id][0]  # check_tree admits calls of a name only
            args = [self.build(a) for a in node.args]
            if all(a.is_number for a in args):
                self.constant((fn, *args), node)
            return fn(*args)
        if isinstance(node, ast.Name):
            if node.id in self.symbols:
                return self.symbols[node.id]
            return _CONSTANTS[node.id] if node.id in _CONSTANTS else sp.Symbol(node.id, real=True)
        assert isinstance(node, ast.Constant)
        return sp.Integer(node.value) if isinstance(node.value, int) else decimal(self.src.segment(node))

    def power(self, base: sp.Expr, e: sp.Expr, node: ast.AST) -> sp.Expr:
        """``base ** e``, its size bounded before SymPy computes it."""
        c = _exponent_constant(e)
        if abs(c) > MAX_EXPONENT:
            raise self.src.error(
                f"the exponent {_short(c)} (at most {MAX_EXPONENT} in absolute value)", "use a smaller exponent", node
            )
        if base.is_number and e.is_number:
            if e.is_Rational and abs(e) * _digits(base) > MAX_NUMBER_DIGITS:
                raise self.src.error(
                    f"a power of numbers of about {int(abs(e) * _digits(base))} digits (at most {MAX_NUMBER_DIGITS})",
                    "use smaller numbers",
                    node,
                )
            if not e.is_Integer:
                self.constant((sp.Pow, base, e), node)
        return base**e


def _short(x: sp.Expr) -> str:
    s = str(x)
    return s if len(s) <= 30 else s[:27] + "..."


def _check_result(expr: sp.Expr, src: Source) -> None:
    """The built expression: numbers of at most MAX_NUMBER_DIGITS digits, exponents within MAX_EXPONENT.

    Products may merge powers (u**60 * u**60 is u**120): checked on the result, not only per node.
    """
    if _digits(expr) > MAX_NUMBER_DIGITS:
        raise src.error(f"a number of more than {MAX_NUMBER_DIGITS} digits", "use smaller numbers")
    for p in expr.atoms(sp.Pow):
        c = _exponent_constant(p.exp)
        if abs(c) > MAX_EXPONENT:
            raise src.error(
                f"the power {_short(p)} (exponent at most {MAX_EXPONENT} in absolute value)", "use smaller exponents"
            )
