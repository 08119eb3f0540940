"""Line layout of generated statements, in the style of ``ruff format`` (line length 120), without ruff.

A generated module must be stable under ``ruff format`` (tests check it), yet the runtime must not
need ruff.  :func:`layout_statement` parses one simple statement and prints it back the way ruff
would: spaces around binary operators, ``x**2`` for simple operands, one pair of parentheses only
where precedence needs it, long statements split at their lowest-precedence operators (the
Wadler-style groups ruff's printer uses: a group is printed on one line if it fits, else each of
its breaks starts a new line).  The statement is rebuilt from its syntax tree, so its meaning
cannot change: ``ast.dump`` of the input and the output are equal.  Only the nodes the emitters
write are supported (names, numbers, arithmetic, comparisons, ``not``, conditional expressions,
calls, attributes, subscripts, tuples); anything else raises ``NotImplementedError``.

>>> print(layout_statement("x = (a*b)/(1.0/(c))**2"))
x = a * b / (1.0 / c) ** 2
>>> layout_statement("q0 = out[0, c:c + m]")
'q0 = out[0, c : c + m]'
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from typing import cast

__all__ = ["WIDTH", "layout_statement", "layout_lines", "docstring"]

#: The line length of the project (``[tool.ruff] line-length``).
WIDTH = 120


# --- documents: text, soft breaks, groups --------------------------------------------------------


@dataclass(frozen=True)
class _Line:
    """A break: ``flat`` when its group fits on the line, else a newline at the current indent."""

    flat: str


@dataclass(frozen=True)
class _Group:
    parts: tuple


@dataclass(frozen=True)
class _Indent:
    parts: tuple


@dataclass(frozen=True)
class _IfBreak:
    """``text`` only when the enclosing group is broken (the trailing comma of a split list)."""

    text: str


_SOFT = _Line("")
_SPACE = _Line(" ")
_FLAT, _BREAK = 0, 1


def _fits(cmd: tuple, rest: list, width: int) -> bool:
    """Whether ``cmd`` printed flat, and what follows it up to the next break, fits in ``width``."""
    todo = [cmd]
    ri = len(rest)
    while width >= 0:
        if not todo:
            if ri == 0:
                return True
            ri -= 1
            todo.append(rest[ri])
        ind, mode, d = todo.pop()
        if isinstance(d, str):
            width -= len(d)
        elif isinstance(d, tuple):
            todo.extend((ind, mode, x) for x in reversed(d))
        elif isinstance(d, _Line):
            if mode == _BREAK:
                return True
            width -= len(d.flat)
        elif isinstance(d, _IfBreak):
            width -= len(d.text) if mode == _BREAK else 0
        else:  # _Group, _Indent: a group in the rest keeps the mode of the rest
            todo.append((ind, mode, d.parts))
    return False


def _render(doc: object, indent: int, width: int = WIDTH) -> str:
    out: list[str] = []
    pos = indent
    stack: list[tuple] = [(indent, _BREAK, doc)]
    while stack:
        ind, mode, d = stack.pop()
        if isinstance(d, str):
            out.append(d)
            pos += len(d)
        elif isinstance(d, tuple):
            stack.extend((ind, mode, x) for x in reversed(d))
        elif isinstance(d, _Indent):
            stack.append((ind + 4, mode, d.parts))
        elif isinstance(d, _Line):
            if mode == _FLAT:
                out.append(d.flat)
                pos += len(d.flat)
            else:
                out.append("\n" + " " * ind)
                pos = ind
        elif isinstance(d, _IfBreak):
            if mode == _BREAK:
                out.append(d.text)
                pos += len(d.text)
        else:
            flat = mode == _FLAT or _fits((ind, _FLAT, d.parts), stack, width - pos)
            stack.append((ind, _FLAT if flat else _BREAK, d.parts))
    return "".join(out)


def _flat(doc: object) -> str:
    return _render(doc, 0, 10**9)


# --- expressions ---------------------------------------------------------------------------------

# Binding strength, as in CPython's ast.unparse (higher binds tighter).
_TEST, _OR, _AND, _NOT, _CMP, _ARITH, _TERM, _FACTOR, _POWER, _ATOM = 1, 2, 3, 4, 5, 6, 7, 8, 9, 11

_BINOPS = {
    ast.Add: ("+", _ARITH),
    ast.Sub: ("-", _ARITH),
    ast.Mult: ("*", _TERM),
    ast.Div: ("/", _TERM),
    ast.FloorDiv: ("//", _TERM),
    ast.Mod: ("%", _TERM),
    ast.Pow: ("**", _POWER),
}
_CMPOPS = {ast.Lt: "<", ast.Gt: ">", ast.LtE: "<=", ast.GtE: ">=", ast.Eq: "==", ast.NotEq: "!="}
_UNARY = {ast.USub: "-", ast.UAdd: "+", ast.Not: "not "}


def _prec(e: ast.expr) -> int:
    if isinstance(e, ast.BinOp):
        return _BINOPS[type(e.op)][1]
    if isinstance(e, ast.UnaryOp):
        return _NOT if isinstance(e.op, ast.Not) else _FACTOR
    if isinstance(e, ast.Compare):
        return _CMP
    if isinstance(e, ast.BoolOp):
        return _AND if isinstance(e.op, ast.And) else _OR
    if isinstance(e, ast.IfExp):
        return _TEST
    if isinstance(e, ast.Constant) and isinstance(e.value, (int, float)) and e.value < 0:
        return _FACTOR
    return _ATOM


def _simple_power_operand(e: ast.expr) -> bool:
    """Operands that ``**`` hugs (``x**2``, ``2.0**a``, ``a.b**-c``)."""
    if isinstance(e, ast.UnaryOp) and not isinstance(e.op, ast.Not):
        return _simple_power_operand(e.operand)
    if isinstance(e, ast.Attribute):
        return _simple_power_operand(e.value)
    return isinstance(e, ast.Name) or (isinstance(e, ast.Constant) and isinstance(e.value, (int, float)))


def _paren(inner: object) -> _Group:
    return _Group(("(", _Indent((_SOFT, inner)), _SOFT, ")"))


def _operand(e: ast.expr, need: int, breakable: bool) -> object:
    """``e`` as an operand that must bind at least ``need`` (parenthesized if it binds less)."""
    if _prec(e) < need:
        return _paren(_expr(e, True))
    return _expr(e, breakable)


def _chain(e: ast.expr, level: int, out: list) -> None:
    """Flatten the left-associative operands of one precedence level: [x0, op1, x1, op2, x2 ...]."""
    if isinstance(e, ast.BinOp) and not isinstance(e.op, ast.Pow) and _BINOPS[type(e.op)][1] == level:
        _chain(e.left, level, out)
        out.append(_BINOPS[type(e.op)][0])
        out.append(e.right)
    else:
        out.append(e)


def _join(items: list, sep: str | None, breakable: bool) -> object:
    """Operands separated by ``sep`` operators: breaks before the operators when breakable."""
    parts: list[object] = [items[0]]
    for op, x in zip(items[1::2], items[2::2]):
        parts += [_SPACE if breakable else " ", f"{op} " if sep is None else sep, x]
    return _Group(tuple(parts)) if breakable else tuple(parts)


def _expr(e: ast.expr, breakable: bool) -> object:
    """The document of ``e``; ``breakable``: inside brackets, where operators may start a line."""
    if isinstance(e, ast.Name):
        return e.id
    if isinstance(e, ast.Constant):
        if isinstance(e.value, bool) or e.value is None:
            return repr(e.value)
        if isinstance(e.value, (int, float)):
            return repr(e.value)
        if isinstance(e.value, str):
            return '"' + repr(e.value)[1:-1].replace('"', '\\"') + '"' if "'" not in e.value else repr(e.value)
        raise NotImplementedError(f"layout: constant {e.value!r}")
    if isinstance(e, ast.Attribute):
        return (_operand(e.value, _ATOM, breakable), "." + e.attr)
    if isinstance(e, ast.BinOp) and isinstance(e.op, ast.Pow):
        left = _operand(e.left, _POWER + 1, breakable)
        right = _operand(e.right, _FACTOR, breakable)
        if _simple_power_operand(e.left) and _simple_power_operand(e.right):
            return (left, "**", right)
        return _join([left, "**", right], None, breakable)
    if isinstance(e, ast.BinOp):
        level = _BINOPS[type(e.op)][1]
        flat: list = []
        _chain(e, level, flat)
        items = [_operand(flat[0], level, breakable)]
        for op, x in zip(flat[1::2], flat[2::2]):
            items += [op, _operand(x, level + 1, breakable)]
        return _join(items, None, breakable)
    if isinstance(e, ast.UnaryOp):
        need = _NOT if isinstance(e.op, ast.Not) else _FACTOR
        return (_UNARY[type(e.op)], _operand(e.operand, need, breakable))
    if isinstance(e, ast.Compare):
        items = [_operand(e.left, _CMP + 1, breakable)]
        for op, x in zip(e.ops, e.comparators):
            items += [_CMPOPS[type(op)], _operand(x, _CMP + 1, breakable)]
        return _join(items, None, breakable)
    if isinstance(e, ast.BoolOp):
        p = _prec(e)
        word = "and" if isinstance(e.op, ast.And) else "or"
        items = [_operand(e.values[0], p + 1, breakable)]
        for x in e.values[1:]:
            items += [word, _operand(x, p + 1, breakable)]
        return _join(items, None, breakable)
    if isinstance(e, ast.IfExp):
        body = _operand(e.body, _TEST + 1, breakable)
        test = _operand(e.test, _TEST + 1, breakable)
        orelse = _operand(e.orelse, _TEST, breakable)
        sep = _SPACE if breakable else " "
        parts = (body, sep, "if ", test, sep, "else ", orelse)
        return _Group(parts) if breakable else parts
    if isinstance(e, ast.Call):
        args = [_expr(a, True) for a in e.args]
        for k in e.keywords:
            if k.arg is None:
                raise NotImplementedError("layout: ** arguments")
            args.append((f"{k.arg}=", _expr(k.value, True)))
        return (_operand(e.func, _ATOM, breakable), _items(args, "(", ")", False))
    if isinstance(e, ast.Tuple):
        return _items([_expr(a, True) for a in e.elts], "(", ")", len(e.elts) == 1)
    if isinstance(e, ast.Dict):
        if any(k is None for k in e.keys):
            raise NotImplementedError("layout: ** in a dict")
        pairs = [(_expr(cast(ast.expr, k), True), ": ", _expr(v, True)) for k, v in zip(e.keys, e.values)]
        return _items(pairs, "{", "}", False, trailing=True)
    if isinstance(e, ast.Subscript):
        s = e.slice
        elts = s.elts if isinstance(s, ast.Tuple) else [s]
        inner = [_slice(x) if isinstance(x, ast.Slice) else _expr(x, True) for x in elts]
        if len(inner) == 1:
            return (_operand(e.value, _ATOM, breakable), "[", inner[0], "]")
        return (_operand(e.value, _ATOM, breakable), "[", *_commas(inner), "]")
    raise NotImplementedError(f"layout: {type(e).__name__}")


def _commas(items: list) -> list:
    out: list[object] = []
    for k, x in enumerate(items):
        out += [x] if k == 0 else [", ", x]
    return out


def _items(items: list, open_: str, close: str, one_tuple: bool, trailing: bool = False) -> _Group:
    """A bracketed, comma-separated list: on one line, else one item a line with a trailing comma."""
    if not items:
        return _Group((open_, close))
    if one_tuple:
        return _Group((open_, _Indent((_SOFT, items[0], ",")), _SOFT, close))
    body: list[object] = [_SOFT]
    for k, x in enumerate(items):
        body += [x] if k == 0 else [",", _SPACE, x]
    if len(items) > 1 or trailing:
        body.append(_IfBreak(","))
    return _Group((open_, _Indent(tuple(body)), _SOFT, close))


def _slice(s: ast.Slice) -> object:
    if s.step is not None:
        raise NotImplementedError("layout: slice steps")
    bounds = [s.lower, s.upper]
    simple = all(b is None or isinstance(b, (ast.Name, ast.Constant)) for b in bounds)
    lo = "" if s.lower is None else _flat(_expr(s.lower, False))
    hi = "" if s.upper is None else _flat(_expr(s.upper, False))
    if simple:
        return f"{lo}:{hi}"
    return (lo + " " if lo else "") + ":" + (" " + hi if hi else "")


# --- statements ----------------------------------------------------------------------------------


class _Omit:
    """Whether a long statement may split inside its operands' brackets instead of adding parentheses.

    Mirrors ruff's rule: no two operators of the loosest binding outside brackets, and the expression
    ends (or starts) with an operand in non-empty brackets of its own.
    """

    # ruff's operator ranks, loosest binding highest
    _RANK = {_POWER: 2, _FACTOR: 3, _TERM: 4, _ARITH: 5, _CMP: 10, _AND: 12, _OR: 12, _TEST: 13}

    def __init__(self, e: ast.expr) -> None:
        self.rank, self.count, self.any_brackets = 0, 0, False
        self.first: ast.expr | None | bool = None  # False: starts with a token (``-``, ``not``)
        self.last: ast.expr | None = None
        self.visit(e, 0)

    def bump(self, rank: int, count: int = 1) -> None:
        if rank > self.rank:
            self.rank, self.count = rank, count
        elif rank == self.rank:
            self.count += count

    def visit(self, e: ast.expr, need: int) -> None:
        self.last = e
        if _prec(e) < need:  # printed in parentheses
            self.any_brackets = True
        else:
            self.sub(e)
        if self.first is None:
            self.first = e

    def sub(self, e: ast.expr) -> None:
        if isinstance(e, (ast.Tuple, ast.Dict)):
            self.any_brackets = True
        elif isinstance(e, ast.BinOp):
            p = _BINOPS[type(e.op)][1]
            self.bump(self._RANK[p])
            self.visit(e.left, p + 1 if p == _POWER else p)
            self.visit(e.right, _FACTOR if p == _POWER else p + 1)
        elif isinstance(e, ast.Compare):
            self.bump(self._RANK[_CMP], len(e.ops))
            for x in (e.left, *e.comparators):
                self.visit(x, _CMP + 1)
        elif isinstance(e, ast.BoolOp):
            self.bump(self._RANK[_AND], len(e.values) - 1)
            for x in e.values:
                self.visit(x, _prec(e) + 1)
        elif isinstance(e, ast.IfExp):
            self.bump(self._RANK[_TEST], 2)
            self.visit(e.body, _TEST + 1)
            self.visit(e.test, _TEST + 1)
            self.visit(e.orelse, _TEST)
        elif isinstance(e, ast.UnaryOp):
            if self.first is None:
                self.first = False
            self.visit(e.operand, _prec(e))
        elif isinstance(e, (ast.Call, ast.Subscript)):
            self.any_brackets = True
            self.visit(e.func if isinstance(e, ast.Call) else e.value, _ATOM)
            self.last = e
        elif isinstance(e, ast.Attribute):
            self.visit(e.value, _ATOM)
            self.last = e

    @staticmethod
    def _bracketed(e: ast.expr | None | bool, prec_ok: bool) -> bool:
        if not isinstance(e, ast.expr) or isinstance(e, ast.Subscript):
            return False
        if isinstance(e, ast.Call):
            return bool(e.args or e.keywords)
        return isinstance(e, (ast.Tuple, ast.Dict)) or not prec_ok

    def allowed(self, root: ast.expr) -> bool:
        if not self.any_brackets or self.count > 1:
            return False
        if self.rank == 0:
            return True
        return self._edge_bracketed(root, True) or self._edge_bracketed(root, False)

    def _edge_bracketed(self, root: ast.expr, last: bool) -> bool:
        e = self.last if last else self.first
        return self._bracketed(e, not (isinstance(e, ast.expr) and e is not root and _is_parenthesized(root, e)))


def _is_parenthesized(root: ast.expr, target: ast.expr) -> bool:
    """Whether ``target`` (a node of ``root``) is printed inside parentheses of its own."""
    found = [False]

    def walk(e: ast.expr, need: int) -> None:
        if e is target:
            found[0] = _prec(e) < need
            return
        for child, n in _children(e):
            walk(child, n)

    walk(root, 0)
    return found[0]


def _children(e: ast.expr) -> list[tuple[ast.expr, int]]:
    if isinstance(e, ast.BinOp):
        p = _BINOPS[type(e.op)][1]
        return [(e.left, p + 1 if p == _POWER else p), (e.right, _FACTOR if p == _POWER else p + 1)]
    if isinstance(e, ast.Compare):
        return [(x, _CMP + 1) for x in (e.left, *e.comparators)]
    if isinstance(e, ast.BoolOp):
        return [(x, _prec(e) + 1) for x in e.values]
    if isinstance(e, ast.IfExp):
        return [(e.body, _TEST + 1), (e.test, _TEST + 1), (e.orelse, _TEST)]
    if isinstance(e, ast.UnaryOp):
        return [(e.operand, _prec(e))]
    if isinstance(e, ast.Call):
        return [(e.func, _ATOM)]
    if isinstance(e, (ast.Subscript, ast.Attribute)):
        return [(e.value, _ATOM)]
    return []


_MARK = "\x00"


def _outside(doc: object) -> str:
    """The text of ``doc`` with the content of every splittable top-level bracket replaced by a mark."""
    if isinstance(doc, str):
        return doc
    if isinstance(doc, tuple):
        return "".join(_outside(x) for x in doc)
    if isinstance(doc, _Group) and any(isinstance(x, _Indent) for x in doc.parts):
        return doc.parts[0] + _MARK + doc.parts[-1]
    return _flat(doc)


def _value(prefix: str, e: ast.expr, indent: int) -> str:
    """``prefix`` (``x = ``, ``return ``) followed by the expression ``e``, laid out as ruff does."""
    one = prefix + _flat(_expr(e, False))
    if indent + len(one) <= WIDTH:
        return one
    doc = (prefix, _expr(e, False))
    if _Omit(e).allowed(e) and all(indent + len(x) <= WIDTH for x in _outside(doc).split(_MARK)):
        return _render(doc, indent)
    return _render((prefix, _paren(_expr(e, True))), indent)


def layout_statement(source: str, indent: int = 0) -> str:
    """One simple statement (assignment, augmented assignment, ``return``), laid out at column ``indent``.

    Lines after the first carry their indentation; the first does not (the caller writes it).
    """
    (stmt,) = ast.parse(source).body
    if isinstance(stmt, ast.Assign):
        targets = "".join(_flat(_target(t)) + " = " for t in stmt.targets)
        return _value(targets, stmt.value, indent)
    if isinstance(stmt, ast.AugAssign):
        op = _BINOPS[type(stmt.op)][0] if type(stmt.op) in _BINOPS else {ast.BitOr: "|", ast.BitAnd: "&"}[type(stmt.op)]
        return _value(f"{_flat(_target(stmt.target))} {op}= ", stmt.value, indent)
    if isinstance(stmt, ast.Return):
        return "return" if stmt.value is None else _value("return ", stmt.value, indent)
    if isinstance(stmt, ast.Expr):
        return _value("", stmt.value, indent)
    raise NotImplementedError(f"layout: {type(stmt).__name__}")


def _target(t: ast.expr) -> object:
    if isinstance(t, ast.Tuple):
        return tuple(_commas([_expr(x, False) for x in t.elts]))
    return _expr(t, False)


_KEEP = ("def ", "for ", "if ", "elif ", "else:", "while ", "@", "#", "pass", "continue", "break", "del ")


def layout_lines(source: str) -> str:
    """Every one-line simple statement of ``source`` laid out (:func:`layout_statement`), other lines kept.

    Compound-statement headers, comments, decorators and docstrings are kept as they are (the
    emitters write them in ruff's style).
    """
    out = []
    in_doc = False
    for line in source.split("\n"):
        body = line.lstrip(" ")
        if in_doc or body.startswith('"""'):
            out.append(line)
            quotes = body.count('"""')
            if (quotes % 2 == 1) if not in_doc else quotes:
                in_doc = not in_doc
            continue
        if body.startswith("#") and len(line) > WIDTH:
            out += _wrapped_comment(line)
            continue
        if not body or body.startswith(_KEEP) or body.endswith(":"):
            out.append(line)
            continue
        indent = len(line) - len(body)
        code, comment = _split_comment(body)
        laid = layout_statement(code, indent)
        if comment and "\n" not in laid and indent + len(laid) + 2 + len(comment) <= WIDTH:
            laid += "  " + comment
        elif comment:
            raise NotImplementedError(f"layout: a trailing comment on a long statement: {body!r}")
        out.append(" " * indent + laid)
    return "\n".join(out)


def _wrapped_comment(line: str) -> list[str]:
    """A comment line over :data:`WIDTH` as several (continuations indented by two more spaces)."""
    import textwrap

    body = line.lstrip(" ")
    pad = " " * (len(line) - len(body))
    text = body[1:].strip()
    width = WIDTH - len(pad) - 2
    lines = textwrap.wrap(text, width, break_on_hyphens=False, break_long_words=False, subsequent_indent="  ")
    return [f"{pad}# {x}" for x in lines]


def _split_comment(body: str) -> tuple[str, str]:
    """A statement line's code and its trailing comment ('' if none)."""
    import io
    import tokenize

    for tok in tokenize.generate_tokens(io.StringIO(body).readline):
        if tok.type == tokenize.COMMENT:
            return body[: tok.start[1]].rstrip(), tok.string
    return body, ""


def docstring(text: str, indent: int) -> str:
    """A docstring at column ``indent``: one line if it fits, else its first sentence, a blank line and
    the rest wrapped at :data:`WIDTH` (no line over it, as ``ruff format`` leaves them)."""
    import textwrap

    pad = " " * indent
    if indent + len(text) + 6 <= WIDTH:
        return f'{pad}"""{text}"""'
    head, _, rest = text.partition(". ")
    head += "." if rest else ""
    if indent + len(head) + 3 > WIDTH:
        head, rest = "", text
    lines = textwrap.wrap(rest, WIDTH - indent, break_on_hyphens=False, break_long_words=False)
    body = "\n".join(pad + x for x in lines)
    if not head:
        return f'{pad}"""\n{body}\n{pad}"""'
    return f'{pad}"""{head}\n\n{body}\n{pad}"""'
