"""Exact parameter gradients of the energies: ``total_energy(h, grad=True)`` and its parts.

Checked against independent computations: Richardson-extrapolated central differences of the
plain energies at rtol 1e-12 (surfaces rebuilt at the perturbed parameters, so every moving
junction, fold, zero of w and v end moves as it does for a user), mpmath's 30-digit numerical
derivative of the SymPy densities at one point, and typed errors where no gradient exists.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import goursat_sym as gs
from goursat_sym.errors import DeformationError, DivergenceWarning, GradientError, RestShapeWarning, TopologyError
from goursat_sym.model.families.banana import Banana
from goursat_sym.model.families.banana_motion import VARIABLES, junction_derivatives

#: Two parameters; w = a cos u + b^2... has a zero inside u_range, where the rest section is reflected
#: (no fold there: the density jumps, the zero moves with a), and a fold at u = 1 that stays put.
TWO = dict(U1="a + cos(u)", U2="b*sin(u)", V1="cos(v)", V2="2*sin(v)", u_range=(0, 3), v_range=(-1, 1))
P0 = {"a": 2.0, "b": 1.0}
BANANA = dict(R1=1.0, alpha1=0.7752, alpha2=0.5, b=1.0, c=10.0, d=10.0, v0=0.94)


def _richardson(f, x0: float, d: float) -> float:
    """(4 D(d) - D(2d)) / 3 of central differences D: error O(d^4)."""
    c1 = (f(x0 + d) - f(x0 - d)) / (2 * d)
    c2 = (f(x0 + 2 * d) - f(x0 - 2 * d)) / (4 * d)
    return (4 * c1 - c2) / 3


def _two(folds, **p) -> gs.GoursatSurface:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RestShapeWarning)  # the reflected rest section is the point of the case
        return gs.GoursatSurface(**TWO, folds=folds, params={**P0, **p})


@pytest.mark.parametrize("folds", [(1.0,), "tangent"], ids=["fixed-fold", "tangent-fold"])
def test_user_surface_gradients_match_richardson_differences(folds) -> None:
    s = _two(folds)
    h = 0.2
    for kind in ("bending", "fold", "total"):
        E, dE_dh, g = getattr(s, f"{kind}_energy")(h, grad=True, rtol=1e-11)
        assert E == pytest.approx(getattr(s, f"{kind}_energy")(h, rtol=1e-11), rel=1e-10)
        assert dE_dh == pytest.approx(
            {"bending": s.bending_force, "fold": s.fold_force, "total": s.actuation_force}[kind](h, rtol=1e-11),
            rel=1e-9,
        )
        scale = max(abs(x) for x in g.values())
        for name in P0:
            fd = _richardson(
                lambda x, name=name, kind=kind: getattr(_two(folds, **{name: x}), f"{kind}_energy")(h, rtol=1e-13),
                P0[name],
                1e-4,
            )
            assert abs(g[name] - fd) <= 1e-8 * scale, (kind, name, g[name], fd)


def test_koiter_model_gradient_matches_differences() -> None:
    s = _two((1.0,))
    _, _, g = s.bending_energy(0.3, grad=True, model="koiter", nu=0.25, rtol=1e-11)
    for name in P0:
        fd = _richardson(
            lambda x, name=name: _two((1.0,), **{name: x}).bending_energy(0.3, model="koiter", nu=0.25, rtol=1e-13),
            P0[name],
            1e-4,
        )
        assert abs(g[name] - fd) <= 1e-8 * max(abs(x) for x in g.values())


def test_arrays_of_h_and_h_zero() -> None:
    s = _two((1.0,))
    with pytest.warns(DivergenceWarning, match="h\\^\\(-1/2\\)"):  # a zero of w: E ~ sqrt(h), dE/dh = inf at 0
        E, dh, g = s.total_energy([0.0, 0.1, 0.2], grad=True, wrt=["b"])
    assert E.shape == dh.shape == g["b"].shape == (3,) and list(g) == ["b"]
    assert g["b"][0] == 0.0 and E[0] == 0.0 and dh[0] == math.inf  # E = 0 at h = 0 for every b
    one = s.total_energy(0.2, grad=True)
    assert g["b"][2] == pytest.approx(one[2]["b"], rel=1e-7)  # rtol 1e-8: another mesh for one component


def test_one_point_of_the_sensitivity_kernels_against_30_digit_mpmath() -> None:
    """bending_dp and fold_dp at one point against mp.diff of the SymPy densities in the parameter."""
    import mpmath as mp
    import sympy as sp

    from goursat_sym.codegen.fragments import jet_definitions
    from goursat_sym.symbolic.expressions import family_expressions
    from goursat_sym.symbolic.symbols import eps, h, u, v

    s = gs.GoursatSurface(
        U1="a*(2 + cos(u))",
        U2="a*sin(u)",
        U3="c*u/3",
        V1="cos(v)",
        V2="a*2*sin(v)",
        u_range=(0.0, 2.0),
        v_range=(-1.0, 1.0),
        folds=(1.0,),
        params={"a": 1.25, "c": 0.75},
    )
    mp.mp.dps = 34
    point = (mp.mpf("0.37"), mp.mpf("0.41"), mp.mpf("0.23"), mp.mpf(-1))
    piece = s.pieces[0]
    jets = jet_definitions((piece.U1, piece.U2, piece.U3), s.V1, s.V2)
    syms = [sp.Symbol(n, real=True) for n in ("a", "c")]
    args = [np.array([float(x)]) for x in point]
    jet_values = sp.lambdify((u, v, *syms), list(jets.values()), modules="mpmath")
    fns: dict = {}  # base -> its lambdified outputs (bending serves two families)
    at: dict[tuple[str, int, mp.mpf], list[mp.mpf]] = {}  # every output at each of mp.diff's nodes, once

    def outputs(base: str, j: int, x: mp.mpf) -> list[mp.mpf]:
        if (base, j, x) not in at:
            vv = [mp.mpf("1.25"), mp.mpf("0.75")]
            vv[j] = x
            at[base, j, x] = fns[base](*point, *vv)
        return at[base, j, x]

    for family, base in (("bending_dp", "bending"), ("koiter_dp", "bending"), ("fold_dp", "fold")):
        if base not in fns:  # the jets evaluated from their expressions, then the densities in the jets
            exprs = family_expressions(base, u3_zero=False)
            in_jets = sp.lambdify((*jets, h, eps), exprs, modules="mpmath")
            fns[base] = lambda uu, vv, hh, ee, *pv, f=in_jets: f(*jet_values(uu, vv, *pv), hh, ee)
        got = s.kernels(family, s.param_values, *args, pid=np.zeros(1, dtype=np.int64))[0]
        names = s.kernels.outputs(family)
        outs = s.kernels.outputs(base)
        for j, p in enumerate(("a", "c")):
            vals = [mp.mpf("1.25"), mp.mpf("0.75")]
            for k, o in enumerate(outs):
                if f"{o}__{p}" not in names:
                    continue

                ref = mp.diff(lambda x, k=k, j=j, base=base: outputs(base, j, x)[k], vals[j])
                g = got[names.index(f"{o}__{p}")]
                assert abs(g - float(ref)) <= 1e-12 * max(abs(float(ref)), 1e-3), (family, o, p, g, ref)


# ---------------------------------------------------------------------- banana
@pytest.mark.parametrize("R1,a1,a2", [(1.0, 0.7752, 0.5), (1.3, 0.6, 0.41)])
def test_banana_junction_derivatives_match_differences(R1, a1, a2) -> None:
    from goursat_sym.model.families.banana import junctions

    jd = junction_derivatives(R1, a1, a2)
    for k, x0 in enumerate((R1, a1, a2)):

        def f(x, k=k):
            args = [R1, a1, a2]
            args[k] = x
            return np.array(junctions(*args))

        fd = (4 * (f(x0 + 1e-5) - f(x0 - 1e-5)) / 2e-5 - (f(x0 + 2e-5) - f(x0 - 2e-5)) / 4e-5) / 3
        np.testing.assert_allclose(jd[k], fd, rtol=1e-8, atol=1e-9)


def _banana_fd(fold, name: str, h: float, step: float = 1e-4) -> float:
    d = step * max(1.0, abs(BANANA[name]))
    return _richardson(lambda x: Banana(**{**BANANA, name: x}, fold=fold).total_energy(h, rtol=1e-13), BANANA[name], d)


@pytest.mark.slow
@pytest.mark.parametrize("fold", ["tangent", "jun1", "jun2", "none", 1.2])
def test_banana_total_energy_gradient_matches_richardson_differences(fold) -> None:
    """Every variable, the junction-moving R1, alpha1, alpha2, the closing point and v0 included."""
    sh = Banana(**BANANA, fold=fold)
    h = 0.1
    E, dE_dh, g = sh.total_energy(h, grad=True, rtol=1e-11)
    assert tuple(g) == VARIABLES
    assert E == pytest.approx(sh.total_energy(h, rtol=1e-11), rel=1e-10)
    scale = max(abs(x) for x in g.values())
    for name in VARIABLES:
        fd = _banana_fd(fold, name, h)
        assert abs(g[name] - fd) <= 1e-8 * scale, (fold, name, g[name], fd)


@pytest.mark.slow
@pytest.mark.parametrize("where", ["small", "near-h_max"])
def test_banana_gradient_at_the_extremes(where) -> None:
    """h = 1e-6 (the sub-layer of width h at the tangent fold: one-sided limits there) and h = 0.999 h_max
    (the density steep at the v ends; the differences need small steps: E is strongly curved in v0 there)."""
    sh = Banana(**BANANA, fold="tangent")
    h, step, rtol = (1e-6, 1e-7, 1e-9) if where == "small" else (0.999 * sh.h_max, 1e-6, 1e-12)
    _, _, g = sh.total_energy(h, grad=True, rtol=rtol)
    scale = max(abs(x) for x in g.values())
    for name in ("alpha1", "alpha2", "v0", "c"):
        fd = _banana_fd("tangent", name, h, step)
        assert abs(g[name] - fd) <= 1e-6 * scale, (where, name, g[name], fd)


def test_banana_gradient_one_variable_quick() -> None:
    """The inner loop's check: d/d alpha2 (moves u_jun,2 and u_cl0) with the tangent fold."""
    sh = Banana(**BANANA, fold="tangent")
    _, _, g = sh.total_energy(0.1, grad=True, wrt="alpha2", rtol=1e-10)
    assert list(g) == ["alpha2"]
    assert abs(g["alpha2"] - _banana_fd("tangent", "alpha2", 0.1)) <= 1e-7 * abs(g["alpha2"])


