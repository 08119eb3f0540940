"""The banana seedpod family (section 3): geometry, lambda, h_max, opening, closure, saddle curvatures."""

from __future__ import annotations

import math

import mpmath as mp
import numpy as np
import pytest
import sympy as sp

import goursat_sym as gs
from goursat_sym.errors import RangeError
from goursat_sym.model.families.banana import Banana, banana_arcs, junctions, lambda_of
from goursat_sym.symbolic.symbols import u

FIG3 = (1.0, 0.7752, 0.7752, 1.0, 10.0, 10.0, 0.94)
FIG4 = (0.71, 0.54, 0.37, 0.5, 10.0, 10.0 / 0.71**2, 0.94)
THREE = (1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94)


def _arc_values(params: dict, k: int, x: float) -> np.ndarray:
    U1, U2 = banana_arcs()[k]
    sub = {sp.Symbol(n, real=True): val for n, val in params.items()}
    f = sp.lambdify(u, [U1.subs(sub), U2.subs(sub), sp.diff(U1, u).subs(sub), sp.diff(U2, u).subs(sub)], "mpmath")
    with mp.workdps(30):
        return np.array([float(y) for y in f(mp.mpf(x))])


def test_the_shell_has_one_public_spelling() -> None:
    """``gs.banana(...)`` builds the shell; its class is the type, not a second public constructor."""
    assert "Banana" not in gs.__all__ and not hasattr(gs, "Banana")
    sh = gs.banana(*FIG3, fold="jun1")
    assert type(sh) is Banana and round(sh.h_max, 4) == 0.5334


@pytest.mark.parametrize("pars", [THREE, FIG4])
def test_profile_is_C1_at_both_junctions(pars: tuple) -> None:
    R1, a1, a2, b, c, d, _ = pars
    params = dict(R1=R1, alpha1=a1, alpha2=a2, b=b, c=c, d=d)
    uj1, uj2, ucl = junctions(R1, a1, a2)
    for k, x in ((0, uj1), (1, uj2)):
        left, right = _arc_values(params, k, x), _arc_values(params, k + 1, x)
        assert np.max(np.abs(left - right)) < 1e-12, (k, left, right)
    end = _arc_values(params, 2, ucl)
    assert abs(end[1]) < 1e-12 and abs(end[2]) < 1e-12  # C2 ends on the x axis, vertical tangent


def test_printed_C1r_formula_is_discontinuous() -> None:
    """ERRATA 6: the printed second arc starts at angle 0 of C1r, not at -alpha1."""
    R1, a1, a2, b = 1.0, 0.7752, 0.5, 1.0
    x1 = R1 / math.cos(a1)
    x1r, y1r = R1 * (1 / math.cos(a1) - 2 * math.cos(a1)), 2 * R1 * math.sin(a1)
    uj1 = R1 * a1
    c1_end = np.array([x1 + R1 * math.cos(math.pi - uj1 / R1), b * R1 * math.sin(math.pi - uj1 / R1)])
    printed = np.array([x1r + R1 * math.cos(0.0), b * (y1r + R1 * math.sin(0.0))])
    assert np.linalg.norm(printed - c1_end) > 0.5
    params = dict(R1=R1, alpha1=a1, alpha2=a2, b=b, c=1.0, d=1.0)
    assert np.linalg.norm(_arc_values(params, 1, uj1)[:2] - c1_end) < 1e-12


def test_h_max_lambda_max_and_their_formulas() -> None:
    sh = gs.banana(*FIG3, fold="jun1")
    assert abs(sh.h_max - 10.0**2 / (10.0**2 * math.tan(0.94) ** 2)) < 1e-14
    assert abs(sh.lambda_max - 0.87435) < 5e-6
    for c, d in ((10.0, 30.0), (3.0, 1.0), (7.0, 50.0)):
        hm = d**2 / (c**2 * math.tan(0.94) ** 2)
        assert abs(lambda_of(0.94, c, d, hm) - sh.lambda_max) < 1e-12  # depends on v0 only
    other = gs.banana(1.0, 0.7752, 0.5, 1.0, 10.0, 30.0, 0.94, fold="none")
    assert abs(other.h_max - 30.0**2 / (10.0**2 * math.tan(0.94) ** 2)) < 1e-12 * other.h_max


