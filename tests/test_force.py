"""The actuation force dE/dh: exact h-derivatives of the energies.

Checked against independent computations: Richardson-extrapolated central differences of
``total_energy`` at rtol 1e-12, a 40-digit mpmath evaluation (and mpmath's own numerical
derivative) of the SymPy expressions, and the known laws at small h and near h_max.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import textwrap
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

import goursat_sym as gs
from goursat_sym.app.cli import main
from goursat_sym.errors import DeformationError, DivergenceWarning, EnergyError
from goursat_sym.model.families.banana import Banana

README = dict(U1="2 + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)", u_range=(0, 2), v_range=(-1, 1), folds=(1.0,))
#: A fold, two parameters and U3 (the similarity family of tests/test_energy_reference.py).
SCALED = dict(
    U1="a*(2 + cos(u))",
    U2="a*sin(u)",
    U3="c*0.3*u",
    V1="cos(v)",
    V2="a*2*sin(v)",
    u_range=(0.0, 2.0),
    v_range=(-1.0, 1.0),
    folds=(1.0,),
    params={"a": 1.25, "c": 0.75},
)
BANANA = (1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94)


@pytest.fixture(scope="module")
def readme() -> gs.GoursatSurface:
    return gs.GoursatSurface(**README)


@pytest.fixture(scope="module")
def bananas() -> dict[str, Banana]:
    return {str(f): gs.banana(*BANANA, fold=f) for f in ("none", "tangent", 1.2)}


def _scaled() -> gs.GoursatSurface:
    return gs.GoursatSurface(**SCALED)


def _piecewise() -> gs.GoursatSurface:
    """A circle arc then a straight segment (a C1 break at u = 1), two folds (tests/test_mesh_grid.py's)."""
    return gs.GoursatSurface(
        pieces=[
            gs.Piece(U1="2 + cos(u)", U2="sin(u)", u_range=(0, 1)),
            gs.Piece(U1="2 + cos(1) - 0.8*sin(1)*(u - 1)", U2="sin(1) + 1.3*(u - 1)", u_range=(1, 1.7)),
        ],
        V1="cos(v)",
        V2="2*sin(v)",
        v_range=(-1, 1),
        folds=(0.55, 1.31),
    )


def richardson(E, h: float, d: float) -> float:
    """(4 D(d/2) - D(d)) / 3 with D(d) = (E(h + d) - E(h - d)) / (2 d): error O(d^4)."""

    def D(x: float) -> float:
        return (E(h + x) - E(h - x)) / (2 * x)

    return (4 * D(d / 2) - D(d)) / 3


def _check_against_differences(s: gs.GoursatSurface, h: float, **kw: object) -> float:
    F = s.actuation_force(h, rtol=1e-10, **kw)
    ref = richardson(lambda x: s.total_energy(x, rtol=1e-12, **kw), h, 1e-3 * min(h, s.h_max - h))
    assert F == pytest.approx(ref, rel=1e-6, abs=0)
    return abs(F / ref - 1)


# ------------------------------------------------------------------- finite differences
@pytest.mark.parametrize("fold", ["none", "tangent", "1.2"])
def test_banana_force_is_the_derivative_of_the_total_energy(bananas: dict[str, Banana], fold: str) -> None:
    s = bananas[fold].surface
    assert len(s.folds) == (0 if fold == "none" else 1)
    _check_against_differences(s, 0.1)


def test_readme_force_is_the_derivative_of_the_total_energy(readme: gs.GoursatSurface) -> None:
    for h in (0.05, 0.9):
        _check_against_differences(readme, h)
    _check_against_differences(readme, 0.3, model="koiter", nu=0.25, sigma=0.7, B=2.0)


@pytest.mark.slow
@pytest.mark.parametrize("make", [_scaled, _piecewise], ids=["fold+params+U3", "piecewise"])
def test_user_surface_force_is_the_derivative_of_the_total_energy(make) -> None:
    s = make()
    for h in (0.02, 0.5 * s.h_max):
        _check_against_differences(s, h)


def test_parts_add_up_and_arrays_are_elementwise(readme: gs.GoursatSurface) -> None:
    hs = np.array([[0.0, 0.2], [0.4, 1.0]])
    F = readme.actuation_force(hs)
    assert F.shape == hs.shape and np.all(np.isfinite(F))
    for idx, hv in np.ndenumerate(hs):
        assert F[idx] == readme.actuation_force(float(hv))
    fb, ff = readme.bending_force(0.4), readme.fold_force(0.4, per_fold=True)
    assert ff.shape == (1,) and F[1, 0] == pytest.approx(fb + ff[0], rel=1e-15)


def test_banana_shell_delegates_to_its_surface(bananas: dict[str, Banana]) -> None:
    sh = bananas["tangent"]
    assert sh.actuation_force(0.2, rtol=1e-9) == sh.surface.actuation_force(0.2, rtol=1e-9)


# ------------------------------------------------------------------- the laws
def _slope(x: np.ndarray, y: np.ndarray) -> float:
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])