# ---------------------------------------------------------------------- errors
def test_gradient_at_h_max_is_refused() -> None:
    sh = Banana(**BANANA, fold="tangent")
    with pytest.raises(DeformationError, match="h < h_max"):
        sh.total_energy(sh.h_max, grad=True)


def test_gradient_for_a_parameter_that_is_not_free() -> None:
    with pytest.raises(GradientError, match="not free: 'u0'"):
        _two((1.0,)).total_energy(0.1, grad=True, wrt=["a", "u0"])
    with pytest.raises(GradientError, match="free parameters"):
        Banana(**BANANA).total_energy(0.1, grad=True, wrt="nu")
    with pytest.raises(GradientError, match="return_error=False"):
        _two((1.0,)).total_energy(0.1, grad=True, return_error=True)


def test_gradient_where_the_topology_changes() -> None:
    """A zero of w on a junction that it leaves as a changes; the banana's middle arc at alpha1 = alpha2."""
    z = 2 * math.pi / 3  # w = a cos u + 1 = 0 at a = 2
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = gs.GoursatSurface(
            pieces=[
                gs.Piece(U1="a + cos(u)", U2="sin(u)", u_range=(0, z)),
                gs.Piece(U1="a + cos(u)", U2="sin(u)", u_range=(z, 3.0)),
            ],
            V1="cos(v)",
            V2="2*sin(v)",
            v_range=(-1, 1),
            params={"a": 2.0},
        )
    with pytest.raises(TopologyError, match="leaves it"):
        s.total_energy(0.1, grad=True)
    end = gs.GoursatSurface(
        U1="a + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)", u_range=(0, z), v_range=(-1, 1), params={"a": 2.0}
    )  # the zero enters u_range as a grows
    with pytest.raises(TopologyError, match="the end of u_range"):
        end.total_energy(0.1, grad=True)
    with pytest.raises(TopologyError, match="alpha2 < alpha1"):
        Banana(**{**BANANA, "alpha2": BANANA["alpha1"]}).total_energy(0.1, grad=True)