@pytest.mark.parametrize("h_frac", [0.0, 1e-6, 0.3, 0.999])
def test_vertical_deformation_against_mpmath_ellipe(h_frac: float) -> None:
    """z(v0, h) = int_0^v0 sqrt(d^2 - (d^2 + h c^2) sin^2) = d E(v0 | 1 + h c^2 / d^2)."""
    R1, a1, a2, b, c, d, v0 = 1.0, 0.7752, 0.5, 1.0, 10.0, 30.0, 0.94
    sh = gs.banana(R1, a1, a2, b, c, d, v0)
    h = h_frac * sh.h_max
    with mp.workdps(30):
        ref = float(d * mp.ellipe(v0, 1 + mp.mpf(h) * c**2 / d**2) / (d * mp.sin(v0)))
    assert abs(sh.vertical_deformation(h) - ref) < 1e-13
    z = sh.surface.z(np.array([v0]), h)[0] / sh.surface.z(np.array([v0]), 0.0)[0]
    assert abs(z - ref) < 1e-13


def test_deformation_for_inverts_lambda() -> None:
    sh = gs.banana(*FIG3, fold="jun1")
    for lam in (0.999, 0.95, 0.9, sh.lambda_max + 1e-9):
        assert abs(sh.vertical_deformation(sh.deformation_for(lam)) - lam) < 1e-12
    with pytest.raises(RangeError, match="lambda_max"):
        sh.deformation_for(0.5)


def test_fold_options() -> None:
    three_tangent = gs.banana(*THREE, fold="tangent")
    (uf,) = three_tangent.folds
    assert abs(uf - three_tangent.tangency[1]) < 1e-15 and uf > three_tangent.u_jun2  # ERRATA 7
    assert three_tangent.rest_fold_angles(0.3) == (0.0,)
    fig4_jun2 = gs.banana(*FIG4, fold="jun2")
    alpha0 = fig4_jun2.rest_fold_angles(0.0)[0]
    assert 0.3 < alpha0 < 0.5  # a visible fold at rest: u_jun2 is not a tangency point
    assert gs.banana(*FIG3, fold="jun1").rest_fold_angles(0.5) == (0.0,)
    assert gs.banana(*FIG3, fold="none").folds == ()
    assert gs.banana(*FIG3, fold=1.2).folds == (1.2,)
    with pytest.raises(RangeError, match="alpha2 < alpha1"):
        gs.banana(*FIG3, fold="jun2")
    with pytest.raises(RangeError, match="expected one of"):
        gs.banana(*FIG3, fold="middle")
    for bad in (
        (1.0, 0.5, 0.7, 1.0, 1.0, 1.0, 0.9),
        (1.0, 0.5, 0.4, 1.0, -1.0, 1.0, 0.9),
        (1.0, 0.5, 0.4, 1.0, 1.0, 1.0, 1.6),
    ):
        with pytest.raises(RangeError, match="expected"):
            gs.banana(*bad)


def test_fig3_shell_closes_and_seal_round_trip() -> None:
    """Fig. 3 (circle, eps = sign(u_jun1 - u)): the opening is negative (closing), and seal() closes it."""
    sh = gs.banana(*FIG3, fold="jun1")
    assert abs(sh.opening_area(0.0)) < 1e-10
    dS = [sh.opening_area(f * sh.h_max) for f in (0.1, 0.5, 0.99)]
    assert dS[0] < 0 and dS[1] < dS[0] and dS[2] < dS[1]
    for lam in (0.95, sh.lambda_max * 1.0001):
        uc, hl = sh.seal(lam)
        assert 0 < uc < sh.u_cl0 and abs(sh.vertical_deformation(hl) - lam) < 1e-12
        y = sh.surface.points(uc, np.linspace(-sh.v0, sh.v0, 41), hl)[:, 1]
        assert np.max(np.abs(y)) < 1e-10


