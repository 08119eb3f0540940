"""A kernel family is one declaration (kernelspec.FAMILIES) plus one expression builder (@builder).

The example family here is the one of docs/architecture.md ("Adding a kernel family"): E G - F^2 at points,
declared and registered test-locally (monkeypatched registries, a temporary kernel cache), generated and
compiled for the README surface and checked against finite differences of its points.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

import goursat_sym as gs
from goursat_sym import kernelspec
from goursat_sym.errors import KernelError
from goursat_sym.kernelspec import Family
from goursat_sym.runtime import fields, loader
from goursat_sym.symbolic import derive, expressions
from goursat_sym.symbolic.expressions import builder
from goursat_sym.symbolic.symbols import eps

#: The README's surface (U3 = 0.3 u, one fold at u = 1).
README = dict(
    U1="2 + cos(u)",
    U2="sin(u)",
    U3="0.3*u",
    V1="cos(v)",
    V2="2*sin(v)",
    u_range=(0.0, 2.0),
    v_range=(-1.0, 1.0),
    folds=(1.0,),
)


@pytest.fixture
def registries(monkeypatch: pytest.MonkeyPatch) -> None:
    """Builders that the test may extend (declarations are added with monkeypatch.setitem); restored afterwards."""
    monkeypatch.setattr(expressions, "BUILDERS", dict(expressions.BUILDERS))


def _declare_metric_det(monkeypatch: pytest.MonkeyPatch) -> None:
    """The whole of a new kernel family: one declaration, one builder."""
    fam = Family("metric_det", ("u", "v", "h", "eps"), ("EG_F2",), "uv", "metric_det()")
    monkeypatch.setitem(kernelspec.FAMILIES, fam.name, fam)

    @builder("metric_det")
    def _metric_det(u3_zero: bool, state: str) -> dict[str, sp.Expr]:
        g = derive.jet_geometry(u3_zero, state)
        return {"EG_F2": g["E"] * g["G"] - g["F"] ** 2}


def _first_form_fd(s: gs.GoursatSurface, u: np.ndarray, v: np.ndarray, h: float, d: float = 1e-5) -> np.ndarray:
    """E G - F^2 from central differences of the points S(u, v, h)."""
    Su = (s.points(u + d, v, h) - s.points(u - d, v, h)) / (2 * d)
    Sv = (s.points(u, v + d, h) - s.points(u, v - d, h)) / (2 * d)
    E, F, G = (np.einsum("...i,...i->...", a, b) for a, b in ((Su, Su), (Su, Sv), (Sv, Sv)))
    return E * G - F**2


@pytest.mark.slow
def test_a_declared_family_is_generated_compiled_and_right(registries, monkeypatch, tmp_path):
    _declare_metric_det(monkeypatch)
    monkeypatch.setenv("GOURSAT_SYM_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(loader, "_LOADED", {})  # no module of an earlier test: this one is generated here

    s = gs.GoursatSurface(**README, families=("metric_det",))
    u = np.array([0.3, 0.7, 1.4, 1.8])  # both sides of the fold
    v = np.array([-0.6, 0.1, 0.4, 0.8])
    for h in (0.3, 1.2):
        got = fields.evaluate(s.compiled, "metric_det", u, v, h)[:, 0]
        np.testing.assert_allclose(got, _first_form_fd(s, u, v, h), rtol=1e-7)
    assert list((tmp_path / "cache").rglob("metric_det.py")), "the family's kernels were written to the cache"


def test_the_builder_derives_what_the_declaration_names(registries, monkeypatch):
    _declare_metric_det(monkeypatch)
    (det,) = expressions.family_expressions("metric_det", u3_zero=False)
    g = derive.jet_geometry(False, "deformed")
    want = g["E"] * g["G"] - g["F"] ** 2
    rng = np.random.default_rng(1)
    for sign in (1, -1):
        at = {x: sp.Float(rng.uniform(0.5, 1.5)) for x in want.free_symbols | det.free_symbols} | {eps: sign}
        assert float(det.xreplace(at)) == pytest.approx(float(want.xreplace(at)), rel=1e-12)


def test_an_unknown_group_is_a_typed_error(registries, monkeypatch):
    fam = Family("orphan", ("u", "v", "h", "eps"), ("x",), "uv", "a test", group="no_such_group")
    monkeypatch.setitem(kernelspec.FAMILIES, fam.name, fam)
    with pytest.raises(KernelError, match="expected a registered group .* got 'no_such_group'"):
        expressions.family_expressions("orphan", u3_zero=True)


def test_a_group_has_one_builder(registries):
    with pytest.raises(KernelError, match="one builder per group, got a second for 'curvature'"):
        builder("curvature")(lambda u3_zero, state: {})


@pytest.mark.parametrize(
    "kw, what",
    [
        (dict(axis="w"), "axis"),
        (dict(state="resting"), "state"),
        (dict(serves=("curvature",)), "serves"),
        (dict(base="bending"), "wrt"),
    ],
)
def test_a_bad_declaration_is_a_typed_error(kw, what):
    args = dict(name="bad", args=("u",), outputs=("x",), axis="u") | kw
    with pytest.raises(KernelError, match=f"kernel family 'bad': expected {what} among"):
        Family(**args)


def test_derived_tuples_follow_the_declarations():
    fams = kernelspec.FAMILIES.values()
    assert kernelspec.GRID_FAMILIES == ("bending", "bending_dh", "bending_dp", "koiter_dp")
    assert kernelspec.SHAPE_FAMILIES == ("profile", "theta", "meridian")
    assert set(kernelspec.GRADIENT_FAMILIES) == {
        "bending_dh",
        "normal_dh",
        "fold",
        "jets_u",
        "jets_v",
        *kernelspec.SENSITIVITY_FAMILIES,
    }
    assert set(kernelspec.CHAINED_FAMILIES) == set(kernelspec.GRADIENT_FAMILIES) - set(kernelspec.JET_FAMILIES)
    jets = ("jets_u", "jets_v")
    assert all(f.group == f.name.removesuffix("_rest") for f in fams if f.base is None and f.name not in jets)
    assert {kernelspec.FAMILIES[f].group for f in jets} == {"jets"}  # the jets themselves, one builder
    assert all(f.state == ("rest" if f.name.endswith("_rest") else "deformed") for f in fams)
    assert {f.group for f in fams if f.base is None} == set(expressions.BUILDERS)  # one builder per group, no spare
    assert kernelspec.families_for("energy") == ("forms", "forms_rest", "bending")
    with pytest.raises(KernelError, match="need: expected one of"):
        kernelspec.families_for("curvature")
