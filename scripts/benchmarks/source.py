"""Reading the generated kernel source: a function's text, its op counts, and what its point loop calls.

Two kinds of pointwise kernel are generated per family and piece: the libm
scalar kernel ``_<family>_<k>`` (``# ops: N``, the OPS table; used for
arguments beyond the vectorised sin/cos's range) and a vectorised block loop
(parameter-only values hoisted before the loop, point-dependent sin/cos in
pairs from ``runtime.vecmath.sincos``).  The block loop is read in either of
the generator's layouts: a function ``_<family>_blk_<k>`` (``# ops: N per
point, M sin/cos pairs; H per call``) or piece k's branch inside the driver
``<family>`` (``# piece k: N ops per point, M sin/cos pairs, H per block``).

>>> trig_counts("    x = math.sin(u) + math.cos(v) / math.sqrt(w)\\n")
{'sin': 1, 'cos': 1, 'sqrt': 1, 'div': 1}
>>> src = "def f(a):\\n    c = math.cos(p)\\n    for i in range(n):\\n        s, k = sincos(a[i] / c * (1.0/2.0))\\n"
>>> loop_counts(src)
{'sincos': 1, 'libm': 0, 'sqrt': 0, 'div': 1, 'libm_per_call': 1}
"""

from __future__ import annotations

import inspect
import re
from pathlib import Path
from types import ModuleType
from typing import Any

__all__ = [
    "find_function",
    "kernel_source",
    "kernel_ops",
    "block_ops",
    "block_source",
    "trig_counts",
    "loop_counts",
    "row_kernel_name",
]

_BLOCK_OPS = re.compile(r"# ops: (\d+) per (?:point|grid node), (\d+) sin/cos pairs?(?:; (\d+) per call)?")


def find_function(mod: ModuleType, name: str) -> Any:
    """``mod.<name>``, or the global ``name`` of a family file attached to ``mod`` (its drivers' globals)."""
    fn = getattr(mod, name, None)
    if fn is not None:
        return fn
    for attr in list(vars(mod).values()):
        g = getattr(getattr(attr, "py_func", None), "__globals__", None)
        if g is not None and name in g:
            return g[name]
    return None


def _ops_table(mod: ModuleType, family: str) -> tuple[int, ...] | None:
    """``OPS[family]`` of the module, or of the family file holding the family's driver."""
    ops = getattr(mod, "OPS", {})
    if family in ops:
        return ops[family]
    g = getattr(getattr(getattr(mod, family, None), "py_func", None), "__globals__", {})
    return g.get("OPS", {}).get(family)


def kernel_source(mod: ModuleType, name: str) -> str:
    """Source text of the generated function ``name``, from ``def`` on (a family provided after the module was
    loaded lives in a file of its own: the function's own source is read first, else the module's file)."""
    py = getattr(find_function(mod, name), "py_func", None)
    if py is not None:
        try:
            text = inspect.getsource(py)
        except (OSError, TypeError):
            text = ""
        i = text.find(f"def {name}(")
        if i >= 0:
            return text[i:]
    src = Path(mod.__file__).read_text(encoding="utf-8")
    m = re.search(rf"^def {name}\(.*?(?=^@numba|\Z)", src, re.M | re.S)
    if m is None:
        raise RuntimeError(f"expected def {name} in {mod.__file__}, got none")
    return m.group(0)


def kernel_ops(mod: ModuleType, family: str, piece: int) -> int:
    """The ``# ops: N`` comment of the libm scalar kernel ``_<family>_<piece>`` (checked against the OPS table)."""
    m = re.search(r"#(?: Total)? ops: (\d+)", kernel_source(mod, f"_{family}_{piece}"))
    if m is None:
        raise RuntimeError(f"expected a '# ops: N' comment in _{family}_{piece} of {mod.__file__}, got none")
    ops = int(m.group(1))
    table = _ops_table(mod, family)
    if table is not None and ops != table[piece]:
        raise RuntimeError(f"_{family}_{piece}: expected '# ops: {table[piece]}' as in OPS, got {ops}")
    return ops


