"""Goursat's theorem, symbolically: E, F, G independent of h, M = 0, and a broken family rejected."""

from __future__ import annotations

import pytest
import sympy as sp

import goursat_sym as gs
from goursat_sym.errors import IsometryError
from goursat_sym.symbolic import derive
from goursat_sym.symbolic.isometry import isometry_differences, simplify_zero, verify_isometry
from goursat_sym.symbolic.symbols import eps, h, u, v


@pytest.mark.parametrize("u3_zero", [False, True])
def test_general_theorem(u3_zero: bool) -> None:
    assert gs.verify_goursat_theorem(u3_zero=u3_zero) == {"E": 0, "F": 0, "G": 0, "M": 0}


def test_simplify_zero_uses_eps_squared_one_and_keeps_what_does_not_vanish() -> None:
    """Zero where the numerator vanishes with eps^2 = 1 (the denominator's eps^2 too), else the difference."""
    x = sp.Symbol("x", positive=True)
    assert simplify_zero((eps**2 - 1) / (x + eps**2)) == 0
    assert simplify_zero(eps**3 / (x + 1) - eps / (x + eps**2)) == 0  # numerator eps^3 (x + eps^2) - eps (x + 1)
    assert simplify_zero(sp.sin(x) ** 2 + sp.cos(x) ** 2 - 1) == 0  # the numerator needs simplify
    kept = simplify_zero((eps - 1) / (x + 1))
    assert kept != 0 and sp.simplify(kept - (eps - 1) / (x + 1)) == 0


def test_first_form_closed_forms() -> None:
    """E = (V1+U3)^2 |U'|^2, F = (V1+U3) V1' U.U', G = V1'^2 |U|^2 + V2'^2 (ERRATA 3), EG-F^2 (1.3.11)."""
    p = derive.general_profile()
    g = derive.derive_geometry(p, derive.deformed_inputs(p))
    U1, U2, U3, V1, V2 = p.U1, p.U2, p.U3, p.V1, p.V2
    d = sp.diff
    E = (V1 + U3) ** 2 * (d(U1, u) ** 2 + d(U2, u) ** 2)
    F = (V1 + U3) * d(V1, v) * (U1 * d(U1, u) + U2 * d(U2, u))
    G = d(V1, v) ** 2 * (U1**2 + U2**2) + d(V2, v) ** 2
    W2 = (V1 + U3) ** 2 * (d(V1, v) ** 2 * p.w**2 + d(V2, v) ** 2 * p.c2)
    for got, want in ((g.E, E), (g.F, F), (g.G, G), (g.W2, W2)):
        assert sp.simplify(derive.reduce_eps(sp.expand(got - want))) == 0


def test_M_vanishes_and_mirror_flips_L_N() -> None:
    """M = 0 identically and (L, N) change sign with eps (the mirror symmetry of section 1.4)."""
    p = derive.general_profile()
    g = derive.derive_geometry(p, derive.deformed_inputs(p))
    assert sp.expand(g.det_uv) == 0
    for det in (g.det_uu, g.det_vv):
        flipped = det.subs(eps, -eps)
        assert sp.simplify(derive.reduce_eps(sp.expand(flipped + det))) == 0


def test_theta_rate_difference_is_exact() -> None:
    """The cancellation-free D equals sqrt(Q)/(P+h) - |w|/P."""
    U1, U2 = 2 + sp.cos(u), sp.sin(u) + u / 3
    p = derive.Profile(U1, U2, 0, sp.cos(v), sp.sin(v))
    Q = p.w**2 + h * p.c2
    plain = sp.sqrt(Q) / (p.P + h) - sp.Abs(p.w) / p.P
    D = derive.theta_rate_difference(p)
    f = sp.lambdify((u, h), D - plain)
    for uu in (0.1, 0.7, 1.9):
        for hh in (0.0, 1e-3, 0.5):
            assert abs(f(uu, hh)) < 1e-14


def _no_h_in_theta(p: derive.Profile) -> derive.FrameInputs:
    """A family that is NOT of Goursat form: f deforms but theta_u forgets the h term."""
    ok = derive.deformed_inputs(p)
    return derive.FrameInputs(f=ok.f, theta_u=eps * sp.Abs(p.w) / ok.f**2, zp=ok.zp, h=h)


def _rigid_z(p: derive.Profile) -> derive.FrameInputs:
    """Another non-Goursat family: z' = V2' is not corrected by h."""
    ok = derive.deformed_inputs(p)
    return derive.FrameInputs(f=ok.f, theta_u=ok.theta_u, zp=sp.diff(p.V2, v), h=h)


@pytest.mark.slow
def test_broken_theta_rule_is_rejected() -> None:
    with pytest.raises(IsometryError, match=r"E\(h\) - E\(0\)"):
        gs.verify_goursat_theorem(rule=_no_h_in_theta)


def test_broken_z_rule_names_G() -> None:
    diffs = isometry_differences(derive.general_profile(), _rigid_z)
    assert diffs["E"] == 0 and diffs["F"] == 0 and diffs["M"] == 0
    assert diffs["G"] != 0 and diffs["G"].has(h)
    with pytest.raises(IsometryError, match=r"G\(h\) - G\(0\)"):
        gs.verify_goursat_theorem(rule=_rigid_z)


@pytest.mark.slow
def test_user_surface_isometry(fold_u3: gs.GoursatSurface, banana: gs.GoursatSurface) -> None:
    assert fold_u3.verify_isometry() == {"E": 0, "F": 0, "G": 0, "M": 0}
    assert banana.verify_isometry() == {"E": 0, "F": 0, "G": 0, "M": 0}


@pytest.mark.slow
def test_user_surface_broken_rule_shows_difference(fold_u3: gs.GoursatSurface) -> None:
    with pytest.raises(IsometryError) as info:
        verify_isometry([(p.U1, p.U2, p.U3) for p in fold_u3.pieces], fold_u3.V1, fold_u3.V2, rule=_no_h_in_theta)
    msg = str(info.value)
    assert "piece 0" in msg and "E(h) - E(0) =" in msg and "h" in msg.split("=", 1)[1]


def test_fold_cosine_matches_one_sided_normals(fold_u3: gs.GoursatSurface) -> None:
    """The symbolic n+ . n- at the fold equals cos of the kernels' fold angle."""
    import numpy as np

    piece = fold_u3.pieces[0]
    p = derive.Profile(piece.U1, piece.U2, piece.U3, fold_u3.V1, fold_u3.V2)
    c = sp.lambdify((u, v, h), derive.fold_cosine(p), "numpy")
    uf = fold_u3.folds[0]
    for vv in (-0.7, 0.0, 0.4):
        for hh in (0.0, 0.3, 0.9 * fold_u3.h_max):
            alpha = float(fold_u3.fold_angle(0, vv, hh))
            assert abs(np.cos(alpha) - c(uf, vv, hh)) < 1e-13
            assert 0.0 < alpha < np.pi
