"""The rest shape is the entered profile, or a RestShapeWarning says why not.

At h = 0, theta_u = eps |w| / P with w = U1 U2' - U2 U1': past a sign change of w with no fold there the
rest surface is the entered profile reflected.  ``folds="tangent"`` puts the folds at the sign changes (and
eps0 = sign(w) on the first panel), so that S(u, v, 0) = V1(v) (U1, U2, 0) + (0, 0, V2(v)) exactly.
"""

from __future__ import annotations

import math
import re
import warnings

import numpy as np
import pytest

import goursat_sym as gs
from goursat_sym.errors import FoldError, RestShapeWarning
from goursat_sym.model.families.banana import banana_surface

EXAMPLE = dict(U1="3 + cos(u)", U2="sin(u)", V1="cos(v)", V2="1.5*sin(v)", u_range=(0, 6), v_range=(-1, 1))
#: The sign changes of w = (3 + cos u) cos u + sin^2 u = 3 cos u + 1: acos(-1/3) and 2 pi - acos(-1/3).
ROOTS = (math.acos(-1 / 3), 2 * math.pi - math.acos(-1 / 3))
BANANA = (1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94)


def build(**kw):
    """A GoursatSurface and the RestShapeWarnings its construction raised."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        s = gs.GoursatSurface(**kw)
    return s, [w for w in caught if issubclass(w.category, RestShapeWarning)]


def entered(U1, U2, V1, V2, uu, vv):
    """V1(v) (U1(u), U2(u), 0) + (0, 0, V2(v)) from plain NumPy functions of the entered profile."""
    x, y = U1(uu), U2(uu)
    return np.stack([V1(vv) * x, V1(vv) * y, V2(vv) + 0 * uu], axis=-1)


def grid(u_range, v_range, n=41):
    uu, vv = np.meshgrid(np.linspace(*u_range, n), np.linspace(*v_range, n - 4), indexing="ij")
    return uu.ravel(), vv.ravel()


# ------------------------------------------------------------------ the warning
def test_example_warns_naming_both_points_and_the_fix():
    s, caught = build(**EXAMPLE)
    assert len(caught) == 1
    msg = str(caught[0].message)
    named = [float(x) for x in re.search(r"changes sign at u = ([0-9., ]+) inside", msg).group(1).split(", ")]
    assert [f"{x:.4f}" for x in named] == ["1.9106", "4.3726"]
    assert np.allclose(named, ROOTS, rtol=0, atol=1e-9)
    assert "reflected past that point" in msg and 'folds="tangent"' in msg and "add a fold" in msg
    assert caught[0].filename == __file__  # points at the caller's line
    assert np.allclose(s.w_sign_changes, ROOTS, rtol=0, atol=1e-12)


def test_example_rest_shape_is_reflected_without_folds():
    """A worked case: S(3, 0.3, 0) = (1.578, 1.102, 0.443), the entered profile gives (1.920, 0.135, 0.443)."""
    s, _ = build(**EXAMPLE)
    got = s.points(3.0, 0.3, 0.0)
    want = entered(lambda t: 3 + np.cos(t), np.sin, np.cos, lambda t: 1.5 * np.sin(t), 3.0, 0.3)
    assert np.allclose(got, [1.5782528, 1.10208461, 0.44328031], atol=1e-7)
    assert np.allclose(want, [1.92023351, 0.13481709, 0.44328031], atol=1e-7)


def test_no_warning_with_tangent_folds_or_a_fold_at_each_point():
    _, caught = build(**EXAMPLE, folds="tangent")
    assert caught == []
    _, caught = build(**EXAMPLE, folds=(ROOTS[0] * (1 + 1e-11), ROOTS[1]))  # within 1e-9 relative: at the fold
    assert caught == []
    _, caught = build(**EXAMPLE, folds=(ROOTS[0],))  # the second one is still unfolded
    assert len(caught) == 1 and "u = 4.372552071 inside" in str(caught[0].message)
    _, caught = build(**EXAMPLE, folds=(ROOTS[0] + 1e-6, ROOTS[1]))  # near is not at
    assert len(caught) == 1 and "u = 1.910633236 inside" in str(caught[0].message)


def test_double_zero_does_not_warn():
    """r = 2 + u, polar angle (u - 1)^3: w = r^2 3 (u - 1)^2 touches 0 at u = 1 without crossing."""
    s, caught = build(
        U1="(2 + u)*cos((u - 1)**3)",
        U2="(2 + u)*sin((u - 1)**3)",
        V1="cos(v)",
        V2="sin(v)",
        u_range=(0, 2),
        v_range=(-1, 1),
    )
    assert caught == [] and s.w_sign_changes == ()
    uu, vv = grid(s.u_range, s.v_range)
    want = entered(
        lambda t: (2 + t) * np.cos((t - 1) ** 3), lambda t: (2 + t) * np.sin((t - 1) ** 3), np.cos, np.sin, uu, vv
    )
    assert np.max(np.abs(s.points(uu, vv, 0.0) - want)) < 1e-12


# --------------------------------------------------------- folds="tangent"
def test_tangent_rest_shape_is_the_entered_profile():
    s, _ = build(**EXAMPLE, folds="tangent")
    assert s.fold_rule == "tangent" and s.eps0 == 1
    assert np.allclose(s.folds, ROOTS, rtol=0, atol=1e-12) and isinstance(s.folds[0], float)
    assert "folds=(1.91063" in repr(s) and "fold_rule='tangent'" in repr(s)
    assert np.all(s.structure.tau == 1.0)
    uu, vv = grid(s.u_range, s.v_range)
    want = entered(lambda t: 3 + np.cos(t), np.sin, np.cos, lambda t: 1.5 * np.sin(t), uu, vv)
    assert np.max(np.abs(s.points(uu, vv, 0.0) - want)) < 1e-12
    assert np.allclose(s.points(3.0, 0.3, 0.0), [1.92023351, 0.13481709, 0.44328031], atol=1e-7)
    # no crease at rest: the one-sided normals agree at each fold
    assert np.max(np.abs([s.fold_angle(i, np.linspace(-1, 1, 9), 0.0) for i in range(2)])) < 1e-7


def test_tangent_with_w_negative_on_the_first_panel_takes_eps0_minus_one():
    """U2 = -sin u runs clockwise: w = -(3 cos u + 1) < 0 on [0, 1.91); eps0 = sign(w) = -1."""
    kw = dict(EXAMPLE, U2="-sin(u)")
    s, caught = build(**kw, folds="tangent")
    assert caught == [] and s.eps0 == -1 and np.allclose(s.folds, ROOTS, rtol=0, atol=1e-12)
    uu, vv = grid(s.u_range, s.v_range)
    want = entered(lambda t: 3 + np.cos(t), lambda t: -np.sin(t), np.cos, lambda t: 1.5 * np.sin(t), uu, vv)
    assert np.max(np.abs(s.points(uu, vv, 0.0) - want)) < 1e-12
    # eps0=+1 given explicitly is honoured: the mirror image (y -> -y, the plane theta = theta(u0) = 0)
    m, _ = build(**kw, folds="tangent", eps0=1)
    assert m.eps0 == 1 and m.fold_rule == "tangent"
    assert np.max(np.abs(m.points(uu, vv, 0.0) - want * [1, -1, 1])) < 1e-12


def test_tangent_piecewise_with_a_sign_change_across_the_junction():
    """Arc (3 + cos u, sin u) on [0, 3] (w = 3 cos u + 1: root acos(-1/3), w(3) = -1.97), then a line with
    direction (1, 2) on [3, 4] (w = 2 U1 - U2 = 3.88 > 0): w changes sign across the C0 junction u = 3."""
    c3, s3 = math.cos(3.0), math.sin(3.0)
    pieces = [
        gs.Piece(U1="3 + cos(u)", U2="sin(u)", u_range=(0, 3)),
        gs.Piece(U1=f"{3 + c3!r} + (u - 3)", U2=f"{s3!r} + 2*(u - 3)", u_range=(3, 4)),
    ]
    common = dict(pieces=pieces, V1="2 + cos(v)", V2="sin(v)", v_range=(-1, 1))
    s0, caught = build(**common)
    assert len(caught) == 1 and "u = 1.910633236, 3 inside" in str(caught[0].message)
    s, caught = build(**common, folds="tangent")
    assert caught == [] and s.folds[1] == 3.0 and abs(s.folds[0] - ROOTS[0]) < 1e-12 and s.eps0 == 1

    def U(t):
        t = np.asarray(t, dtype=float)
        line = t > 3
        return (np.where(line, 3 + c3 + (t - 3), 3 + np.cos(t)), np.where(line, s3 + 2 * (t - 3), np.sin(t)))

    uu, vv = grid(s.u_range, s.v_range)
    want = entered(lambda t: U(t)[0], lambda t: U(t)[1], lambda t: 2 + np.cos(t), np.sin, uu, vv)
    assert np.max(np.abs(s.points(uu, vv, 0.0) - want)) < 1e-12
    assert np.max(np.abs(s0.points(uu, vv, 0.0) - want)) > 0.1  # without folds it is not


def test_with_params_recomputes_and_flipped_keeps_the_choice():
    kw = dict(EXAMPLE, U1="a + cos(u)", params={"a": 3.0})
    s, _ = build(**kw, folds="tangent")
    assert np.allclose(s.folds, ROOTS, rtol=0, atol=1e-12)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RestShapeWarning)
        t = s.with_params(a=2.0)  # w = 2 cos u + 1: roots 2 pi / 3, 4 pi / 3
        f = s.flipped()
        tf = f.with_params(a=2.0)
    assert t.fold_rule == "tangent" and np.allclose(t.folds, (2 * math.pi / 3, 4 * math.pi / 3), rtol=0, atol=1e-12)
    uu, vv = grid(s.u_range, s.v_range)
    want = entered(lambda x: 2 + np.cos(x), np.sin, np.cos, lambda x: 1.5 * np.sin(x), uu, vv)
    assert np.max(np.abs(t.points(uu, vv, 0.0) - want)) < 1e-12
    assert f.fold_rule == "tangent" and f.eps0 == -1 and f.folds == s.folds
    assert np.max(np.abs(f.points(uu, vv, 0.0) - s.points(uu, vv, 0.0) * [1, -1, 1])) < 1e-12
    assert tf.fold_rule == "tangent" and tf.eps0 == -1 and tf.folds == t.folds  # still the mirror image
    assert np.isclose(f.bending_energy(0.5, rtol=1e-8), s.bending_energy(0.5, rtol=1e-8), rtol=1e-7)
    # given folds stay given: with_params keeps the numbers (and warns about the unfolded points)
    g, _ = build(**kw, folds=(1.0,))
    with pytest.warns(RestShapeWarning, match=r"u = 2\.094395102, 4\.188790205 inside"):
        h = g.with_params(a=2.0)
    assert h.folds == (1.0,) and h.fold_rule is None


def test_bad_folds_string_is_a_fold_error():
    with pytest.raises(FoldError, match=r'expected a sequence of numbers or "tangent", got \'tangential\''):
        gs.GoursatSurface(**EXAMPLE, folds="tangential")
    with pytest.raises(FoldError, match="got '12'"):
        gs.GoursatSurface(**EXAMPLE, folds="12")


# ------------------------------------------------------------------- banana
@pytest.mark.parametrize("fold", ["none", "jun1", "jun2", "tangent"])
def test_banana_family_does_not_warn(fold):
    """The family's fold options are the paper's (ERRATA 12): banana_surface does not raise the warning."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", RestShapeWarning)
        sh = gs.banana(*BANANA, fold=fold)
    # the sign change of w on C2 (u = 1.4556) is where fold="tangent" puts its fold; u_jun,1 is a double zero
    assert np.isclose(sh.surface.w_sign_changes[0], 1.4556275608373204, rtol=0, atol=1e-12)
    assert 0.7752 not in sh.surface.w_sign_changes
    if fold == "tangent":
        assert sh.folds == sh.surface.w_sign_changes
        assert np.all(sh.surface.structure.tau == 1.0)
    else:
        assert np.any(sh.surface.structure.tau == -1.0)  # the reflected part the warning would name


def test_banana_profile_as_a_plain_surface_warns_at_the_c2_point():
    base = banana_surface(*BANANA)
    with pytest.warns(RestShapeWarning, match=r"u = 1\.455627561 inside"):
        gs.GoursatSurface(pieces=base.pieces, V1=base.V1, V2=base.V2, v_range=base.v_range, params=base.params)
    two = banana_surface(1.0, 0.7752, 0.7752, 1.0, 10.0, 10.0, 0.94)
    assert two.w_sign_changes == (0.7752,)  # two arcs: w changes sign across the junction u_jun,1
