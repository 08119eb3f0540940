"""Branch-free sin and cos that LLVM vectorises inside Numba loops.

Why hand-written: Numba lowers ``math.sin``/``math.cos`` (and ``np.sin``/``np.cos``) to scalar
libm calls, so a kernel loop that needs a sine is not vectorised.  Numba vectorises them only
through Intel SVML, which needs an SVML-enabled llvmlite; the registry's llvmlite (0.50, with
Numba 0.68) has none, and no library reachable from Numba offers a vectorisable sin/cos.  These
functions are plain arithmetic and selects, which LLVM inlines into the caller's loop (not
``inline="always"``, which re-types them at every call site and slows compilation), so it sees
straight-line code and emits packed (ymm/zmm) instructions (timings: ``docs/design-notes.md``).
A caller compiled with ``cache=True``
embeds this code, and Numba's cache does not see changes to this module: this file is one of
the generator's sources (:data:`goursat_sym.codegen.expression_set.GENERATOR_SOURCES`), so
editing it changes every generated module's inputs hash and the kernels are regenerated.

Algorithm (FreeBSD msun / fdlibm, made branch-free):

1. n = round(x * 2/pi) by the 1.5 * 2**52 shift (round to nearest, exact for |n| < 2**51).
2. Cody-Waite reduction y + t = x - n pi/2 with pi/2 = P1 + P2 + P3 + P3T (31, 32, 28 and 53
   significant bits; |pi/2 - sum| < 2**-159).  For |n| < 2**20 the products n*P1, n*P2, n*P3 are
   exact, x - n*P1 is exact, and the errors of the two following subtractions are recovered
   exactly (Fast2Sum when the minuend is the larger, else the subtraction itself is exact: the
   operands are multiples of 2**-65, resp. 2**-96, and the result has fewer than 53 bits).  The
   remaining error, below n 2**-155 + 2**-105 |y|, is under 2**-74 |y| since no double with
   |n| < 2**21 lies closer than 2**-61 to n pi/2 (the closest: 45.553093477052 = 29 pi/2 - 2**-60.5).
   fdlibm's branch-free three-part variant (a 53-bit tail after P2) is not enough for that range:
   its cos(413441.44719405076) (n = 263205) is 1.06 ulp off.
3. The FreeBSD ``__kernel_sin``/``__kernel_cos`` polynomials on [-pi/4, pi/4] with the tail t.
4. The quadrant n mod 4 (computed in floating point: no float-to-int conversion, so NaN stays
   harmless and AVX2 needs no scalar conversions) selects and negates the two results.

The result is within 1 ulp of the true value for |x| <= :data:`XMAX` (tests/test_vecmath.py checks
it against mpmath on the hardest arguments).  For |x| > XMAX, inf and nan the functions return
nan, never a wrong number: a kernel ORs :func:`needs_libm` over its arguments into a flag and the
Python layer recomputes the flagged call with libm.

Examples
--------
>>> from goursat_sym.runtime.vecmath import XMAX, cos, needs_libm, sin, sincos
>>> sincos(0.0)
(0.0, 1.0)
>>> sin(-0.0), cos(-0.0)
(-0.0, 1.0)
>>> needs_libm(XMAX), needs_libm(2.0 * XMAX), needs_libm(float("nan"))
(False, True, True)
"""

from __future__ import annotations

import numpy as np

from .jitcache import njit

__all__ = ["XMAX", "sincos", "sincos_arrays", "sin", "cos", "needs_libm"]

#: Largest |x| of the fast path: just below (2**20 - 1/2) pi/2 = 1647098.54, so |n| <= 2**20 - 1.
XMAX = 1647098.5

_INV_PIO2 = 6.36619772367581382433e-01  # 2/pi rounded
_SHIFT = 6755399441055744.0  # 1.5 * 2**52: (v + SHIFT) - SHIFT rounds v to an integer
# pi/2 = _P1 + _P2 + _P3 + _P3T (fdlibm's pio2_1, pio2_2, pio2_3, pio2_3t)
_P1 = 1.57079632673412561417e00  # 0x3FF921FB54400000, 31 significant bits
_P2 = 6.07710050630396597660e-11  # 0x3DD0B4611A600000, 32 bits
_P3 = 2.02226624871116645580e-21  # 0x3BA3198A2E000000, 28 bits
_P3T = 8.47842766036889956997e-32  # 0x397B839A252049C1, pi/2 - P1 - P2 - P3 rounded
# __kernel_sin: sin(y) ~ y + S1 y^3 + ... + S6 y^13 on [-pi/4, pi/4]
_S1 = -1.66666666666666324348e-01
_S2 = 8.33333333332248946124e-03
_S3 = -1.98412698298579493134e-04
_S4 = 2.75573137070700676789e-06
_S5 = -2.50507602534068634195e-08
_S6 = 1.58969099521155010221e-10
# __kernel_cos: cos(y) ~ 1 - y^2/2 + C1 y^4 + ... + C6 y^14 on [-pi/4, pi/4]
_C1 = 4.16666666666666019037e-02
_C2 = -1.38888888888741095749e-03
_C3 = 2.48015872894767294178e-05
_C4 = -2.75573143513906633035e-07
_C5 = 2.08757232129817482790e-09
_C6 = -1.13596475577881948265e-11

# No inline="always": LLVM inlines these small functions into the caller's loop anyway.
_jit = njit(error_model="numpy", cache=True, nogil=True)


