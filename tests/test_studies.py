"""Fig. 4 studies: the paper's trends, asserted as measured (docs/paper.md compares them with the text)."""

from __future__ import annotations

import numpy as np
import pytest

from goursat_sym.families import studies as st


@pytest.fixture(scope="module")
def by_d() -> list[st.OpeningCurve]:
    return st.vary_d(n=32)


def test_vary_d_keeps_volume_and_orders_openings(by_d: list[st.OpeningCurve]) -> None:
    vols = [c.shell.volume() for c in by_d]
    assert np.ptp(vols) < 1e-10 * vols[0]  # constant Vol along the family (R1^2 d fixed)
    d = np.array([c.shell.d for c in by_d])
    peak = np.array([c.dS_bar[c.i_max] for c in by_d])
    lam_at_peak = np.array([c.one_minus_lambda[c.i_max] for c in by_d])
    order = np.argsort(d)
    assert np.all(np.diff(peak[order]) > 0)  # larger d opens more (paper: yes)
    assert np.all(np.diff(lam_at_peak[order]) < 0)  # ... with less vertical deformation (paper: yes)
    for c in by_d:
        assert np.all(np.isfinite(c.W)) and c.W[0] == 0.0 and np.all(c.W[1:] > 0)
    # small d only opens; large d opens then closes (paper: yes)
    assert by_d[-1].dS_bar.min() > -1e-12 and by_d[0].dS_bar.min() < -0.5


def test_vary_b_decreasing_b_opens_more() -> None:
    curves = st.vary_b(n=24)
    b = np.array([c.shell.b for c in curves])
    peak = np.array([c.dS_bar[c.i_max] for c in curves])
    order = np.argsort(b)
    assert np.all(np.diff(peak[order]) < 0)  # smaller b, larger opening (paper: yes)


def test_constant_opening_solve_converges_below_R10() -> None:
    r = st.vary_R1_constant_opening(0.96, ratios=[0.6, 0.8, 1.0])
    assert np.all(r.residual < 1e-8)
    assert abs(r.alpha1[-1] - st.ALPHA1) < 1e-9 and abs(r.alpha2[-1] - st.ALPHA2) < 1e-9  # ratio 1: the reference
    assert np.all(np.isfinite(r.W)) and abs(np.nanmin(r.W_normalised) - 1.0) < 1e-15
