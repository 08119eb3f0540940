"""The Gauss-Kronrod (7, 15) rule of the energies: QUADPACK's table as constants, SciPy's rule, exactness."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from goursat_sym.runtime.quadrature import WG7, WGK15, XGK15, gauss_kronrod


def test_the_constants_are_scipys_rule() -> None:
    rules = pytest.importorskip("scipy.integrate._rules")
    r = rules.GaussKronrodQuadrature(15)
    xs, wks = (np.asarray(a, dtype=float).ravel() for a in r.nodes_and_weights)
    xg, wgs = (np.asarray(a, dtype=float).ravel() for a in r.lower_nodes_and_weights)
    order = np.argsort(xs)
    x, wk, wg = gauss_kronrod()
    assert np.max(np.abs(x - xs[order])) <= 1e-15 and np.max(np.abs(wk - wks[order])) <= 1e-15
    on_gauss = wg != 0
    assert on_gauss.sum() == 7 and np.allclose(x[on_gauss], np.sort(xg), rtol=0, atol=1e-15)
    assert np.max(np.abs(wg[on_gauss] - wgs[np.argsort(xg)])) <= 1e-15


def test_the_table_is_quadpacks_and_symmetric() -> None:
    assert len(XGK15) == len(WGK15) == 8 and len(WG7) == 4 and XGK15[-1] == 0.0
    x, wk, wg = gauss_kronrod()
    assert np.all(np.diff(x) > 0) and np.array_equal(x, -x[::-1]) and np.array_equal(wk, wk[::-1])
    assert np.array_equal(wg[1::2], wg[1::2][::-1]) and not wg[0::2].any()
    assert math.isclose(wk.sum(), 2.0, rel_tol=0, abs_tol=2e-16) and math.isclose(wg.sum(), 2.0, abs_tol=2e-16)
    with pytest.raises(ValueError, match="n = 15"):
        gauss_kronrod(21)
    assert not x.flags.writeable  # shared by every energy call


def _exact(k: int) -> float:
    """int_{-1}^{1} x^k dx."""
    return float(Fraction(2, k + 1)) if k % 2 == 0 else 0.0


@pytest.mark.parametrize("k", range(31))
def test_kronrod_exact_to_degree_22_gauss_to_13(k: int) -> None:
    x, wk, wg = gauss_kronrod()
    for w, degree in ((wk, 22), (wg, 13)):
        got = float(np.sum(w * x**k))
        if k <= degree:
            assert abs(got - _exact(k)) <= 4e-16, (k, degree, got)
        elif k % 2 == 0:
            assert abs(got - _exact(k)) > 1e-12, (k, degree, got)  # and not beyond (the degree is exact)