@_jit
def needs_libm(x: float) -> bool:
    """True where the fast path does not apply: |x| > XMAX, inf or nan.

    Written ``not (abs(x) <= XMAX)`` so that nan (every comparison false) is flagged.  A kernel
    accumulates ``flag |= needs_libm(x)`` in its loop (the loop still vectorises) and the caller
    recomputes with libm when the flag is set.

    Examples
    --------
    >>> from goursat_sym.runtime.vecmath import needs_libm
    >>> needs_libm(1.0), needs_libm(float("inf")), needs_libm(-1e7)
    (False, True, True)
    """
    return not (abs(x) <= XMAX)


@_jit
def _reduce(x: float) -> tuple[float, float, float]:
    """(y, t, q): y + t = x - n pi/2 to ~2**-70 relative, |y| <~ pi/4, q = n mod 4 as a float.

    Out of range (see :func:`needs_libm`) x is replaced by nan, so everything after is nan.
    """
    return _cody_waite(x if abs(x) <= XMAX else np.nan)


@_jit
def _cody_waite(x: float) -> tuple[float, float, float]:
    """:func:`_reduce` after its range check: arithmetic only (so its Python function takes arrays too)."""
    fn = (x * _INV_PIO2 + _SHIFT) - _SHIFT
    r1 = x - fn * _P1  # exact
    w2 = fn * _P2  # exact
    r2 = r1 - w2
    e2 = (r1 - r2) - w2  # r1 - w2 = r2 + e2 exactly
    w3 = fn * _P3  # exact
    r3 = r2 - w3
    e3 = (r2 - r3) - w3  # r2 - w3 = r3 + e3 exactly
    w = fn * _P3T - (e2 + e3)
    y = r3 - w
    t = (r3 - y) - w  # y + t = r3 - w exactly
    q = fn - 4.0 * np.floor(0.25 * fn)  # exact: 0.0, 1.0, 2.0 or 3.0
    return y, t, q


@_jit
def _kernel_sin(y: float, t: float, z: float) -> float:
    """sin(y + t) for |y| <~ pi/4, |t| <= ulp(y)/2, z = y*y (FreeBSD k_sin.c)."""
    v = z * y
    r = _S2 + z * (_S3 + z * _S4) + z * (z * z) * (_S5 + z * _S6)
    return y - ((z * (0.5 * t - v * r) - t) - v * _S1)


@_jit
def _kernel_cos(y: float, t: float, z: float) -> float:
    """cos(y + t) for |y| <~ pi/4, |t| <= ulp(y)/2, z = y*y (FreeBSD k_cos.c)."""
    zz = z * z
    r = z * (_C1 + z * (_C2 + z * _C3)) + zz * zz * (_C4 + z * (_C5 + z * _C6))
    hz = 0.5 * z
    w = 1.0 - hz
    return w + (((1.0 - w) - hz) + (z * r - y * t))


@_jit
def sincos(x: float) -> tuple[float, float]:
    """(sin x, cos x), each within 1 ulp for |x| <= XMAX; (nan, nan) beyond and for inf, nan.

    Parameters
    ----------
    x : float
        Angle in radians.

    Returns
    -------
    tuple of float
        ``(sin(x), cos(x))``; sin is odd and cos even exactly (``sin(-0.0)`` is ``-0.0``).

    Examples
    --------
    >>> from goursat_sym.runtime.vecmath import sincos
    >>> sincos(0.0)
    (0.0, 1.0)
    >>> sincos(-0.0)
    (-0.0, 1.0)
    >>> sincos(1e-300)
    (1e-300, 1.0)
    >>> sincos(float("inf"))
    (nan, nan)
    """
    y, t, q = _reduce(x)
    z = y * y
    s = _kernel_sin(y, t, z)
    c = _kernel_cos(y, t, z)
    odd = (q == 1.0) | (q == 3.0)
    sn = c if odd else s
    cs = s if odd else c
    sn = -sn if q >= 2.0 else sn
    cs = -cs if (q == 1.0) | (q == 2.0) else cs
    return sn, cs


def sincos_arrays(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`sincos` on every element of an array: the same operations, so the same bits.

    For the array twins of the grid drivers (:mod:`goursat_sym.codegen.arrays`), which compute
    on NumPy arrays what a compiled row kernel computes per node: the Python functions of the
    reduction and the two polynomials run on whole arrays, the selects are ``np.where``.

    Examples
    --------
    >>> import numpy as np
    >>> x = np.array([0.0, -0.0, 1.0, 2.5, 1e6, float("inf")])
    >>> s, c = sincos_arrays(x)
    >>> all(tuple(map(float, p)) == sincos(float(v)) or np.isnan(p).all() for v, p in zip(x, zip(s, c)))
    True
    """
    x = np.asarray(x, dtype=np.float64)
    y, t, q = _cody_waite.py_func(np.where(np.abs(x) <= XMAX, x, np.nan))
    z = y * y
    s = _kernel_sin.py_func(y, t, z)
    c = _kernel_cos.py_func(y, t, z)
    odd = (q == 1.0) | (q == 3.0)
    sn = np.where(odd, c, s)
    cs = np.where(odd, s, c)
    sn = np.where(q >= 2.0, -sn, sn)
    cs = np.where((q == 1.0) | (q == 2.0), -cs, cs)
    return sn, cs


@_jit
def sin(x: float) -> float:
    """sin x within 1 ulp for |x| <= XMAX; nan beyond and for inf, nan (see :func:`sincos`).

    Examples
    --------
    >>> from goursat_sym.runtime.vecmath import sin
    >>> sin(0.0), sin(-0.0)
    (0.0, -0.0)
    """
    return sincos(x)[0]


@_jit
def cos(x: float) -> float:
    """cos x within 1 ulp for |x| <= XMAX; nan beyond and for inf, nan (see :func:`sincos`).

    Examples
    --------
    >>> from goursat_sym.runtime.vecmath import cos
    >>> cos(0.0)
    1.0
    """
    return sincos(x)[1]
