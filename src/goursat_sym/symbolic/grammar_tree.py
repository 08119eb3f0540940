"""The allow-list of the expression grammar, checked on Python's syntax tree before anything is built (no SymPy).

:func:`check_tree` walks the tree of ``ast.parse(text, mode="eval")`` iteratively (any depth
is safe), counts its nodes and nesting (:data:`~.grammar_source.MAX_NODES`,
:data:`~.grammar_source.MAX_DEPTH`) and refuses every construct outside the grammar of
:mod:`.grammar` with an :class:`~goursat_sym.errors.ExpressionError` naming it and its column.
"""

from __future__ import annotations

import ast
import difflib
import re
import warnings
from collections.abc import Iterator
from typing import cast

from ..errors import ExpressionError
from .grammar_source import (
    MAX_DEPTH,
    MAX_LENGTH,
    MAX_LITERAL_DIGITS,
    MAX_LITERAL_EXPONENT,
    MAX_NODES,
    Source,
    check_text,
)
from .names import CONSTANT_NAMES, FUNCTION_NAMES, REFUSED_NAMES, is_param_name

__all__ = ["ARITY", "ADD", "MUL", "check_tree", "decimal_parts", "syntax_tree", "canonical_text"]

#: Fewest and most arguments (None: no limit) of each function of the grammar.
ARITY: dict[str, tuple[int, int | None]] = {
    **{n: (1, 1) for n in FUNCTION_NAMES},
    "atan2": (2, 2),
    "log": (1, 2),
    "Min": (1, None),
    "Max": (1, None),
}
ADD, MUL = (ast.Add, ast.Sub), (ast.Mult, ast.Div)
_BINARY = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**"}
_OTHER_OPS = {
    ast.BitXor: "^",
    ast.FloorDiv: "//",
    ast.Mod: "%",
    ast.MatMult: "@",
    ast.LShift: "<<",
    ast.RShift: ">>",
    ast.BitOr: "|",
    ast.BitAnd: "&",
    ast.Not: "not",
    ast.Invert: "~",
}
_NO_CONSTRUCT = "write plain names and calls of the listed functions only"
#: What a refused node is called in a message, and the fix.
_CONSTRUCTS: dict[type, tuple[str, str]] = {
    ast.Attribute: ("an attribute access", _NO_CONSTRUCT),
    ast.Subscript: ("a subscript", _NO_CONSTRUCT),
    ast.Lambda: ("a lambda", "write the expression itself, e.g. '2 + cos(u)'"),
    ast.ListComp: ("a comprehension", "write the terms out"),
    ast.SetComp: ("a comprehension", "write the terms out"),
    ast.DictComp: ("a comprehension", "write the terms out"),
    ast.GeneratorExp: ("a comprehension", "write the terms out"),
    ast.Compare: ("a comparison", "an expression is a value, not a condition: remove the comparison"),
    ast.BoolOp: ("a boolean operator (and, or)", "an expression is a value, not a condition"),
    ast.IfExp: (
        "a conditional expression (if ... else)",
        "use pieces=[...] (or [[surface.pieces]]) for a piecewise profile",
    ),
    ast.List: ("a list", "give one scalar expression"),
    ast.Tuple: ("a tuple", "give one scalar expression"),
    ast.Set: ("a set", "give one scalar expression"),
    ast.Dict: ("a dict", "give one scalar expression"),
    ast.JoinedStr: ("an f-string", "write the expression without quotes"),
    ast.Starred: ("a starred argument", "pass each argument by position"),
    ast.NamedExpr: ("an assignment expression (:=)", "write the expression itself"),
    ast.Await: ("an await", _NO_CONSTRUCT),
    ast.Yield: ("a yield", _NO_CONSTRUCT),
    ast.YieldFrom: ("a yield", _NO_CONSTRUCT),
    ast.Slice: ("a slice", _NO_CONSTRUCT),
}
_FLOAT_RE = re.compile(r"^(?P<int>[0-9_]*)(?:\.(?P<frac>[0-9_]*))?(?:[eE](?P<exp>[+-]?[0-9_]+))?$")


def decimal_parts(text: str) -> tuple[int, int, int, int] | None:
    """(mantissa, exponent, digits written, exponent written) of a decimal literal: its value is
    mantissa * 10**exponent.

    >>> decimal_parts("2.50e-3"), decimal_parts("5."), decimal_parts("1_000")
    ((250, -5, 3, -3), (5, 0, 1, 0), (1000, 0, 4, 0))
    """
    m = _FLOAT_RE.match(text)
    if m is None:
        return None
    whole, frac = m["int"].replace("_", ""), (m["frac"] or "").replace("_", "")
    written = int((m["exp"] or "0").replace("_", ""))
    return int((whole + frac) or "0"), written - len(frac), len(whole + frac), written


