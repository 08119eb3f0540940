"""The design of any family on its exact gradients: user surfaces, their h_max, scenes and the CLI.

Every optimum is checked apart from the optimiser: a root of the plain actuation force (``brentq``), the
Lagrange condition from Richardson central differences of the plain energies on ``with_params`` surfaces,
h_max in closed form or from mpmath.  The banana's problems and studies are tests/test_design_banana.py.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import mpmath as mp
import numpy as np
import pytest
from scipy.optimize import brentq

import goursat_sym as gs
from goursat_sym.app import scene as sc
from goursat_sym.app.cli import main
from goursat_sym.app.design import Constraint, DesignProblem, Expr, Objective, Variable, solve
from goursat_sym.errors import DesignError, SceneError
from goursat_sym.model.families import family_of
from goursat_sym.runtime.meridian import h_max_gradient

#: The README surface (no params: h is its only design variable).
README = dict(
    U1="2 + cos(u)", U2="sin(u)", U3="0.3*u", V1="cos(v)", V2="2*sin(v)", u_range=(0, 2), v_range=(-1, 1), folds=(1.0,)
)
#: Two parameters in the profile (w = b (a cos u + 1) > 0 on [0, 1.5]: no zero of w, whatever a, b > 0).
TWO = dict(
    U1="a + cos(u)",
    U2="b*sin(u)",
    V1="cos(v)",
    V2="2*sin(v)",
    u_range=(0, 1.5),
    v_range=(-1, 1),
    folds=(1.0,),
    params={"a": 2.0, "b": 1.0},
)
#: Two parameters in the meridian: h_max = (a cos 1 + b)^2 / sin^2 1, V2'^2 / V1'^2 smallest at both ends.
MERIDIAN = dict(
    U1="2 + cos(u)",
    U2="sin(u)",
    V1="cos(v)",
    V2="a*sin(v) + b*v",
    u_range=(0, 1.5),
    v_range=(-1, 1),
    folds=(1.0,),
    params={"a": 2.0, "b": 0.2},
)


@pytest.fixture(scope="module")
def readme() -> gs.GoursatSurface:
    return gs.GoursatSurface(**README)


def _richardson(fn, x: float, t: float) -> float:
    """d fn / dx at x: central differences at t and t/2, Richardson-extrapolated."""
    d1 = (fn(x + t) - fn(x - t)) / (2 * t)
    d2 = (fn(x + t / 2) - fn(x - t / 2)) / t
    return (4 * d2 - d1) / 3


# --------------------------------------------------------------------------- the README surface: h alone
def test_readme_surface_energy_minimum_is_where_the_force_vanishes(readme: gs.GoursatSurface) -> None:
    """The README's equilibrium: min E(h) over h in [1.0, 1.5] is h* = 1.2516134552, the root of dE/dh."""
    p = DesignProblem(
        family=readme, h=Variable("h", 1.0, 1.5), objective=Objective(Expr.parse("energy")), gradient_tol=1e-10
    )
    assert p.variable_names == ("h",) and p.h == 1.25 and p.coordinates == ("h",)  # h starts mid-bounds
    r = solve(p)
    assert r.status == "optimal" and r.criterion == "gradient_tol", r.table()
    assert r.projected_gradient_scaled <= 1e-10 and r.active_bounds() == {} and r.feasibility == ("h_max",)
    # independent: a root of the plain force at rtol 1e-12 (|dF/dh| ~ 1 there, so h to ~|F|)
    h_ref = brentq(lambda h: float(readme.actuation_force(h, rtol=1e-12)), 1.0, 1.5, xtol=1e-14)
    assert abs(r.x["h"] - h_ref) <= 1e-8 and abs(h_ref - 1.2516134552) <= 1e-10
    assert r.objective == pytest.approx(float(readme.total_energy(h_ref, rtol=1e-12)), rel=1e-10)


def test_h_may_be_a_number_with_a_variable_or_a_start_value(readme: gs.GoursatSurface) -> None:
    a = DesignProblem(family=readme, h=1.3, variables=(Variable("h", 1.0, 1.5),), objective=Objective(Expr("energy")))
    b = DesignProblem(family=readme, start={"h": 1.3}, h=Variable("h", 1.0, 1.5), objective=Objective(Expr("total")))
    assert a.x0 == b.x0 == (1.3,) and a.fixed == b.fixed == {}
    with pytest.raises(DesignError, match="expected 0 <= h < h_max") as info:
        DesignProblem(family=readme, h=1.7, objective=Objective(Expr("energy")), variables=(Variable("h", 1.0, 2.0),))
    assert info.value.key == "h"


