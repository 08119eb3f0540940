"""Array twins of the grid drivers: the same statements printed for NumPy arrays, temporaries freed.

A grid driver's first calls in a process whose kernel cache does not hold it would wait for
Numba to compile it (0.3-2.5 s: the largest functions of a module).  Its *array twin*
``<driver>_np`` computes the same statements on whole arrays with NumPy (u nodes along axis 0,
v nodes along axis 1, broadcasting), in about 1 ns per operation and node: the runtime runs it
while the driver is cold (:mod:`goursat_sym.runtime.interpreted`).

The statements are the driver's own (the same CSE, printed by
:class:`~goursat_sym.codegen.printer.ArrayPrinter`).  Python keeps every local of a function
alive to its end, so :func:`with_dels` frees each temporary after its last use: the arrays alive
at once are the expressions' live set, not their 2000 terms.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

import sympy as sp

from .printer import UnsupportedForArrays, arraycode

__all__ = ["assignments", "with_dels", "UnsupportedForArrays"]

_NAME = re.compile(r"\b[A-Za-z_][A-Za-z0-9_]*\b")


def assignments(pairs: Sequence[tuple[sp.Symbol, sp.Expr]]) -> list[str]:
    """``name = <array source>`` for each (symbol, expression) pair (unindented)."""
    return [f"{s} = {arraycode(e)}" for s, e in pairs]


def with_dels(lines: Sequence[str], keep: Sequence[str] = ()) -> list[str]:
    """``lines`` with ``del`` statements after the last use of each name they assign.

    A line ``name = expression`` assigns ``name``; any other line (``o[0, rows] = r0``) only
    reads.  A name in ``keep`` (read after the lines) is not deleted; an assigned name never
    read is deleted right after its line.

    >>> with_dels(["a = x + 1", "b = a * a", "del_me = 2.0", "o[0] = b + x"], keep=["x"])
    ['a = x + 1', 'b = a * a', 'del a', 'del_me = 2.0', 'del del_me', 'o[0] = b + x', 'del b']
    """
    last: dict[str, int] = {}
    for i, line in enumerate(lines):
        target, sep, rhs = line.partition(" = ")
        assigns = bool(sep) and target.isidentifier()
        for n in _NAME.findall(rhs if assigns else line):
            if n in last:
                last[n] = i
        if assigns:
            last[target] = i
    held = set(keep)
    drop: dict[int, list[str]] = {}
    for name, i in last.items():
        if name not in held:
            drop.setdefault(i, []).append(name)
    out: list[str] = []
    for i, line in enumerate(lines):
        out.append(line)
        names = drop.get(i, [])
        while names:  # at most 80 characters of names per statement (the layout's 120 with indentation)
            k = 1
            while k < len(names) and len(", ".join(names[: k + 1])) <= 80:
                k += 1
            out.append(f"del {', '.join(names[:k])}")
            names = names[k:]
    return out
