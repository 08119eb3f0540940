"""The C library's functions elementwise on NumPy arrays: the compiled kernels' libm calls, bit for bit.

A compiled kernel's ``math.sin`` (``exp``, ``log``, ``pow`` ...) is a call of the C library's
function (Numba lowers it to LLVM's intrinsic, which calls libm), as is Python's ``math.sin``.
NumPy's own ufuncs are other implementations (SIMD loops that may differ in the last bit), so
the array twins of the grid drivers (:mod:`goursat_sym.codegen.arrays`) call these instead:
``math``'s function on each element (about 60 ns per element: the twins call them on the
u-node and v-node arrays, whose length is that of the grid's side, rarely on the grid).  Where
``math`` raises (``log(0.0)``, ``pow`` of a negative base, an overflowing ``exp``) where the
compiled code returns inf or NaN, the error propagates and the caller computes compiled
(:func:`goursat_sym.runtime.interpreted.run_arrays`).

Examples
--------
>>> import math
>>> import numpy as np
>>> x = np.array([[0.5], [1.5]])
>>> bool((sin(x) == np.array([[math.sin(0.5)], [math.sin(1.5)]])).all()), sin(x).shape, sin(x).dtype
(True, (2, 1), dtype('float64'))
>>> pow(np.array([2.0, 3.0]), 0.5).tolist() == [math.pow(2.0, 0.5), math.pow(3.0, 0.5)]
True
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = [
    "sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh",
    "asinh", "acosh", "atanh", "exp", "expm1", "log", "log1p", "log2", "log10", "cbrt", "hypot", "pow",
]  # fmt: skip


def _elementwise(f: Callable[..., float], nin: int) -> Callable[..., Any]:
    """``f`` on every element of its (broadcast) arguments: a float64 array, or a float for scalars."""
    uf = np.frompyfunc(f, nin, 1)

    def call(*args: Any) -> Any:
        out = uf(*args)
        return out.astype(np.float64) if isinstance(out, np.ndarray) else float(out)

    call.__name__ = call.__qualname__ = f.__name__
    call.__doc__ = f"``math.{f.__name__}`` elementwise (the C library's, as in the compiled kernels)."
    return call


sin = _elementwise(math.sin, 1)
cos = _elementwise(math.cos, 1)
tan = _elementwise(math.tan, 1)
asin = _elementwise(math.asin, 1)
acos = _elementwise(math.acos, 1)
atan = _elementwise(math.atan, 1)
atan2 = _elementwise(math.atan2, 2)
sinh = _elementwise(math.sinh, 1)
cosh = _elementwise(math.cosh, 1)
tanh = _elementwise(math.tanh, 1)
asinh = _elementwise(math.asinh, 1)
acosh = _elementwise(math.acosh, 1)
atanh = _elementwise(math.atanh, 1)
exp = _elementwise(math.exp, 1)
expm1 = _elementwise(math.expm1, 1)
log = _elementwise(math.log, 1)
log1p = _elementwise(math.log1p, 1)
log2 = _elementwise(math.log2, 1)
log10 = _elementwise(math.log10, 1)
cbrt = _elementwise(math.cbrt, 1)
hypot = _elementwise(math.hypot, 2)
pow = _elementwise(math.pow, 2)  # the name the printer uses, as math.pow
