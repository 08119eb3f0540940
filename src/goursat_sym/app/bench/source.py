"""Reading the generated kernel source: a function's text, its op count, its sin/cos calls and their waste.

>>> trig_counts("    x = math.sin(u) + math.cos(v) / math.sqrt(w)\\n")
{'sin': 1, 'cos': 1, 'sqrt': 1, 'div': 1}
"""

from __future__ import annotations

import re
from pathlib import Path
from types import ModuleType

__all__ = ["kernel_source", "kernel_ops", "trig_counts", "waste"]


def kernel_source(mod: ModuleType, name: str) -> str:
    """Source text of the generated function ``name`` (up to the next decorator)."""
    src = Path(mod.__file__).read_text(encoding="utf-8")
    m = re.search(rf"^def {name}\(.*?(?=^@numba|\Z)", src, re.M | re.S)
    if m is None:
        raise RuntimeError(f"expected def {name} in {mod.__file__}, got none")
    return m.group(0)


def kernel_ops(mod: ModuleType, family: str, piece: int) -> int:
    """The ``# ops: N`` comment of ``_<family>_<piece>`` (checked against the module's OPS table)."""
    m = re.search(r"# ops: (\d+)", kernel_source(mod, f"_{family}_{piece}"))
    if m is None:
        raise RuntimeError(f"expected a '# ops: N' comment in _{family}_{piece} of {mod.__file__}, got none")
    ops = int(m.group(1))
    if ops != mod.OPS[family][piece]:
        raise RuntimeError(f"_{family}_{piece}: expected '# ops: {mod.OPS[family][piece]}' as in OPS, got {ops}")
    return ops


def trig_counts(src: str) -> dict[str, int]:
    """Calls of sin, cos, sqrt and divisions in a generated function's source."""
    return {f: len(re.findall(rf"math\.{f}\(", src)) for f in ("sin", "cos", "sqrt")} | {"div": src.count("/")}


def waste(src: str) -> tuple[int, list[tuple[str, str]], int]:
    """sin/cos of parameters only, jet statements duplicating an earlier one, and the distinct sin/cos calls.

    Distinct: calls whose (function, argument) differ once duplicated jet
    statements are identified (LLVM's CSE merges such calls, as the per-piece
    timings show); calls with a parenthesised argument count as distinct.
    """
    param_trig = len(re.findall(r"math\.(?:sin|cos)\(p_\w+\)", src))
    seen: dict[str, str] = {}
    dups = []
    for name, rhs in re.findall(r"^    (_j\d+) = (.+)$", src, re.M):
        if rhs in seen:
            dups.append((name, seen[rhs]))
        else:
            seen[rhs] = name
    alias = dict(dups)
    calls = re.findall(r"math\.(sin|cos)\(([^()]*)\)", src)
    total = len(re.findall(r"math\.(?:sin|cos)\(", src))
    distinct = len({(f, alias.get(a, a)) for f, a in calls}) + total - len(calls)
    return param_trig, dups, distinct