def test_opening_area_closed_form() -> None:
    """int c cos v sqrt(d^2 cos^2 v - h c^2 sin^2 v) dv has a closed form in s = sin v."""
    sh = gs.banana(*FIG4, fold="tangent")
    h = 0.4 * sh.h_max
    c, d, v0 = sh.c, sh.d, sh.v0
    k2 = d * d + h * c * c
    S = math.sin(v0)

    def F(x: float) -> float:
        return 0.5 * (x * math.sqrt(d * d - k2 * x * x) + d * d / math.sqrt(k2) * math.asin(math.sqrt(k2) * x / d))

    integral = c * (F(S) - F(-S))
    y0 = float(sh.surface.points(sh.u_cl0, 0.0, h)[1])
    assert abs(sh.opening_area(h) - y0 / c * integral) < 1e-10 * abs(y0 / c * integral)


@pytest.mark.parametrize("pars, fold", [(FIG3, "jun1"), (FIG4, "tangent")])
def test_saddle_curvatures_conserve_K(pars: tuple, fold: str) -> None:
    sh = gs.banana(*pars, fold=fold)
    k0m, k0l = sh.saddle_curvatures(0.0)
    K0 = k0m * k0l
    assert K0 < 0  # a saddle
    prev_m, prev_l = abs(k0m), abs(k0l)
    for f in (0.2, 0.5, 0.9):
        km, kl = sh.saddle_curvatures(f * sh.h_max)
        assert abs(km * kl - K0) < 1e-12 * abs(K0)
        assert abs(km) < prev_m and abs(kl) > prev_l  # meridional decreases, longitudinal increases (Fig. 3c, d)
        prev_m, prev_l = abs(km), abs(kl)


def _dS(sh: Banana, fracs: tuple[float, ...]) -> list[float]:
    return [sh.opening_area(f * sh.h_max) for f in fracs]


FR = (0.01, 0.1, 0.5, 0.99)


def test_closing_point_follows_eps() -> None:
    """ERRATA 12: u_cl,0 is the first return of the rest section to y = 0 for the chosen eps."""
    tangent = gs.banana(*THREE, fold="tangent")
    assert tangent.u_cl0 == tangent.u_arc_end
    goursat = gs.banana(*FIG3, fold="none")  # eps = 1 on the circle: theta reaches pi past the far point
    assert goursat.u_cl0 > goursat.u_arc_end
    assert abs(float(goursat.surface.theta(goursat.u_cl0, 0.0)) - math.pi) < 1e-12
    off = gs.banana(*FIG3, fold=1.5)  # a fold off the tangency line: closes later, at theta = 0
    assert abs(float(off.surface.theta(off.u_cl0, 0.0))) < 1e-12 and off.u_cl0 > off.u_arc_end
    for sh in (tangent, goursat, off):
        assert abs(sh.opening_area(0.0)) < 1e-9


def test_fig2_behaviours() -> None:
    """The four configurations of Fig. 2b, as measured (docs/paper.md records them against the captions)."""
    one = _dS(gs.banana(*FIG3, fold="none"), FR)  # (1) Goursat surface, eps = 1
    assert one[0] < 0 and one[1] < 0 and one[3] > 0  # closes first, opens only near h_max
    two = _dS(gs.banana(*FIG3, fold="jun1"), FR)  # (2) fold on the tangency line
    assert all(x < 0 for x in two)  # closes throughout (as the caption says)
    three = _dS(gs.banana(*FIG3, fold=1.5), FR)  # (3) fold further along the circle
    assert all(x > 0 for x in three)  # opening dominates (as the caption says)
    four = _dS(gs.banana(*THREE, fold="tangent"), FR)  # (4) alpha1 > alpha2, tangent fold in C2
    assert four[0] > 0 and four[1] > 0 and four[3] < 0  # opens at small h, closes near h_max


def test_fig1_closes_and_fig4_opens_then_closes() -> None:
    fig1 = gs.banana(0.58, 0.7752, 0.7752, 0.5, 10.0, 30.0, 0.94, fold="jun1")  # ERRATA 10
    assert fig1.opening_area(0.05) < 0
    fig4 = gs.banana(*FIG4, fold="tangent")
    dS = _dS(fig4, FR)
    assert dS[0] > 0 and dS[2] < 0


