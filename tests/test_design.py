"""The design solver on problems with known optima: toy NLPs (closed forms), the KKT check, and a stand-in shell.

Nothing here needs the banana's gradient kernels: the generic minimisation and the KKT
check are tested on quadratics, and the problem -> NLP wiring (signs, ratios, relative
constraints, the feasibility rows, the cache) on :func:`design_stub.stub_family`, whose
optima are solved independently (closed forms, ``scipy.optimize.brentq`` on the
derivative of the reduced 1-D problem).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from design_stub import StubFamily, stub_family
from scipy.optimize import brentq

from goursat_sym.app.design import (
    NLP,
    PAPER_SHELL,
    Constraint,
    DesignProblem,
    Expr,
    Objective,
    Variable,
    evaluate,
    kkt_check,
    minimise,
    solve,
)
from goursat_sym.app.design.nlp import _restore
from goursat_sym.errors import DesignError
from goursat_sym.model.families import Options

METHODS = ("SLSQP", "trust-constr")


# --------------------------------------------------------------------------- toy NLPs
def _quadratic(seed: int = 1, n: int = 4, m: int = 2) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    R = rng.normal(size=(n, n))
    return R @ R.T + n * np.eye(n), rng.normal(size=n), rng.normal(size=(m, n)), rng.normal(size=m)


@pytest.mark.parametrize("method", METHODS)
def test_quadratic_with_linear_equalities_matches_the_kkt_system(method: str) -> None:
    Q, b, A, c = _quadratic()
    n, m = b.size, c.size
    K = np.block([[Q, A.T], [A, np.zeros((m, m))]])
    sol = np.linalg.solve(K, np.concatenate([b, c]))  # Q x + A^T y = b, A x = c: grad f = Q x - b = -A^T y
    nlp = NLP(
        fun=lambda x: 0.5 * x @ Q @ x - b @ x,
        grad=lambda x: Q @ x - b,
        x0=np.zeros(n),
        lower=np.full(n, -10.0),
        upper=np.full(n, 10.0),
        eq=lambda x: A @ x - c,
        eq_jac=lambda x: A,
    )
    res = minimise(nlp, method=method)
    tol = 1e-10 if method == "SLSQP" else 1e-7
    assert np.max(np.abs(res.x - sol[:n])) < tol
    assert res.kkt.residual < 1e-12 and res.kkt.projected_gradient < 10 * tol
    np.testing.assert_allclose(res.kkt.multipliers_eq, -sol[n:], atol=10 * tol)
    assert res.multipliers is not None
    np.testing.assert_allclose(res.multipliers[:m], -sol[n:], atol=1e-5)
    assert res.nfev <= res.solver_nfev + 2 and res.ngev <= res.solver_njev + 2  # the memo: once per point


@pytest.mark.parametrize("method", METHODS)
def test_bound_active_optimum_has_zero_projected_gradient(method: str) -> None:
    def f(x: np.ndarray) -> float:
        return (x[0] - 2) ** 2 + (x[1] - 3) ** 2

    def g(x: np.ndarray) -> np.ndarray:
        return np.array([2 * (x[0] - 2), 2 * (x[1] - 3)])

    res = minimise(NLP(f, g, np.array([0.5, 0.5]), np.zeros(2), np.array([1.0, 5.0])), method=method)
    assert res.x[0] == 1.0 and abs(res.x[1] - 3.0) < (1e-10 if method == "SLSQP" else 1e-6)
    assert res.kkt.active_upper == (0,) and res.kkt.active_lower == ()
    tol = 1e-9 if method == "SLSQP" else 1e-5
    assert abs(res.kkt.multipliers_upper[0] - 2.0) < tol and res.kkt.multipliers_lower[0] == 0.0  # -df/dx at x = 1
    assert np.linalg.norm(res.grad) > 1.9  # the raw gradient is not small: the bound holds it
    assert res.kkt.projected_gradient < (1e-9 if method == "SLSQP" else 1e-6)


def test_active_inequality_multiplier_is_the_closed_form() -> None:
    # min x^2 + y^2 s.t. x + y >= 1: x = y = 1/2, grad f = (1, 1) = mu (1, 1), mu = 1
    res = minimise(
        NLP(
            lambda x: float(x @ x),
            lambda x: 2 * x,
            np.array([2.0, 0.0]),
            np.full(2, -5.0),
            np.full(2, 5.0),
            ineq=lambda x: np.array([x[0] + x[1] - 1.0]),
            ineq_jac=lambda x: np.ones((1, 2)),
        )
    )
    np.testing.assert_allclose(res.x, [0.5, 0.5], atol=1e-10)
    assert res.kkt.active_ineq == (0,) and abs(res.kkt.multipliers_ineq[0] - 1.0) < 1e-9
    assert res.kkt.projected_gradient < 1e-9


def test_kkt_check_flags_points_that_are_not_optimal() -> None:
    lo, hi = np.array([0.0]), np.array([5.0])
    # free interior point: the whole gradient counts
    assert kkt_check(np.array([-2.0]), np.array([1.0]), lo, hi).projected_gradient == pytest.approx(2.0)
    # at the lower bound with the gradient pushing inward (descent leaves the bound): still counts
    rep = kkt_check(np.array([-4.0]), np.array([0.0]), lo, hi)
    assert rep.projected_gradient == pytest.approx(4.0) and rep.active_lower == (0,)
    # at the lower bound with the gradient pushing outward: held by the bound
    assert kkt_check(np.array([4.0]), np.array([0.0]), lo, hi).projected_gradient == pytest.approx(0.0, abs=1e-15)
    # an inequality with a negative multiplier is not a KKT point: mu >= 0 is enforced
    rep = kkt_check(
        np.array([-1.0, -1.0]),
        np.array([0.5, 0.5]),
        np.full(2, -5.0),
        np.full(2, 5.0),
        c_ineq=np.array([0.0]),
        J_ineq=np.array([[1.0, 1.0]]),
    )
    assert rep.projected_gradient == pytest.approx(math.sqrt(2.0)) and rep.multipliers_ineq[0] == 0.0
    # violated constraints and bounds are the residual
    rep = kkt_check(np.zeros(1), np.array([5.5]), lo, hi, c_eq=np.array([1e-3]), c_ineq=np.array([-0.25]))
    assert rep.residual == pytest.approx(0.5)


# --------------------------------------------------------------------------- noisy values, exact gradients
_D = np.array([1.0, 3.0, 0.5, 2.0])
_A = np.array([2.0, 1.0, -1.0, 0.5])


def _sphere_nlp(noise: float) -> NLP:
    """min sum D (x - a)^2 on |x| = 1: values with a deterministic noise of ``noise`` (an energy known to an
    rtol), gradients exact (as the energies' are, to far better than the values' noise shows in a line search)."""

    def f(x: np.ndarray) -> float:
        return float(_D @ (x - _A) ** 2) + noise * math.sin(1e7 * float(np.sum(x)))

    return NLP(
        f,
        lambda x: 2 * _D * (x - _A),
        np.array([0.5, 0.5, 0.5, 0.5]),
        np.full(4, -2.0),
        np.full(4, 2.0),
        eq=lambda x: np.array([x @ x - 1.0]),
        eq_jac=lambda x: 2 * x[None, :],
    )


def _sphere_optimum() -> np.ndarray:
    # D (x - a) = lam x: x = D a / (D - lam), |x| = 1 with lam < min D (the minimum)
    lam = brentq(lambda t: float(np.sum((_D * _A / (_D - t)) ** 2)) - 1.0, -100.0, 0.5 - 1e-9, xtol=1e-15)
    return _D * _A / (_D - lam)


def test_noisy_values_stall_the_solver_and_newton_polishing_takes_the_last_digits() -> None:
    x_star = _sphere_optimum()
    res = minimise(_sphere_nlp(1e-9), gradient_tol=1e-12)
    # SLSQP's line search cannot see below the values' noise (1e-9 here): the polish on gradients can
    assert res.kkt.projected_gradient_scaled <= 1e-12 and res.criterion == "gradient_tol"
    assert res.polish_steps >= 1 and res.kkt.residual <= 1e-14
    assert np.max(np.abs(res.x - x_star)) < 1e-11  # the closed form, to the gradient's (rounding) accuracy


def test_gradient_accuracy_sets_the_tolerance_it_can_certify() -> None:
    """A reference gradient off by a known 1e-7 (in scaled units) makes a tolerance below 10 x 1e-7 unreachable."""
    nlp = _sphere_nlp(0.0)
    off = np.array([0.0, 1e-7, 0.0, 0.0])
    width = nlp.upper - nlp.lower
    x_star = _sphere_optimum()
    f_star = float(_D @ (x_star - _A) ** 2)
    ref = NLP(
        nlp.fun,
        lambda x: nlp.grad(x) + off * f_star / width,
        nlp.x0,
        nlp.lower,
        nlp.upper,
        eq=nlp.eq,
        eq_jac=nlp.eq_jac,
    )
    res = minimise(nlp, gradient_tol=1e-9, reference=ref)
    assert res.gradient_accuracy == pytest.approx(1e-7, rel=1e-3)  # f at the first answer: close to f_star
    assert res.criterion == "gradient accuracy" and res.gradient_tol == pytest.approx(1e-6, rel=1e-3)
    assert res.kkt.projected_gradient_scaled <= res.gradient_tol
    loose = minimise(nlp, gradient_tol=1e-5, reference=ref)
    assert loose.criterion == "gradient_tol" and loose.gradient_tol == 1e-5
    exact = minimise(nlp, gradient_tol=1e-9)  # no reference: the gradients are exact to rounding
    assert exact.criterion == "gradient_tol" and exact.gradient_accuracy == 0.0


def test_a_solve_that_cannot_finish_is_not_converged() -> None:
    """Rosenbrock from (-1.2, 1) with two iterations a run: neither restarts nor Newton polishing (steps of at most
    1e-2 bound widths) reach the minimum at (1, 1), and the result says so."""

    def f(x: np.ndarray) -> float:
        return float(100 * (x[1] - x[0] ** 2) ** 2 + (1 - x[0]) ** 2)

    def g(x: np.ndarray) -> np.ndarray:
        return np.array([-400 * x[0] * (x[1] - x[0] ** 2) - 2 * (1 - x[0]), 200 * (x[1] - x[0] ** 2)])

    res = minimise(NLP(f, g, np.array([-1.2, 1.0]), np.full(2, -2.0), np.full(2, 2.0)), maxiter=2)
    assert res.kkt.projected_gradient_scaled > res.gradient_tol and np.max(np.abs(res.x - 1.0)) > 0.1


def test_newton_step_is_refused_at_a_saddle_and_at_a_vertex() -> None:
    from goursat_sym.app.design.polish import newton_kkt_step

    lo, hi = np.zeros(2), np.ones(2)
    saddle = newton_kkt_step(
        np.array([0.5, 0.5]),
        lambda x: np.array([2 * (x[0] - 0.4), -2 * (x[1] - 0.4)]),
        np.zeros((0, 2)),
        np.ones(2, bool),
        lo,
        hi,
    )
    assert saddle is None  # (x0 - .4)^2 - (x1 - .4)^2: no minimum to step to
    vertex = newton_kkt_step(np.array([0.5, 0.5]), lambda x: x, np.eye(2), np.ones(2, bool), lo, hi)
    assert vertex is None  # two active rows in two variables: no tangent space
    # one active row x0 + x1 = 1 on (x0 - .2)^2 + (x1 - .5)^2: the step along the row reaches its minimum (.35, .65)
    step, lam = newton_kkt_step(
        np.array([0.5, 0.5]), lambda x: 2 * (x - [0.2, 0.5]), np.ones((1, 2)), np.ones(2, bool), lo, hi, max_step=1.0
    )
    np.testing.assert_allclose(np.array([0.5, 0.5]) + step, [0.35, 0.65], atol=1e-12)
    assert lam == pytest.approx(2.0, rel=1e-9)  # Z^T (2 I) Z along the unit tangent (1, -1)/sqrt 2
    capped, _ = newton_kkt_step(
        np.array([0.5, 0.5]), lambda x: 2 * (x - [0.2, 0.5]), np.ones((1, 2)), np.ones(2, bool), lo, hi
    )  # polishing, not solving: at most 1e-2 bound widths
    assert np.linalg.norm(capped) == pytest.approx(1e-2, rel=1e-12) and capped @ step > 0


def test_restoration_steps_reach_the_constraint_to_rounding() -> None:
    x = np.array([0.6, 0.8]) * (1 + 1e-6)
    y, steps = _restore(
        x,
        np.full(2, -2.0),
        np.full(2, 2.0),
        np.full(2, 4.0),
        lambda p: np.array([p @ p - 1.0]),
        lambda p: 2 * p[None, :],
        None,
        None,
        1e-8,
    )
    assert abs(y @ y - 1.0) < 1e-15 and steps >= 1 and np.max(np.abs(y - x)) < 1e-5


# --------------------------------------------------------------------------- the stand-in family
@pytest.fixture
def stub() -> StubFamily:
    return stub_family()


def _problem(
    variables: tuple[Variable, ...],
    objective: str,
    sense: str = "minimize",
    constraints: tuple[Constraint, ...] = (),
    h: float = 0.2,
    **kw: object,
) -> DesignProblem:
    return DesignProblem(
        family=stub_family(),
        start={**PAPER_SHELL, "fold": "tangent"},
        h=h,
        variables=variables,
        objective=Objective(Expr.parse(objective), sense),
        constraints=constraints,
        **kw,
    )


def _h_max(c: float = 10.0, d: float = 10.0, v0: float = 0.94) -> float:
    return (d * math.cos(v0)) ** 2 / (c * math.sin(v0)) ** 2


def test_stub_gradients_are_its_derivatives(stub: StubFamily) -> None:
    """The stand-in itself: its gradients against central differences (so the tests below test the solver)."""
    ev = evaluate.ShellEvaluator(stub, {"fold": "none"}, Options(rtol=1e-8))
    p = {**PAPER_SHELL, "h": 0.2}
    for q in ("energy", "opening", "opening_normalised", "volume", "lambda", "h_max"):
        _, g = ev.h_max(p) if q == "h_max" else ev.quantity(p, q)
        assert g is not None
        for i, k in enumerate(ev.coordinates):
            e = 1e-6 * max(1.0, abs(p[k]))
            at = ev.h_max if q == "h_max" else (lambda x, q=q: ev.quantity(x, q))
            fd = (at({**p, k: p[k] + e})[0] - at({**p, k: p[k] - e})[0]) / (2 * e)
            assert abs(g[i] - fd) < 1e-7 * max(1.0, abs(fd)), (q, k)


@pytest.mark.parametrize("method", METHODS)
def test_equality_constraint_at_the_start_value(stub: StubFamily, method: str) -> None:
    # R1^2 b d = 10 (start), d = 10 fixed: b = 1/R1^2; min (R1 - 1.2)^2 + (1/R1^2 - 0.8)^2
    R1 = brentq(lambda r: 2 * (r - 1.2) - 4 * (1 / r**2 - 0.8) / r**3, 0.8, 1.5, xtol=1e-15)
    res = solve(
        _problem(
            (Variable("R1", 0.5, 2.0), Variable("b", 0.3, 2.0)),
            "energy",
            constraints=(Constraint(Expr("volume")),),
            method=method,
        )
    )
    tol = 1e-9 if method == "SLSQP" else 1e-6
    assert abs(res.x["R1"] - R1) < tol and abs(res.x["b"] - 1 / R1**2) < tol
    assert res.targets == (10.0,) and res.residual <= 1e-10
    assert res.status == "optimal" and res.check() is res
    assert max(n for k, n in res.calls.items() if k != "shell") <= res.calls["shell"]  # each at most once per point
    if method == "SLSQP":  # line-search points cost values only
        assert res.calls["energy(grad)"] < res.calls["shell"]


def test_alpha_feasibility_row_holds_the_margin(stub: StubFamily) -> None:
    # unconstrained optimum alpha2 = 0.7 > alpha1 = 0.5: the row alpha1 - alpha2 >= margin is active
    m = 1e-3
    res = solve(_problem((Variable("alpha1", 0.3, 1.0), Variable("alpha2", 0.3, 1.0)), "energy", margin=m))
    a1 = (1.2 + m) / 2
    assert res.feasibility == ("alpha",)
    assert abs(res.x["alpha1"] - a1) < 1e-10 and abs(res.x["alpha2"] - (a1 - m)) < 1e-10
    assert res.solution.kkt.active_ineq == (0,) and res.status == "optimal"


def test_h_max_row_keeps_h_below_h_max(stub: StubFamily) -> None:
    m = 1e-3
    res = solve(_problem((Variable("h", 0.01, 1.0),), "opening", "maximize", margin=m))
    assert res.feasibility == ("h_max",)
    assert res.x["h"] == pytest.approx((1 - m) * _h_max(), rel=1e-12)
    assert res.status == "optimal" and res.objective == pytest.approx(res.x["h"], rel=1e-12)


def test_h_alone_uses_the_actuation_force_and_other_entries_stay_unasked(stub: StubFamily) -> None:
    res = solve(_problem((Variable("h", 0.05, 0.4),), "energy", h=0.3))  # dE/dh = 2 h > 0: h at its lower bound
    assert (
        res.x["h"] == pytest.approx(0.05, abs=1e-15)
        and res.active_bounds() == {"h": "lower"}
        and res.status == "optimal"
    )
    ev = evaluate.ShellEvaluator(stub, {"fold": "none"}, Options(rtol=1e-8), wrt=("b",))
    _, g = ev.quantity({**PAPER_SHELL, "h": 0.2}, "energy")
    assert g is not None and g[ev.coordinates.index("b")] == pytest.approx(2 * (1.0 - 0.8))
    assert g[ev.coordinates.index("R1")] == 0.0  # not asked of the model (wrt)


def test_ratio_objective_is_chained(stub: StubFamily) -> None:
    p = {**PAPER_SHELL, "h": 0.2}
    E0 = (p["R1"] - 1.2) ** 2 + (p["alpha1"] - 0.5) ** 2 + (p["alpha2"] - 0.7) ** 2 + 0.04 + p["d"] / 100
    # min (E0 + (b - 0.8)^2) / (b d): 2 (b - 0.8) b = E0 + (b - 0.8)^2
    b = brentq(lambda x: 2 * (x - 0.8) * x - E0 - (x - 0.8) ** 2, 0.8, 3.0, xtol=1e-15)
    res = solve(_problem((Variable("b", 0.3, 3.0),), "energy / volume"))
    assert abs(res.x["b"] - b) < 1e-6 and res.status == "optimal"  # interior: x to ~sqrt(tol)


def test_inequality_and_bound_active(stub: StubFamily) -> None:
    res = solve(
        _problem(
            (Variable("R1", 0.5, 2.0), Variable("b", 0.9, 2.0)),
            "energy",
            constraints=(Constraint(Expr("volume"), "le", 8.0),),
        )
    )
    # b at its lower bound 0.9 (optimum 0.8 outside); R1^2 * 0.9 * 10 <= 8 binds before R1 = 1.2
    assert res.active_bounds() == {"b": "lower"}
    assert res.x["R1"] == pytest.approx(math.sqrt(8 / 9), abs=1e-10)
    assert res.solution.kkt.multipliers_ineq[0] > 0 and res.status == "optimal"


def test_unreachable_target_is_flagged_infeasible(stub: StubFamily) -> None:
    res = solve(_problem((Variable("R1", 0.5, 2.0),), "energy", constraints=(Constraint(Expr("volume"), "eq", 100.0),)))
    assert res.status == "infeasible" and res.residual > 0.1
    with pytest.raises(DesignError, match="residual"):
        res.check()


def test_a_point_the_model_refuses_is_a_design_error(stub: StubFamily) -> None:
    with pytest.raises(DesignError, match="R1 <= 3") as info:
        solve(_problem((Variable("R1", 0.5, 4.0),), "opening", "maximize"))
    assert "expected" in str(info.value) and "narrow the bounds" in str(info.value)


def test_result_outputs(stub: StubFamily, tmp_path) -> None:
    import json

    from goursat_sym.app.design import write_result

    res = solve(_problem((Variable("b", 0.3, 2.0),), "energy"))
    j, c = write_result(res, tmp_path / "out")
    data = json.loads(j.read_text())
    assert data["status"] == "optimal" and data["x"]["b"] == pytest.approx(0.8, abs=1e-9)
    assert c.read_text().splitlines()[0] == "name,start,value,lower,upper,free,active"
    assert "status: optimal" in res.table()


# --------------------------------------------------------------------------- problem validation
BAD = [
    ("unknown quantity", lambda: _problem((Variable("b", 0.5, 2.0),), "energie"), "quantity", "'energy'"),
    ("three-way ratio", lambda: Expr.parse("a / b / c"), "quantity", "ratio of two"),
    ("unknown variable", lambda: _problem((Variable("R2", 0.5, 1.0),), "energy"), "variables", "'R1'"),
    ("reversed bounds", lambda: Variable("R1", 1.0, 0.5), "bounds.R1", "lower < upper"),
    ("angle bound", lambda: _problem((Variable("alpha1", 0.5, 2.0),), "energy"), "bounds.alpha1", "< 1.5708"),
    ("negative R1 bound", lambda: _problem((Variable("R1", -1.0, 2.0),), "energy"), "bounds.R1", "lower > 0"),
    ("sense", lambda: Objective(Expr("energy"), "minimise"), "objective", "'minimize'"),
    ("kind", lambda: Constraint(Expr("volume"), "=="), "constraints", "kind"),
    ("start outside bounds", lambda: _problem((Variable("R1", 1.5, 2.0),), "energy"), "bounds.R1", "inside the bounds"),
    ("h above h_max", lambda: _problem((Variable("R1", 0.5, 2.0),), "energy", h=0.6), "h", "h_max"),
    ("no variables", lambda: _problem((), "energy"), "variables", "at least one"),
    ("h from 0", lambda: _problem((Variable("h", 0.0, 0.5),), "opening"), "bounds.h", "lower bound > 0"),
    ("twice", lambda: _problem((Variable("b", 0.5, 2.0), Variable("b", 0.5, 2.0)), "energy"), "variables", "twice"),
    ("method", lambda: _problem((Variable("b", 0.5, 2.0),), "energy", method="slsqp"), "method", "'SLSQP'"),
    ("rtol", lambda: _problem((Variable("b", 0.5, 2.0),), "energy", rtol=1.0), "rtol", "rtol"),
    (
        "fold",
        lambda: DesignProblem(
            stub_family(),
            {**PAPER_SHELL, "fold": "tangential"},
            0.2,
            (Variable("b", 0.5, 2.0),),
            Objective(Expr("energy")),
        ),
        "start.fold",
        "'tangent'",
    ),
    (
        "no objective",
        lambda: DesignProblem(stub_family(), PAPER_SHELL, 0.2, (Variable("b", 0.5, 2.0),)),
        "objective",
        "Objective",
    ),
    (
        "unknown start",
        lambda: DesignProblem(
            stub_family(), {**PAPER_SHELL, "R2": 1.0}, 0.2, (Variable("b", 0.5, 2.0),), Objective(Expr("energy"))
        ),
        "start.R2",
        "'R1'",
    ),
    (
        "h twice",
        lambda: _problem((Variable("h", 0.1, 0.5),), "energy", h=Variable("h", 0.1, 0.5)),
        "variables",
        "twice",
    ),
    (
        "no h",
        lambda: DesignProblem(stub_family(), PAPER_SHELL, None, (Variable("b", 0.5, 2.0),), Objective(Expr("energy"))),
        "h",
        'Variable("h"',
    ),
]


@pytest.mark.parametrize("label, make, key, fragment", BAD, ids=[b[0] for b in BAD])
def test_bad_problems_raise_design_errors(label: str, make, key: str, fragment: str) -> None:
    with pytest.raises(DesignError) as info:
        make()
    msg = str(info.value)
    assert info.value.key == key and fragment in msg and "expected" in msg and "got" in msg and "Fix" in msg, msg
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize(
    "a1, a2, fragment", [(0.7752, 0.7752, "refused at alpha1 = alpha2"), (0.5, 0.6, "alpha2 < alpha1")]
)
def test_infeasible_start_angles(a1: float, a2: float, fragment: str) -> None:
    with pytest.raises(DesignError, match=fragment) as info:
        DesignProblem(
            stub_family(),
            {**PAPER_SHELL, "alpha1": a1, "alpha2": a2},
            0.2,
            (Variable("b", 0.5, 2.0),),
            Objective(Expr("energy")),
        )
    assert info.value.key == "start.alpha2"
