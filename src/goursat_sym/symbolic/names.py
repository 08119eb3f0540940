"""Names of parameters: what a parameter may be called (no SymPy: checked before anything is parsed)."""

from __future__ import annotations

import keyword

from ..errors import ExpressionError

__all__ = ["RESERVED", "check_param_name"]

#: Names a parameter may not take: coordinates and names used inside kernels.
RESERVED = frozenset({"u", "v", "h", "eps", "tau", "params", "out", "o", "math", "np", "numba", "pid"})


def check_param_name(name: str) -> str:
    """Return ``name`` if it can name a parameter, else raise.

    >>> check_param_name("R1")
    'R1'
    """
    if not isinstance(name, str) or not name.isidentifier() or keyword.iskeyword(name):
        raise ExpressionError(
            f"parameter name: expected a Python identifier such as 'R1', got {name!r}. "
            "Rename the parameter."
        )
    if name in RESERVED or name.startswith("_"):
        raise ExpressionError(
            f"parameter name: expected a name other than {sorted(RESERVED)} and not starting "
            f"with '_', got {name!r}. Rename the parameter."
        )
    return name