def test_small_h_law_with_a_zero_of_w_is_h_to_the_minus_half(bananas: dict[str, Banana]) -> None:
    s = bananas["none"].surface
    assert s.tangency_points()  # w vanishes on u_range: E_b ~ sqrt(h)
    hs = np.logspace(-9, -6, 4)
    assert _slope(hs, s.actuation_force(hs)) == pytest.approx(-0.5, abs=1e-4)


def test_small_h_law_without_a_zero_of_w_is_linear(readme: gs.GoursatSurface) -> None:
    assert readme.tangency_points() == ()  # w = 1 + 2 cos(u) > 0 on [0, 2]: E ~ h^2
    hs = np.logspace(-9, -6, 4)
    assert _slope(hs, readme.actuation_force(hs)) == pytest.approx(1.0, abs=1e-4)


@pytest.mark.parametrize("which", ["banana", "readme"])
def test_force_diverges_like_one_over_the_distance_to_h_max(
    which: str, bananas: dict[str, Banana], readme: gs.GoursatSurface
) -> None:
    s = bananas["none"].surface if which == "banana" else readme
    d = s.h_max * np.logspace(-5, -7, 3)
    F = s.actuation_force(s.h_max - d)
    assert _slope(d, F) == pytest.approx(-1.0, abs=0.01)
    c = d * F  # -> a constant (the correction is O(sqrt(delta)))
    assert abs(c[-1] / c[-2] - 1) < 0.01


# ------------------------------------------------------------------- h = 0 and bad input
def test_h0_is_the_limit(readme: gs.GoursatSurface, bananas: dict[str, Banana]) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert readme.actuation_force(0.0) == 0.0
        assert bananas["tangent"].surface.fold_force(0.0) == 0.0
    with pytest.warns(DivergenceWarning, match=r"h\^\(-1/2\)"):
        F = bananas["tangent"].actuation_force([0.0, 0.1])
    assert F[0] == math.inf and math.isfinite(F[1])


@pytest.mark.parametrize("h", [-0.1, math.nan, math.inf, 10.0, "x"])
def test_bad_h_gives_the_energies_errors(readme: gs.GoursatSurface, h: object) -> None:
    with pytest.raises(DeformationError) as energy:
        readme.total_energy(h)
    for fn in (readme.actuation_force, readme.bending_force, readme.fold_force):
        with pytest.raises(DeformationError) as force:
            fn(h)
        assert str(force.value) == str(energy.value)


@pytest.mark.parametrize("kw", [dict(nu=0.7), dict(B=0.0), dict(rtol=1e-20), dict(sigma=-1.0), dict(model="x")])
def test_bad_material_gives_the_energies_errors(readme: gs.GoursatSurface, kw: dict) -> None:
    with pytest.raises(EnergyError) as energy:
        readme.total_energy(0.1, **kw)
    with pytest.raises(EnergyError) as force:
        readme.actuation_force(0.1, **kw)
    assert str(force.value) == str(energy.value)


