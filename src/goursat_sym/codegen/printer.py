"""SymPy printers for the kernels: integer powers as products, ``math.sqrt``, floats printed with ``repr``.

:class:`KernelPrinter` subclasses SymPy's :class:`~sympy.printing.pycode.PythonCodePrinter`; only the
printing of numbers and powers differs (so the output is deterministic and LLVM sees
multiplications instead of ``pow`` calls).  :class:`ArrayPrinter` prints the same expressions for
NumPy arrays (the array twins of the grid drivers, :mod:`goursat_sym.runtime.interpreted`): the
same numbers and products, ``np`` functions, and every branch as ``np.where``.
"""

from __future__ import annotations

import sympy as sp
from sympy.printing.precedence import precedence
from sympy.printing.pycode import PythonCodePrinter

__all__ = ["KernelPrinter", "ArrayPrinter", "UnsupportedForArrays", "pycode", "arraycode"]


class KernelPrinter(PythonCodePrinter):
    """Python printer tuned for Numba: integer powers as products, sqrt calls, repr floats.

    The derivatives of the grammar's non-smooth functions (Abs, sign, Max, Min) print as their values
    off the kink: ``DiracDelta`` as 0, ``Heaviside`` as a step.
    """

    _sqrt = "math.sqrt"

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

    def _where(self, cond: str, yes: str, no: str) -> str:
        """``yes`` where ``cond`` holds, else ``no`` (a Python conditional; ``np.where`` for arrays)."""
        return f"({yes} if {cond} else {no})"

    def _print_Heaviside(self, expr: sp.Expr) -> str:
        x = self._print(expr.args[0])
        at0 = self._print(expr.args[1]) if len(expr.args) > 1 else "0.5"
        return self._where(f"{x} > 0.0", "1.0", self._where(f"{x} < 0.0", "0.0", at0))

    def _print_sign(self, expr: sp.Expr) -> str:
        x = self._print(expr.args[0])  # SymPy's text, +0.0 at -0.0
        return self._where(f"{x} == 0", "0.0", f"{self._module_format('math.copysign')}(1, {x})")

    def _print_Function(self, expr: sp.Expr) -> str:
        name = type(expr).__name__
        if name == "_recip":
            return f"(1.0/({self._print(expr.args[0])}))"
        if name == "_rsqrt":
            return f"(1.0/{self._sqrt}({self._print(expr.args[0])}))"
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
            return f"{self._sqrt}({self._print(base)})"
        if ex == sp.Rational(-1, 2):
            return f"(1.0/{self._sqrt}({self._print(base)}))"
        if ex == sp.Rational(3, 2):
            return f"({b}*{self._sqrt}({self._print(base)}))"
        if ex == sp.Rational(-3, 2):
            return f"(1.0/({b}*{self._sqrt}({self._print(base)})))"
        return self._power(b, self.parenthesize(ex, precedence(expr), strict=False))

    def _power(self, base: str, ex: str) -> str:
        """``base**ex`` for any other exponent (both printed, parenthesized as needed)."""
        return f"({base}**{ex})"


class UnsupportedForArrays(ValueError):
    """An expression the array printer cannot print (a function with no NumPy counterpart)."""


#: ``math`` names computed exactly (IEEE) by NumPy, and their ufuncs.
_NUMPY_NAMES = {"fabs": "abs", **{n: n for n in ("sqrt", "copysign", "floor", "ceil", "pi", "e", "inf", "nan")}}

#: ``math`` functions computed by the C library: elementwise by :mod:`goursat_sym.runtime.libm_arrays`.
_LIBM_NAMES = frozenset(
    "sin cos tan asin acos atan atan2 sinh cosh tanh asinh acosh atanh "
    "exp expm1 log log1p log2 log10 cbrt hypot pow".split()
)


class ArrayPrinter(KernelPrinter):
    """The kernel printer for NumPy arrays: the same numbers and products, ``np`` ufuncs, branches as ``np.where``.

    A kernel line printed by it computes, on arrays, what the line of :class:`KernelPrinter`
    computes per point, bit for bit: the same operations in the same order (``np.sqrt``, ``+``,
    ``*``, ``/`` are IEEE's, as in the compiled code), and the C library's transcendental functions
    (``libm.sin``: :mod:`goursat_sym.runtime.libm_arrays`, not NumPy's own SIMD ufuncs, which may
    differ in the last bit).  A Python conditional becomes ``np.where``, which evaluates both
    branches (the one not taken may overflow or divide by zero: the caller ignores NumPy's
    warnings).  A function with no counterpart raises :class:`UnsupportedForArrays`.
    """

    _sqrt = "np.sqrt"

    def _module_format(self, fqn: str, register: bool = True) -> str:
        head, _, name = fqn.partition(".")
        if head != "math":
            return super()._module_format(fqn, register)
        if name in _NUMPY_NAMES:
            return f"np.{_NUMPY_NAMES[name]}"
        if name in _LIBM_NAMES:
            return f"libm.{name}"
        raise UnsupportedForArrays(f"math.{name} has no elementwise counterpart in the array printer")

    def _power(self, base: str, ex: str) -> str:
        return f"libm.pow({base}, {ex})"  # the C library's pow, as Numba's ** on floats

    def _where(self, cond: str, yes: str, no: str) -> str:
        return f"np.where({cond}, {yes}, {no})"

    def _print_Piecewise(self, expr: sp.Piecewise) -> str:
        out = None
        for e, c in reversed(expr.args):
            if out is None:
                if c != sp.true:
                    raise UnsupportedForArrays("a Piecewise without a last True branch has no value everywhere")
                out = self._print(e)
            else:
                out = self._where(self._print(c), self._print(e), out)
        return str(out)

    def _print_ITE(self, expr: sp.Expr) -> str:
        return self._where(*(self._print(a) for a in expr.args))

    def _fold(self, ufunc: str, args: tuple[sp.Expr, ...]) -> str:
        out = self._print(args[0])
        for a in args[1:]:
            out = f"{ufunc}({out}, {self._print(a)})"
        return out

    def _print_Max(self, expr: sp.Expr) -> str:
        return self._fold("np.maximum", expr.args)

    def _print_Min(self, expr: sp.Expr) -> str:
        return self._fold("np.minimum", expr.args)

    def _print_And(self, expr: sp.Expr) -> str:
        return self._fold("np.logical_and", expr.args)

    def _print_Or(self, expr: sp.Expr) -> str:
        return self._fold("np.logical_or", expr.args)

    def _print_Not(self, expr: sp.Expr) -> str:
        return f"np.logical_not({self._print(expr.args[0])})"

    def _print_Abs(self, expr: sp.Expr) -> str:
        return f"np.abs({self._print(expr.args[0])})"


_PRINTER = KernelPrinter()
_ARRAY_PRINTER = ArrayPrinter()


def pycode(expr: sp.Expr) -> str:
    """Print ``expr`` as Numba-ready Python source.

    >>> u = sp.Symbol("u")
    >>> pycode(sp.sqrt(u) / u**2)
    '(1.0/(u*math.sqrt(u)))'
    """
    return _PRINTER.doprint(expr)


def arraycode(expr: sp.Expr) -> str:
    """Print ``expr`` as NumPy source for arrays (:class:`ArrayPrinter`).

    >>> u, w = sp.symbols("u w")
    >>> arraycode(sp.Piecewise((0, sp.Eq(w, 0)), (sp.sqrt(u) / w, True)))
    'np.where((w == 0.0), 0.0, np.sqrt(u)/w)'
    """
    return _ARRAY_PRINTER.doprint(expr)