def block_source(mod: ModuleType, family: str, piece: int) -> tuple[tuple[int, int, int], str]:
    """(ops per point, sin/cos pairs per point, hoisted ops) of piece ``piece``'s vectorised loop, and its source.

    The function ``_<family>_blk_<piece>`` if the module has one, else piece
    ``piece``'s branch of the driver ``<family>`` (from its ``# piece k:``
    comment to the end of the branch).  sin/cos pairs are not among the ops;
    the hoisted ops run once per call (or block) before the loop.
    """
    name = f"_{family}_blk_{piece}"
    if find_function(mod, name) is not None:
        return block_ops(mod, name), kernel_source(mod, name)
    src = kernel_source(mod, family)
    m = re.search(
        rf"^( *)# piece {piece}: (\d+) ops per point, (\d+) sin/cos pairs?, (\d+) per (?:block|call)$", src, re.M
    )
    if m is None:
        raise RuntimeError(
            f"expected _{family}_blk_{piece} or a '# piece {piece}: N ops per point, M sin/cos "
            f"pairs, H per block' comment in {family} of {mod.__file__}, got neither"
        )
    indent = len(m.group(1))
    lines = []
    for line in src[m.end() :].splitlines()[1:]:
        if line.strip() and len(line) - len(line.lstrip(" ")) < indent:
            break
        lines.append(line)
    return (int(m.group(2)), int(m.group(3)), int(m.group(4))), "\n".join(lines) + "\n"


def block_ops(mod: ModuleType, name: str) -> tuple[int, int, int]:
    """(ops per point, sin/cos pairs per point, ops per call) from the ``# ops:`` comment of a vectorised loop.

    ``name`` is ``_<family>_blk_<k>`` (``N per point, M sin/cos pairs; H per
    call``) or a grid row kernel ``_<family>_row_<z|g>`` (``N per grid node, M
    sin/cos pairs``: H is 0).  sin/cos pairs are not among the N ops.
    """
    m = _BLOCK_OPS.search(kernel_source(mod, name))
    if m is None:
        raise RuntimeError(
            f"expected a '# ops: N per point, M sin/cos pairs; H per call' comment in {name} of "
            f"{mod.__file__}, got none"
        )
    return int(m.group(1)), int(m.group(2)), int(m.group(3) or 0)


def row_kernel_name(mod: ModuleType, family: str) -> str:
    """The name of the grid row kernel ``_<family>_row_<z|g>`` in the generated module."""
    for suffix in ("z", "g"):
        if find_function(mod, f"_{family}_row_{suffix}") is not None:
            return f"_{family}_row_{suffix}"
    raise RuntimeError(f"expected _{family}_row_z or _{family}_row_g in {mod.__file__}, got neither")


def _code(src: str) -> str:
    """``src`` without its comments (a ``# ... sin/cos pairs`` comment is not a division)."""
    return re.sub(r"#[^\n]*", "", src)


def trig_counts(src: str) -> dict[str, int]:
    """Calls of libm sin, cos, sqrt and divisions in a generated function's source (comments left out)."""
    src = _code(src)
    return {f: len(re.findall(rf"math\.{f}\(", src)) for f in ("sin", "cos", "sqrt")} | {"div": src.count("/")}


def loop_counts(src: str) -> dict[str, int]:
    """What a vectorised kernel's point loop (everything after its first ``for``) does per point.

    ``sincos``: calls of the vectorisable ``sincos``; ``libm``: libm sin/cos
    calls inside the loop (0 in a vectorised kernel); ``sqrt`` and ``div``
    in the loop (a quotient of two numbers, such as ``(1.0 / 2.0)``, is a
    constant, not counted); ``libm_per_call``: libm sin/cos before the loop
    (hoisted, parameters only, once per call or block).
    """
    parts = re.split(r"^ *for \w+ in range\(", _code(src), maxsplit=1, flags=re.M)
    head, body = (parts[0], parts[1]) if len(parts) == 2 else (src, "")
    libm = r"math\.(?:sin|cos)\("
    divs = re.sub(r"\d+\.\d+ */ *\d+\.\d+", "", body).count("/")  # (1.0 / 2.0) is a constant, not a division
    return {
        "sincos": len(re.findall(r"(?<![\w.])sincos\(", body)),
        "libm": len(re.findall(libm, body)),
        "sqrt": len(re.findall(r"math\.sqrt\(", body)),
        "div": divs,
        "libm_per_call": len(re.findall(libm, head)),
    }
