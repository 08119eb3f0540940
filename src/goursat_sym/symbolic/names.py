"""Names of parameters: what a parameter may be called (no SymPy: checked before anything is parsed).

The names the expression grammar (:mod:`.grammar`) gives a meaning, its functions and
constants and the SymPy constants it refuses, live here too: a parameter may not take one
of them (``E`` would silently be Euler's number in a string).
"""

from __future__ import annotations

import keyword

from ..errors import ExpressionError

__all__ = [
    "RESERVED",
    "FUNCTION_NAMES",
    "CONSTANT_NAMES",
    "REFUSED_NAMES",
    "GRAMMAR_NAMES",
    "check_param_name",
    "is_param_name",
]

#: Names a parameter may not take: coordinates and names used inside kernels.
RESERVED = frozenset({"u", "v", "h", "eps", "tau", "params", "out", "o", "math", "np", "numba", "pid"})

#: The functions an expression string may call (:data:`.grammar.FUNCTIONS` maps them to SymPy).
FUNCTION_NAMES: tuple[str, ...] = (
    "sin",
    "cos",
    "tan",
    "cot",
    "sec",
    "csc",
    "asin",
    "acos",
    "atan",
    "acot",
    "asec",
    "acsc",
    "atan2",
    "sinh",
    "cosh",
    "tanh",
    "coth",
    "sech",
    "csch",
    "asinh",
    "acosh",
    "atanh",
    "acoth",
    "asech",
    "acsch",
    "exp",
    "log",
    "ln",
    "sqrt",
    "cbrt",
    "Abs",
    "abs",
    "sign",
    "Min",
    "Max",
)

#: The constants of the grammar: pi and Euler's number E.
CONSTANT_NAMES: tuple[str, ...] = ("pi", "E")

#: SymPy's imaginary unit and non-finite constants: refused in an expression string (and as parameter names).
REFUSED_NAMES: tuple[str, ...] = ("I", "oo", "zoo", "nan", "inf")

#: Every name the grammar gives a meaning.
GRAMMAR_NAMES = frozenset(FUNCTION_NAMES + CONSTANT_NAMES + REFUSED_NAMES)


def is_param_name(name: str) -> bool:
    """Whether ``name`` can name a parameter (what :func:`check_param_name` accepts).

    >>> is_param_name("R1"), is_param_name("_x"), is_param_name("E")
    (True, False, False)
    """
    return (
        isinstance(name, str)
        and name.isidentifier()
        and not keyword.iskeyword(name)
        and name not in RESERVED
        and not name.startswith("_")
        and name not in GRAMMAR_NAMES
    )


def check_param_name(name: str) -> str:
    """Return ``name`` if it can name a parameter, else raise.

    >>> check_param_name("R1")
    'R1'
    """
    if not isinstance(name, str) or not name.isidentifier() or keyword.iskeyword(name):
        raise ExpressionError(
            f"parameter name: expected a Python identifier such as 'c' or 'r2', got {name!r}. Rename the parameter."
        )
    if name in RESERVED or name.startswith("_"):
        raise ExpressionError(
            f"parameter name: expected a name other than {sorted(RESERVED)} and not starting "
            f"with '_', got {name!r}. Rename the parameter."
        )
    if name in GRAMMAR_NAMES:
        raise ExpressionError(
            f"parameter name: expected a name the expression grammar does not use (its functions, pi, E and "
            f"{', '.join(REFUSED_NAMES)}), got {name!r}. Rename the parameter, e.g. {name + '_'!r}."
        )
    return name
