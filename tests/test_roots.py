"""The SciPy-free 1-D solvers (runtime.roots) give SciPy's doubles: brentq and bounded minimisation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from goursat_sym.runtime.roots import brentq, minimize_bounded


def _cases(n: int, seed: int):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        c = rng.uniform(-3, 3, 4)
        yield lambda x, c=c: math.sin(c[0] * x + c[1]) + c[2] * x**3 - 0.1 * c[3]


@pytest.mark.parametrize(("xtol", "rtol"), [(1e-300, 4 * np.finfo(float).eps), (1e-15, 8.9e-16), (2e-12, 8.9e-16)])
def test_brentq_is_scipys_to_the_bit(xtol: float, rtol: float) -> None:
    scipy_brentq = pytest.importorskip("scipy.optimize").brentq
    n = 0
    for f in _cases(400, 1):
        if f(-2.0) * f(2.5) > 0:
            continue
        n += 1
        assert brentq(f, -2.0, 2.5, xtol=xtol, rtol=rtol) == scipy_brentq(f, -2.0, 2.5, xtol=xtol, rtol=rtol)
    assert n > 100


def test_brentq_errors_and_exact_ends() -> None:
    with pytest.raises(ValueError, match="different signs"):
        brentq(lambda x: x * x + 1.0, -1.0, 1.0)
    with pytest.raises(ValueError, match="xtol"):
        brentq(lambda x: x, -1.0, 1.0, xtol=0.0)
    with pytest.raises(ValueError, match="rtol"):
        brentq(lambda x: x, -1.0, 1.0, rtol=1e-17)
    assert brentq(lambda x: x - 1.0, 1.0, 2.0) == 1.0 and brentq(lambda x: x - 2.0, 1.0, 2.0) == 2.0
    with pytest.raises(RuntimeError, match="convergence"):
        brentq(lambda x: -1.0 if x < 0.3 else 1.0, 0.0, 1.0, xtol=1e-300, rtol=np.finfo(float).eps, maxiter=5)


def test_minimize_bounded_is_scipys_to_the_bit() -> None:
    minimize_scalar = pytest.importorskip("scipy.optimize").minimize_scalar
    rng = np.random.default_rng(2)
    for _ in range(300):
        c = rng.uniform(-3, 3, 3)
        lo, hi = sorted(rng.uniform(-4, 4, 2))

        def f(x: float, c: np.ndarray = c) -> float:
            return (x - c[0]) ** 2 * (1 + 0.3 * math.cos(c[1] * x)) + c[2]

        xatol = 1e-14 * max(1.0, hi - lo)
        ref = minimize_scalar(f, bounds=(lo, hi), method="bounded", options={"xatol": xatol})
        x, fx, ok = minimize_bounded(f, lo, hi, xatol=xatol)
        assert (x, fx, ok) == (float(ref.x), float(ref.fun), bool(ref.success))


def test_minimize_bounded_refuses_bad_bounds() -> None:
    with pytest.raises(ValueError, match="bounds"):
        minimize_bounded(lambda x: x, 1.0, 0.0)
    x, _, ok = minimize_bounded(lambda x: (x - 0.25) ** 2, 0.0, 1.0, maxiter=3)
    assert not ok and 0.0 <= x <= 1.0