def _children(node: ast.AST) -> Iterator[ast.AST]:
    if isinstance(node, ast.BinOp):
        yield node.left
        yield node.right
    elif isinstance(node, ast.UnaryOp):
        yield node.operand
    elif isinstance(node, ast.Call):
        yield from node.args


def _level(parent: ast.AST, child: ast.AST) -> int:
    """0 if ``child`` continues the + - (or * /) chain of ``parent``, else 1."""
    for ops in (ADD, MUL):
        if (
            isinstance(parent, ast.BinOp)
            and isinstance(child, ast.BinOp)
            and isinstance(parent.op, ops)
            and isinstance(child.op, ops)
        ):
            return 0
    return 1


def syntax_tree(text: str, what: str) -> tuple[Source, ast.Expression]:
    """The checked syntax tree of ``text``: raw text checks, Python's parser, then :func:`check_tree`.

    Raises :class:`~goursat_sym.errors.ExpressionError` for anything outside the grammar; nothing is evaluated.
    """
    src = Source(text, what)
    check_text(src)
    try:
        with warnings.catch_warnings():  # e.g. "'int' object is not callable" for 2(u): refused below
            warnings.simplefilter("ignore")
            tree = ast.parse(src.python, mode="eval")
    except SyntaxError as exc:
        line = f"line {exc.lineno}, " if len(src.lines) > 1 and exc.lineno else ""
        col = f" at {line}column {src.column(exc.lineno or 1, exc.offset - 1)}" if exc.offset else ""
        raise ExpressionError(
            f"{what}: expected an expression the grammar can parse, got a syntax error{col} of {src.shown()} "
            f"({exc.msg}). Fix: check the brackets and operators; use * between factors and ** for powers."
        ) from None
    except (RecursionError, MemoryError, ValueError) as exc:
        raise src.error(
            f"text Python cannot parse ({exc.__class__.__name__})",
            f"nest at most {MAX_DEPTH} levels and write at most {MAX_LENGTH} characters",
        ) from None
    check_tree(tree.body, src)
    return src, tree


def canonical_text(text: str) -> str | None:
    """A canonical spelling of ``text`` under the grammar, without SymPy; None if the grammar refuses it.

    Two texts with one syntax tree and literals of equal exact value (``2+cos(u)``,
    ``2 + cos( u )``, ``2.0 + cos(u)``, ``2 + cos(u)`` with ``^`` for ``**``) get one spelling; the
    tree is written in prefix form, each number as ``mantissa e exponent`` of its exact decimal
    value (never the float Python rounded it to).  Iterative: any accepted depth is safe.

    >>> (canonical_text("2+cos(u)") == canonical_text(" 2.0 + cos( u ) "),
    ...  canonical_text("0.1") == canonical_text("0.10"))
    (True, True)
    >>> canonical_text("0.1") == canonical_text("0.1000000000000000055511151231257827"), canonical_text("u +")
    (False, None)
    """
    try:
        src, tree = syntax_tree(text, "text")
    except ExpressionError:
        return None
    out: list[str] = []
    stack: list[ast.AST | str] = [tree.body]
    while stack:
        node = stack.pop()
        if isinstance(node, str):
            out.append(node)
        elif isinstance(node, ast.BinOp):
            out.append(f"({type(node.op).__name__}")
            stack += [")", node.right, node.left]
        elif isinstance(node, ast.UnaryOp):
            out.append(f"({type(node.op).__name__}")
            stack += [")", node.operand]
        elif isinstance(node, ast.Call):
            out.append(f"({cast(ast.Name, node.func).id}")  # check_tree admits calls of a name only
            stack += [")", *reversed(node.args)]
        elif isinstance(node, ast.Name):
            out.append(node.id)
        else:  # a number (check_tree let only those through)
            value = cast(ast.Constant, node).value
            parts = (value, 0) if isinstance(value, int) else decimal_parts(src.segment(node))
            assert parts is not None  # check_tree refused the numbers decimal_parts cannot split
            m, e = parts[:2]
            while m and m % 10 == 0:
                m, e = m // 10, e + 1
            out.append(f"{m}e{e if m else 0}")
    return " ".join(out)


def check_tree(root: ast.AST, src: Source) -> None:
    """Every node allowed, their count and depth within the limits (iterative: any depth is safe)."""
    stack, count = [(root, 1)], 0
    while stack:
        node, depth = stack.pop()
        count += 1
        if count > MAX_NODES:
            raise src.error(f"more than {MAX_NODES} syntax nodes", "shorten the expression, e.g. with parameters")
        if depth > MAX_DEPTH:
            raise src.error(f"more than {MAX_DEPTH} levels of nesting", "simplify the nesting", node)
        _check_node(node, src)
        stack.extend(reversed([(c, depth + _level(node, c)) for c in _children(node)]))  # leftmost first