def test_a_surface_without_params_frees_h_alone_and_has_its_own_quantities(readme: gs.GoursatSurface) -> None:
    with pytest.raises(DesignError, match=r"expected one of \['h'\]") as info:
        DesignProblem(family=readme, h=0.3, variables=(Variable("c", 0.1, 1.0),), objective=Objective(Expr("energy")))
    assert info.value.key == "variables"
    with pytest.raises(DesignError, match="without") as info:  # the force has no gradient: not an objective
        DesignProblem(family=readme, h=Variable("h", 0.1, 1.0), objective=Objective(Expr("force")))
    assert info.value.key == "quantity"


# --------------------------------------------------------------------------- two parameters, one equality
@pytest.mark.slow
def test_two_parameters_with_an_equality_is_a_kkt_point_and_a_lagrange_point() -> None:
    """min E_total(a, b) at h = 0.3 with the fold energy at its start value: an inner optimum on the constraint."""
    s = gs.GoursatSurface(**TWO)
    h = 0.3
    p = DesignProblem(
        family=s,
        h=h,
        variables=(Variable("a", 1.0, 3.0), Variable("b", 0.5, 1.5)),
        objective=Objective(Expr.parse("energy")),
        constraints=(Constraint(Expr.parse("fold")),),
    )
    r = solve(p)
    assert r.status == "optimal" and r.criterion == "gradient_tol", r.table()
    assert r.residual <= p.constraint_tol and r.projected_gradient_scaled <= p.gradient_tol
    assert r.active_bounds() == {} and r.feasibility == ()  # h_max does not move with a, b (the profile's)
    a, b = r.x["a"], r.x["b"]
    assert abs(a - 2.0) > 0.1  # it moved
    # the plain API: the fold energy holds, the total energy fell
    F0 = float(s.fold_energy(h, rtol=1e-12))
    assert abs(float(s.with_params(a=a, b=b).fold_energy(h, rtol=1e-12)) / F0 - 1.0) <= 1e-9
    assert float(s.with_params(a=a, b=b).total_energy(h, rtol=1e-12)) < float(s.total_energy(h, rtol=1e-12))

    def at(kind: str, **x: float) -> float:
        return float(getattr(s.with_params(**{"a": a, "b": b, **x}), f"{kind}_energy")(h, rtol=1e-13))

    # Lagrange: grad E parallel to grad F, both from Richardson differences of the plain energies (no kernel gradient)
    gE = np.array([_richardson(lambda t: at("total", a=t), a, 2e-3), _richardson(lambda t: at("total", b=t), b, 2e-3)])
    gF = np.array([_richardson(lambda t: at("fold", a=t), a, 2e-3), _richardson(lambda t: at("fold", b=t), b, 2e-3)])
    sine = abs(gE[0] * gF[1] - gE[1] * gF[0]) / (np.linalg.norm(gE) * np.linalg.norm(gF))
    assert sine <= 1e-9, (gE, gF)  # 1.3e-12 here
    lam = float(gE @ gF / (gF @ gF))  # grad E = lam grad F; the KKT row is (F - F0) / |F0|
    assert r.solution.kkt.multipliers_eq[0] == pytest.approx(lam * abs(F0), rel=1e-6)


# --------------------------------------------------------------------------- h_max moving with the parameters
@pytest.mark.slow
def test_h_max_gradient_in_the_meridian_parameters_is_the_closed_form() -> None:
    s = gs.GoursatSurface(**MERIDIAN)
    fam = family_of(s)
    c1, s1 = math.cos(1.0), math.sin(1.0)
    for a, b in ((2.0, 0.2), (1.7, 0.45)):
        m = fam.build({"a": a, "b": b})
        hm, dh, d = fam.gradient(m, "h_max", None)
        k = a * c1 + b
        assert hm == pytest.approx(k * k / s1**2, rel=1e-13) and dh == 0.0
        assert d["a"] == pytest.approx(2 * c1 * k / s1**2, rel=1e-11)
        assert d["b"] == pytest.approx(2 * k / s1**2, rel=1e-11)


@pytest.mark.slow
def test_h_max_gradient_at_an_inner_minimiser_is_mpmath_s() -> None:
    """V2'^2 / V1'^2 = (1 + b v)^2 / (a cos v)^2 is smallest inside v_range: the envelope derivative at v*."""
    s = gs.GoursatSurface(
        U1="2 + cos(u)",
        U2="sin(u)",
        V1="2 + a*sin(v)",
        V2="v + b*v**2/2",
        u_range=(0, 1),
        v_range=(-1, 1),
        params={"a": 1.0, "b": 0.3},
    )
    c = s.compiled
    hm, v_star, g = h_max_gradient(c.kernels, c.param_values, c.v_range)
    mp.mp.dps = 30
    a, b = mp.mpf(1), mp.mpf("0.3")
    ratio = lambda v: (1 + b * v) ** 2 / (a * mp.cos(v)) ** 2  # noqa: E731
    v = mp.findroot(lambda t: mp.diff(ratio, t), -0.3)
    assert abs(v_star - float(v)) < 1e-11 and hm == pytest.approx(float(ratio(v)), rel=1e-14)
    assert g[0] == pytest.approx(float(-2 * (1 + b * v) ** 2 / (a**3 * mp.cos(v) ** 2)), rel=1e-10)  # d/da
    assert g[1] == pytest.approx(float(2 * v * (1 + b * v) / (a * mp.cos(v)) ** 2), rel=1e-10)  # d/db