def test_trace_and_mirror_planes() -> None:
    sh = gs.banana(*THREE, fold="tangent")
    x, y = sh.trace(0.0, n=200)
    assert x.shape == y.shape == (400,)
    assert abs(y[0]) < 1e-12 and abs(y[199]) < 1e-12  # starts and closes on the x axis at rest
    assert np.all(y[1:199] > 0) and np.all(y[201:399] < 0)
    (gamma,) = sh.mirror_planes()
    uf = sh.folds[0]
    p = sh.surface.points(uf, 0.0, 0.0)
    assert abs(math.atan2(p[1], p[0]) - gamma) < 1e-12  # the mirror plane contains the fold line at rest
    xh, yh = sh.trace(0.3 * sh.h_max, n=200, mirror=False)
    assert xh.shape == (200,) and abs(yh[0]) < 1e-12


def test_saddle_curvatures_against_finite_differences_of_points() -> None:
    """Normal curvatures at (0, 0) from central differences of points(): S_uu . n / |S_u|^2 and S_vv . n / |S_v|^2."""
    sh = gs.banana(*FIG4, fold="tangent")
    s = sh.surface
    for h in (0.0, 0.3 * sh.h_max):
        du, dv = 2e-4, 2e-4
        P = lambda uu, vv, h=h: s.points(uu, vv, h)  # noqa: E731
        Su = (P(du, 0.0) - P(0.0, 0.0)) / du  # one-sided in u: u = 0 is the end of the range
        Suu = (P(2 * du, 0.0) - 2 * P(du, 0.0) + P(0.0, 0.0)) / du**2
        Sv = (P(0.0, dv) - P(0.0, -dv)) / (2 * dv)
        Svv = (P(0.0, dv) - 2 * P(0.0, 0.0) + P(0.0, -dv)) / dv**2
        n = s.normal(0.0, 0.0, h)
        km, kl = sh.saddle_curvatures(h)
        # one-sided second difference at the end has O(du) error: compare to 1e-3 relative
        assert abs(Suu @ n / (Su @ Su) - km) < 1e-3 * abs(km)
        assert abs(Svv @ n / (Sv @ Sv) - kl) < 1e-6 * abs(kl)


@pytest.mark.parametrize("pars", [THREE, FIG4])
def test_a_tangent_shell_closes_at_the_end_of_C2_on_one_surface_fewer(pars: tuple, monkeypatch) -> None:
    """fold="tangent": the surface ending at C2's end is built first and is the shell's (2 surfaces, not 3);
    the same u_cl0, folds and shape as the route that continues C2 past its end and checks there."""
    import sys

    module = sys.modules[Banana.__module__]
    built: list[float | None] = []
    make = module.banana_surface

    def counted(*args, **kw):
        built.append(kw.get("u_end"))
        return make(*args, **kw)

    monkeypatch.setattr(module, "banana_surface", counted)
    sh = Banana(*pars, fold="tangent")
    assert len(built) == 2 and sh.u_cl0 == sh.u_arc_end == built[1]
    R2 = (2 * math.sin(sh.alpha1) / math.sin(sh.alpha2) - 1) * sh.R1
    ext = make(*pars, folds=sh.folds, u_end=sh.u_arc_end + 0.999 * math.pi * R2)  # the continued profile
    assert sh._closes_at_end(ext)
    uu = np.linspace(0.0, sh.u_arc_end, 9)
    assert np.array_equal(
        sh.surface.points(uu, 0.3, 0.2), make(*pars, folds=sh.folds, u_end=sh.u_cl0).points(uu, 0.3, 0.2)
    )
    built.clear()
    other = Banana(*pars, fold="jun1")
    assert built == [ext.u_range[1], other.u_cl0]  # other folds: C2 continued first, then the shell's surface
    assert other.tangency == sh.tangency and len(built) == 3  # the helper surface only when asked