def test_h_max_is_a_typed_error_never_inf_or_nan(bananas: dict[str, Banana]) -> None:
    s = bananas["tangent"].surface
    for fn in (s.actuation_force, s.bending_force, s.fold_force):
        with pytest.raises(DeformationError, match=r"expected h < h_max=0\.53.*1/\(h_max - h\).*0\.999 \* h_max"):
            fn([0.1, s.h_max])
    F = s.actuation_force([1e-12, 1e-3, 0.25, s.h_max * (1 - 1e-7)])
    assert np.all(np.isfinite(F)) and np.all(F > 0)


@pytest.mark.slow
def test_random_profiles_and_domain_edges_give_numbers_or_typed_errors() -> None:
    """The no-NaN probe of docs/errors.md (tests/nan_probe.py) on the force: random profiles, edges of h favoured."""
    from nan_probe import classify, draw_point, draw_profile, random_family

    family = random_family()
    bn = gs.banana(*BANANA, fold="tangent").surface
    outcomes = []
    for seed in range(16):
        rng = np.random.default_rng(seed)
        s = draw_profile(family, rng)
        for surface in ((s,) if s is not None else ()) + (bn,):
            h = draw_point(surface, rng)[2]
            outcome, msg = classify(lambda surface=surface, h=h: surface.actuation_force(h, rtol=1e-6))
            assert outcome in ("finite", "inf") or outcome.startswith("typed:"), (seed, h, outcome, msg)
            assert outcome != "inf" or h == 0.0, (seed, h, msg)  # +inf only as the h = 0 limit
            outcomes.append(outcome)
    assert "finite" in outcomes and "typed:DeformationError" in outcomes  # h = h_max is drawn