@pytest.mark.slow
def test_the_h_max_row_moves_with_the_meridian_parameters() -> None:
    """max E_fold over h, a, b: h at its upper bound 1.6, a at its lower bound, and b where the row
    h <= (1 - margin) h_max(a, b) holds with equality, b = sin 1 sqrt(h / (1 - margin)) - a cos 1."""
    s = gs.GoursatSurface(**MERIDIAN)
    p = DesignProblem(
        family=s,
        start={"h": 0.5},
        h=Variable("h", 0.1, 1.6),
        variables=(Variable("a", 1.5, 2.5), Variable("b", 0.0, 0.5)),
        objective=Objective(Expr.parse("fold"), "maximize"),
    )
    r = solve(p)
    assert r.status == "optimal", r.table()
    assert r.feasibility == ("h_max",) and r.solution.kkt.active_ineq == (0,)
    assert r.solution.kkt.multipliers_ineq[0] > 0  # the row holds the optimum
    assert r.active_bounds() == {"a": "lower", "h": "upper"}
    a, b, h = r.x["a"], r.x["b"], r.x["h"]  # on their bounds to the KKT check's active_tol (1e-8 of the widths)
    assert abs(a - 1.5) <= 1e-8 and abs(h - 1.6) <= 1e-8 * 1.5
    assert abs(b - (math.sin(1.0) * math.sqrt(h / (1 - p.margin)) - a * math.cos(1.0))) <= 1e-10
    assert s.with_params(a=a, b=b).h_max * (1 - p.margin) == pytest.approx(h, rel=1e-10)  # the plain API


# --------------------------------------------------------------------------- scenes and the command line
SCENE = """[scene]
name = "two"
[surface]
U1 = "a + cos(u)"
U2 = "b*sin(u)"
V1 = "cos(v)"
V2 = "2*sin(v)"
u_range = [0.0, 1.5]
v_range = [-1.0, 1.0]
folds = [1.0]
params = {a = 2.0, b = 1.0}
[design]
variables = ["a", "b"]
h = 0.3
minimize = "energy"
constraints = [{quantity = "fold", equals = "start"}]
[design.bounds]
a = [1.0, 3.0]
b = [0.5, 1.5]
"""


def test_a_surface_scene_states_the_problem() -> None:
    p = sc.parse_scene(SCENE).design
    assert p is not None and p.variable_names == ("a", "b") and p.fixed == {"h": 0.3}
    assert p.start == {"a": 2.0, "b": 1.0} and str(p.constraints[0]) == "fold == start"
    with pytest.raises(SceneError, match="did you mean 'a'") as info:
        sc.parse_scene(SCENE.replace('["a", "b"]', '["aa", "b"]').replace("a = [1.0", "aa = [1.0"))
    assert info.value.key == "design.variables[0]"
    with pytest.raises(SceneError) as info:  # a start outside the family's bounds names the scene's key
        sc.parse_scene(SCENE.replace("a = [1.0, 3.0]", "a = [2.5, 3.0]"))
    assert info.value.key == "design.bounds.a"


@pytest.mark.slow
def test_optimize_a_surface_scene_gives_the_api_s_optimum(tmp_path: Path) -> None:
    path = tmp_path / "two.toml"
    path.write_text(SCENE, encoding="utf-8")
    assert main(["optimize", str(path), "--out", str(tmp_path / "out")]) == 0
    data = json.loads((tmp_path / "out" / "design.json").read_text(encoding="utf-8"))
    assert data["status"] == "optimal" and data["family"] == "surface" and data["kkt"]["residual"] <= 1e-10
    r = solve(sc.parse_scene(SCENE).design_problem())
    assert data["x"]["a"] == pytest.approx(r.x["a"], abs=1e-12) and data["x"]["b"] == pytest.approx(r.x["b"], abs=1e-12)


def test_the_builtin_equilibrium_scene_is_the_readme_problem() -> None:
    p = sc.builtin_scene("equilibrium").design_problem()
    assert p.variable_names == ("h",) and p.h == 1.25 and str(p.objective) == "minimize energy"
    assert [(v.lower, v.upper) for v in p.variables] == [(1.0, 1.5)] and p.gradient_tol == 1e-10