def _check_node(node: ast.AST, src: Source) -> None:
    if isinstance(node, ast.BinOp):
        if type(node.op) not in _BINARY:
            sym = _OTHER_OPS.get(type(node.op), type(node.op).__name__)
            raise src.error(f"the operator {sym}", "use + - * / ** only (no integer division or remainder)", node)
    elif isinstance(node, ast.UnaryOp):
        if not isinstance(node.op, (ast.UAdd, ast.USub)):
            raise src.error(f"the operator {_OTHER_OPS.get(type(node.op), '?')}", "use the signs + and - only", node)
    elif isinstance(node, ast.Call):
        _check_call(node, src)
    elif isinstance(node, ast.Name):
        _check_name(node, src)
    elif isinstance(node, ast.Constant):
        _check_constant(node, src)
    else:
        got, fix = _CONSTRUCTS.get(type(node), (f"a {type(node).__name__} construct", _NO_CONSTRUCT))
        raise src.error(got, fix, node)


def _check_call(node: ast.Call, src: Source) -> None:
    if not isinstance(node.func, ast.Name):
        if isinstance(node.func, ast.Attribute):
            raise src.error(
                "a call of an attribute", f"call one of the functions by name: {', '.join(FUNCTION_NAMES)}", node
            )
        raise src.error("a call of an expression", "write * between factors, e.g. 2*(u + 1)", node)
    name = node.func.id
    if name not in ARITY:
        close = difflib.get_close_matches(name, list(FUNCTION_NAMES), n=1)
        hint = f"did you mean {close[0]}? " if close else ""
        raise src.error(f"the unknown function {name!r}", f"{hint}the functions are {', '.join(FUNCTION_NAMES)}", node)
    if node.keywords:
        k = node.keywords[0]
        raise src.error(
            f"the keyword argument {k.arg or '**'}= in {name}(...)",
            f"pass the arguments of {name} by position, e.g. log(u, 2)",
            k,
        )
    lo, hi = ARITY[name]
    n = len(node.args)
    if n < lo or (hi is not None and n > hi):
        want = f"{lo}" if lo == hi else (f"{lo} or {hi}" if hi is not None else f"at least {lo}")
        raise src.error(f"{name} with {n} argument{'s' * (n != 1)}", f"{name} takes {want}", node)


def _check_name(node: ast.Name, src: Source) -> None:
    name = node.id
    if name in REFUSED_NAMES:
        kind = "the imaginary unit" if name == "I" else "a non-finite constant"
        raise src.error(f"{name!r} ({kind}) where a finite real expression is needed", f"remove {name}", node)
    if name in ARITY:
        raise src.error(f"the function {name} without arguments", f"call it, e.g. {name}(u)", node)
    if name not in CONSTANT_NAMES and name not in ("u", "v", "h", "eps") and not is_param_name(name):
        raise src.error(
            f"the name {name!r}, which cannot name a parameter",
            "use u, v, pi, E and parameter names (letters, digits and _, not starting with _)",
            node,
        )


def _check_constant(node: ast.Constant, src: Source) -> None:
    x = node.value
    if isinstance(x, bool) or x is None or x is Ellipsis:
        raise src.error(f"the constant {x!r}", "write a number", node)
    if isinstance(x, complex):
        raise src.error(
            f"the imaginary number {src.segment(node)} where a real expression is needed",
            "remove the imaginary part",
            node,
        )
    if isinstance(x, (str, bytes)):
        raise src.error("a string", "write the expression without quotes inside it", node)
    if isinstance(x, int):
        digits = int(abs(x).bit_length() * 0.30103) + 1  # str() of a long hex literal would raise
        if digits > MAX_LITERAL_DIGITS:
            raise src.error(
                f"a number of about {digits} digits (at most {MAX_LITERAL_DIGITS})",
                "write it with an exponent, e.g. 1e30",
                node,
            )
        return
    parts = decimal_parts(src.segment(node)) if isinstance(x, float) else None
    if parts is None:
        raise src.error(f"the number {src.segment(node)}", "write a decimal such as 0.3 or 1e-3", node)
    if parts[2] > MAX_LITERAL_DIGITS or abs(parts[3]) > MAX_LITERAL_EXPONENT:
        raise src.error(
            f"the number {src.segment(node)[:30]} (at most {MAX_LITERAL_DIGITS} digits and an exponent "
            f"of at most {MAX_LITERAL_EXPONENT})",
            "write fewer digits or a smaller exponent",
            node,
        )
