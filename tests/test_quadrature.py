"""The quadrature building blocks against closed forms."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import ellipeinc

from goursat_sym.runtime.quadrature import cumulative, gauss_kronrod, graded_breaks, kronrod_panels


def test_kronrod_and_gauss_exactness() -> None:
    x, wk, wg = gauss_kronrod(15)
    for k in range(0, 30):
        exact = 0.0 if k % 2 else 2.0 / (k + 1)
        if k <= 22:
            assert abs(np.sum(wk * x**k) - exact) < 1e-14
        if k <= 13:
            assert abs(np.sum(wg * x**k) - exact) < 1e-14
    assert np.count_nonzero(wg) == 7
    assert abs(np.sum(wg * x**14) - 2 / 15) > 1e-6  # G7 is not exact beyond degree 13


def test_kronrod_panels_integrate_a_kink_exactly_when_it_is_a_break() -> None:
    br = np.array([-1.0, 0.3, 2.0])
    xn, wk, _ = kronrod_panels(br)
    assert abs(np.sum(wk * np.abs(xn - 0.3)) - (1.3**2 / 2 + 1.7**2 / 2)) < 1e-14


def test_graded_breaks_reach_the_target_width() -> None:
    br = graded_breaks(0.0, 1.0, 1e-6, None)
    assert br[0] == 0.0 and br[-1] == 1.0 and np.all(np.diff(br) > 0)
    assert abs(br[1] - 1e-6) < 1e-18
    ratios = np.diff(br)[1:8] / np.diff(br)[0:7]
    assert np.all(ratios > 1.0) and len(br) < 20


@pytest.mark.parametrize("m", [0.3, 0.9])
def test_cumulative_against_incomplete_elliptic_integral(m: float) -> None:
    """int_0^x sqrt(1 - m sin^2 t) dt = E(x | m) (scipy.special.ellipeinc), with a sqrt-type end at m -> 1."""
    F = cumulative(lambda t: np.sqrt(1 - m * np.sin(t) ** 2), [0.0, 0.7, 1.5])
    x = np.linspace(0, 1.5, 31)
    assert np.max(np.abs(F(x)[:, 0] - ellipeinc(x, m))) < 1e-14


def test_cumulative_resolves_a_sqrt_h_layer() -> None:
    h = 1e-10
    F = cumulative(lambda t: np.sqrt(t**2 + h), [-1.0, 0.0, 1.0])
    exact = np.sqrt(1 + h) + h * np.arcsinh(1 / np.sqrt(h))  # int_{-1}^{1}
    assert abs(F.total[0] - exact) < 1e-13 * exact
