"""A SymPy printer for Numba source: integer powers as products, ``math.sqrt``, floats printed with ``repr``.

Subclasses SymPy's :class:`~sympy.printing.pycode.PythonCodePrinter`; only the
printing of numbers and powers differs (so the output is deterministic and
LLVM sees multiplications instead of ``pow`` calls).
"""

from __future__ import annotations

import sympy as sp
from sympy.printing.precedence import precedence
from sympy.printing.pycode import PythonCodePrinter

__all__ = ["KernelPrinter", "pycode"]


class KernelPrinter(PythonCodePrinter):
    """Python printer tuned for Numba: integer powers as products, sqrt calls, repr floats.

    The derivatives of the grammar's non-smooth functions (Abs, sign, Max, Min) print as their values
    off the kink: ``DiracDelta`` as 0, ``Heaviside`` as a step.
    """

    def __init__(self) -> None:
        super().__init__({"fully_qualified_modules": True, "standard": "python3"})

    def _print_Float(self, expr: sp.Float) -> str:
        return repr(float(expr))

    def _print_Rational(self, expr: sp.Rational) -> str:
        return f"({float(expr.p)!r}/{float(expr.q)!r})"

    def _print_Integer(self, expr: sp.Integer) -> str:
        return repr(float(expr)) if abs(int(expr)) < 2**53 else repr(int(expr))

    def _print_DiracDelta(self, expr: sp.Expr) -> str:
        # the derivative of sign (of Abs, Max, Min): zero off the kink, where every kernel is evaluated
        # (a kink inside a piece is a line of measure zero; split the piece there for energies across it)
        return "0.0"

    def _print_Heaviside(self, expr: sp.Expr) -> str:
        x = self._print(expr.args[0])
        at0 = self._print(expr.args[1]) if len(expr.args) > 1 else "0.5"
        return f"(1.0 if {x} > 0.0 else (0.0 if {x} < 0.0 else {at0}))"

    def _print_Function(self, expr: sp.Expr) -> str:
        name = type(expr).__name__
        if name == "_recip":
            return f"(1.0/({self._print(expr.args[0])}))"
        if name == "_rsqrt":
            return f"(1.0/math.sqrt({self._print(expr.args[0])}))"
        return super()._print_Function(expr)

    def _print_Pow(self, expr: sp.Pow, rational: bool = False) -> str:
        base, ex = expr.args
        b = self.parenthesize(base, precedence(sp.Mul(2, 3, evaluate=False)) + 1, strict=False)
        if ex.is_Integer:
            n = int(ex)
            if 1 <= n <= 4:
                return "(" + "*".join([b] * n) + ")"
            if -4 <= n <= -1:
                return "(1.0/(" + "*".join([b] * (-n)) + "))"
        if ex == sp.Rational(1, 2):
            return f"math.sqrt({self._print(base)})"
        if ex == sp.Rational(-1, 2):
            return f"(1.0/math.sqrt({self._print(base)}))"
        if ex == sp.Rational(3, 2):
            return f"({b}*math.sqrt({self._print(base)}))"
        if ex == sp.Rational(-3, 2):
            return f"(1.0/({b}*math.sqrt({self._print(base)})))"
        return f"({b}**{self.parenthesize(ex, precedence(expr), strict=False)})"


_PRINTER = KernelPrinter()


def pycode(expr: sp.Expr) -> str:
    """Print ``expr`` as Numba-ready Python source.

    >>> u = sp.Symbol("u")
    >>> pycode(sp.sqrt(u) / u**2)
    '(1.0/(u*math.sqrt(u)))'
    """
    return _PRINTER.doprint(expr)
