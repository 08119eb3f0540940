"""One-dimensional root finding and bounded minimisation in plain Python (no SciPy import).

The profile (zeros of w), the domain checks and the meridian (h_max) each
solve a scalar problem a few times per surface; importing ``scipy.optimize``
for them cost ~0.7 s per process.  These are Brent's methods with the same
floating-point operations, in the same order, as SciPy's ``brentq`` (its C
routine) and ``minimize_scalar(method="bounded")`` (Forsythe, Malcolm and
Moler's ``fminbound``), so the results are the same doubles (checked against
SciPy in ``tests/test_roots.py``).

>>> round(brentq(lambda x: x * x - 2.0, 0.0, 2.0, xtol=1e-15), 15)
1.414213562373095
>>> x, fx, ok = minimize_bounded(lambda x: (x - 0.3) ** 2, 0.0, 1.0, xatol=1e-12)
>>> round(x, 9), ok
(0.3, True)
"""

from __future__ import annotations

import math
from collections.abc import Callable

__all__ = ["brentq", "minimize_bounded"]

_EPS = 2.220446049250313e-16


def brentq(
    f: Callable[[float], float], a: float, b: float, xtol: float = 2e-12, rtol: float = 4 * _EPS, maxiter: int = 100
) -> float:
    """A root of ``f`` in [a, b] where f(a) and f(b) differ in sign (Brent 1973; SciPy's iteration).

    Raises ValueError for a bracket without a sign change or a tolerance SciPy
    also refuses, RuntimeError when ``maxiter`` iterations do not converge.
    """
    if xtol <= 0:
        raise ValueError(f"brentq: expected xtol > 0, got {xtol!r}")
    if rtol < _EPS:
        raise ValueError(f"brentq: expected rtol >= {_EPS!r}, got {rtol!r}")
    xpre, xcur = float(a), float(b)
    xblk = fblk = spre = scur = 0.0
    fpre, fcur = float(f(xpre)), float(f(xcur))
    if fpre * fcur > 0:
        raise ValueError("brentq: f(a) and f(b) must have different signs")
    if fpre == 0:
        return xpre
    if fcur == 0:
        return xcur
    for _ in range(maxiter):
        if fpre != 0 and fcur != 0 and (math.copysign(1.0, fpre) != math.copysign(1.0, fcur)):
            xblk, fblk = xpre, fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = (xtol + rtol * abs(xcur)) / 2
        sbis = (xblk - xcur) / 2
        if fcur == 0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            stry = _trial_step(xpre, xcur, xblk, fpre, fcur, fblk)
            if 2 * abs(stry) < min(abs(spre), 3 * abs(sbis) - delta):
                spre, scur = scur, stry  # good short step
            else:
                spre = scur = sbis
        else:
            spre = scur = sbis
        xpre, fpre = xcur, fcur
        xcur += scur if abs(scur) > delta else (delta if sbis > 0 else -delta)
        fcur = float(f(xcur))
    raise RuntimeError(f"brentq: expected convergence within {maxiter} iterations, got none (last x = {xcur!r})")


def _trial_step(xpre: float, xcur: float, xblk: float, fpre: float, fcur: float, fblk: float) -> float:
    """Brent's interpolation step; inf where a divisor is 0 (C gives inf or NaN there: both reject the step).

    A zero divisor happens when differences underflow, e.g. on a huge bracket whose
    values repeat; the caller then bisects, as SciPy's C routine does.
    """
    try:
        if xpre == xblk:  # interpolate
            return -fcur * (xcur - xpre) / (fcur - fpre)
        dpre = (fpre - fcur) / (xpre - xcur)  # extrapolate (inverse quadratic)
        dblk = (fblk - fcur) / (xblk - xcur)
        return -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
    except ZeroDivisionError:
        return math.inf


def _sign(x: float) -> float:
    return 1.0 if x > 0 else (-1.0 if x < 0 else 0.0)


def minimize_bounded(
    f: Callable[[float], float], lo: float, hi: float, xatol: float = 1e-5, maxiter: int = 500
) -> tuple[float, float, bool]:
    """(x, f(x), converged): a local minimum of ``f`` on [lo, hi] by golden sections and parabolas.

    The iteration of SciPy's ``minimize_scalar(method="bounded")``; ``converged``
    is False after ``maxiter`` evaluations or when x or f(x) is NaN.
    """
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
        raise ValueError(f"minimize_bounded: expected finite bounds lo <= hi, got ({lo!r}, {hi!r})")
    sqrt_eps = math.sqrt(2.2e-16)
    golden_mean = 0.5 * (3.0 - math.sqrt(5.0))
    a, b = float(lo), float(hi)
    fulc = a + golden_mean * (b - a)
    nfc = xf = fulc
    rat = e = 0.0
    fx = float(f(xf))
    num = 1
    fu = math.inf
    ffulc = fnfc = fx
    xm = 0.5 * (a + b)
    tol1 = sqrt_eps * abs(xf) + xatol / 3.0
    tol2 = 2.0 * tol1
    flag = 0
    while abs(xf - xm) > (tol2 - 0.5 * (b - a)):
        golden = True
        if abs(e) > tol1:  # parabolic fit
            golden = False
            r = (xf - nfc) * (fx - ffulc)
            q = (xf - fulc) * (fx - fnfc)
            p = (xf - fulc) * q - (xf - nfc) * r
            q = 2.0 * (q - r)
            if q > 0.0:
                p = -p
            q = abs(q)
            r = e
            e = rat
            if abs(p) < abs(0.5 * q * r) and p > q * (a - xf) and p < q * (b - xf):
                rat = (p + 0.0) / q
                x = xf + rat
                if (x - a) < tol2 or (b - x) < tol2:
                    rat = tol1 * (_sign(xm - xf) + ((xm - xf) == 0))
            else:
                golden = True
        if golden:
            e = (a - xf) if xf >= xm else (b - xf)
            rat = golden_mean * e
        x = xf + (_sign(rat) + (rat == 0)) * max(abs(rat), tol1)
        fu = float(f(x))
        num += 1
        if fu <= fx:
            if x >= xf:
                a = xf
            else:
                b = xf
            fulc, ffulc = nfc, fnfc
            nfc, fnfc = xf, fx
            xf, fx = x, fu
        else:
            if x < xf:
                a = x
            else:
                b = x
            if fu <= fnfc or nfc == xf:
                fulc, ffulc = nfc, fnfc
                nfc, fnfc = x, fu
            elif fu <= ffulc or fulc == xf or fulc == nfc:
                fulc, ffulc = x, fu
        xm = 0.5 * (a + b)
        tol1 = sqrt_eps * abs(xf) + xatol / 3.0
        tol2 = 2.0 * tol1
        if num >= maxiter:
            flag = 1
            break
    if math.isnan(xf) or math.isnan(fx) or math.isnan(fu):
        flag = 2
    return xf, fx, flag == 0