def test_cli_energy_prints_the_force(readme: gs.GoursatSurface, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["energy", "--h", "0.0", "0.2", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    quick = gs.GoursatSurface(**dict(README, U3="0.3*u"))  # the quickstart scene's surface
    assert [r["dE_dh"] for r in rows] == [0.0, quick.actuation_force(0.2)]


# ------------------------------------------------------------------- mpmath
def _exact_function(s: gs.GoursatSurface, family: str) -> Callable[..., list]:
    """``family``'s outputs on piece 0 as an mpmath function of (u, v, h, eps), every number exact.

    The jets are evaluated from their own expressions, every number an exact rational (the
    float's value), and passed to the family's expressions in the jets, as the kernels do.
    Floats (parameter values, the 0.3 of U3) would be multiplied out in float precision by
    SymPy, in different ways in different terms: the expressions would then disagree with
    their own derivative at 1e-16.  (Substituting the jets into the expressions instead
    gives the same function, but SymPy takes ~4 s a family to rebuild the trees.)
    """
    import sympy as sp

    from goursat_sym.codegen.fragments import jet_definitions
    from goursat_sym.symbolic.expressions import family_expressions
    from goursat_sym.symbolic.symbols import eps, h, u, v

    def exact(e: sp.Expr) -> sp.Expr:
        e = e.xreplace({sp.Symbol(n, real=True): sp.Rational(x) for n, x in s.params.items()})
        return e.xreplace({f: sp.Rational(f) for f in e.atoms(sp.Float)})

    piece = s.pieces[0]
    jets = {j: exact(e) for j, e in jet_definitions((piece.U1, piece.U2, piece.U3), s.V1, s.V2).items()}
    outputs = family_expressions(family, u3_zero=False)
    assert {x for e in outputs for x in e.free_symbols} <= {*jets, h, eps}
    jet_values = sp.lambdify((u, v), list(jets.values()), modules="mpmath")
    values = sp.lambdify((*jets, h, eps), outputs, modules="mpmath")
    return lambda uu, vv, hh, ee: values(*jet_values(uu, vv), hh, ee)


@pytest.mark.slow
@pytest.mark.parametrize("point", [(0.37, 0.41, 0.23, 1.0), (0.91, -0.83, 1e-3, -1.0)])
def test_kernels_against_40_digit_mpmath(point: tuple[float, ...]) -> None:
    """bending_dh / normal_dh at (u, v, h, eps) against mpmath on the SymPy expressions, those against mp.diff."""
    import mpmath as mp

    s = _scaled()
    mp.mp.dps = 40
    P = [mp.mpf(x) for x in point]
    args = [np.array([x]) for x in point]
    for family, base in (("bending_dh", "bending"), ("normal_dh", "normal")):
        exact = _exact_function(s, family)(*P)
        plain = _exact_function(s, base)
        at: dict[mp.mpf, list[mp.mpf]] = {}  # every output at each of mp.diff's nodes, evaluated once

        def outputs(x: mp.mpf, at: dict = at, plain: Callable[..., list] = plain) -> list[mp.mpf]:
            if x not in at:
                at[x] = plain(P[0], P[1], x, P[3])
            return at[x]

        for k, ref in enumerate(exact):  # the chain rule of expressions.py is the derivative
            num = mp.diff(lambda x, k=k, outputs=outputs: outputs(x)[k], P[2])
            assert abs(ref - num) <= mp.mpf(10) ** -30 * abs(ref)
        got = s.kernels(family, s.param_values, *args, pid=np.zeros(1, dtype=np.int64))[0]
        for g, ref in zip(got, exact):
            assert abs(g - float(ref)) <= 1e-12 * abs(float(ref))


# ------------------------------------------------------------------- generated on first use
_FIRST_USE = textwrap.dedent("""
    import json, sys
    from pathlib import Path
    import goursat_sym as gs
    s = gs.GoursatSurface(U1="2.25 + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)", u_range=(0, 2),
                          v_range=(-1, 1), folds=(1.0,))
    fams = lambda: sorted(p.stem for p in Path(s.kernels.module.__file__).parent.glob("*_families/*.py"))
    s.total_energy(0.1)
    before = fams()
    s.actuation_force(0.1)
    print(json.dumps([before, fams()]))
""")


@pytest.mark.slow
def test_gradient_families_are_generated_only_when_a_force_is_asked(tmp_path: Path) -> None:
    env = dict(os.environ, GOURSAT_SYM_CACHE=str(tmp_path))
    res = subprocess.run([sys.executable, "-c", _FIRST_USE], capture_output=True, text=True, env=env, timeout=600)
    assert res.returncode == 0, res.stderr[-2000:]
    before, after = json.loads(res.stdout.splitlines()[-1])
    assert "bending" in before and "normal_delta" in before
    assert "bending_dh" not in before and "normal_dh" not in before
    # bending_dh and normal_dh come from the shared jet kernels: the surface generates only its jets
    assert set(after) - set(before) == {"jets_u", "jets_v"}
    main_text = next(tmp_path.glob("surface_*.py")).read_text(encoding="utf-8")
    assert "def bending_dh" not in main_text and "def _bending_dh_" not in main_text


_ORDER = textwrap.dedent("""
    import dataclasses, hashlib, sys, sympy as sp
    from goursat_sym.codegen import ExpressionSet
    from goursat_sym.codegen.emit import module_source
    from goursat_sym.symbolic.symbols import u, v
    a = sp.Symbol("a", real=True)
    es = ExpressionSet(pieces=((a + sp.cos(u), sp.sin(u), u / 7),), V1=sp.cos(v) + 3, V2=2 * sp.sin(v),
                       params=("a",), name="order")
    texts = {f: module_source(dataclasses.replace(es, families=(f,))) for f in sys.argv[1].split(",")}
    print(hashlib.sha256("".join(texts[f] for f in ("bending_dh", "normal_dh")).encode()).hexdigest())
""")


@pytest.mark.slow
def test_gradient_kernel_text_does_not_depend_on_what_was_derived_first() -> None:
    outs = [
        subprocess.run(
            [sys.executable, "-c", _ORDER, order], capture_output=True, text=True, check=True, timeout=600
        ).stdout
        for order in ("bending_dh,normal_dh", "curvature,bending,normal_delta,normal,normal_dh,bending_dh")
    ]
    assert outs[0] == outs[1] and len(outs[0].strip()) == 64
