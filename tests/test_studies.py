"""Fig. 4 studies: the paper's trends, asserted as measured (docs/paper.md compares them with the text)."""

from __future__ import annotations

import numpy as np
import pytest

from goursat_sym.model.families import studies as st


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


@pytest.mark.slow
def test_constant_opening_solve_converges_where_a_solution_exists() -> None:
    """Fig. 4d: converges (residual < 1e-8) at every R1 <= R1,0 of the studied range; above R1,0 the scan of the
    constant-volume curve finds no sign change of the opening residual, i.e. no admissible (alpha1, alpha2)."""
    r = st.vary_R1_constant_opening(0.96, ratios=(0.1, 0.5, 1.0, 1.3))
    assert list(r.feasible) == [True, True, True, False]
    assert np.all(r.residual[:3] < 1e-8) and r.residual[3] > 1e-3
    assert abs(r.alpha1[2] - st.ALPHA1) < 1e-9 and abs(r.alpha2[2] - st.ALPHA2) < 1e-9  # ratio 1: the reference
    assert np.all(np.isfinite(r.W[:3])) and np.isnan(r.W[3]) and abs(np.nanmin(r.W_normalised) - 1.0) < 1e-15


@pytest.mark.slow
def test_infeasibility_above_R10_is_real() -> None:
    """Independent of the scan: fsolve from a grid of starts never gets the residual below 1e-3 at R1 = 1.3 R1,0."""
    from scipy.optimize import fsolve

    from goursat_sym.model.families.banana import Banana

    R10 = 0.96
    d = 10.0 / R10**2
    ref = Banana(R10, st.ALPHA1, st.ALPHA2, 1.0, st.C, d, st.V0, fold="tangent")
    c = st.opening_curve(ref, n=24, energies=False)
    h_star = float(c.h[c.i_max])
    dS0 = ref.opening_area(h_star)
    vu0 = Banana(1.0, st.ALPHA1, st.ALPHA2, 1.0, 1.0, 1.0, st.V0, fold="tangent").volume()
    best = np.inf
    for a1, a2 in ((0.4, 0.3), (0.7, 0.5), (0.9, 0.7), (1.2, 0.9)):
        sol = fsolve(
            lambda x: st._residuals(1.3 * R10, R10, 1.0, d, h_star, dS0, vu0, x[0], x[1]), [a1, a2], full_output=True
        )
        best = min(best, float(np.max(np.abs(sol[1]["fvec"]))))
    assert best > 1e-3
