"""The design solver on the banana's exact gradients: a KKT point whose constraints hold to 1e-10, checked apart.

The optimiser's answer is checked by computations that do not go through it: the
constraints with the plain (gradient-free) API, the vertex of the built-in scene's problem
by a root solve on values only, and Fig. 4d's angles against today's fsolve on finite
differences (:func:`goursat_sym.model.families.studies.vary_R1_constant_opening`).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.optimize import brentq, fsolve

from benchmarks.design import counting_calls
from goursat_sym.app import scene as sc
from goursat_sym.app.design import solve
from goursat_sym.app.design.evaluate import ShellEvaluator
from goursat_sym.model.families import Options
from goursat_sym.model.families.banana import Banana


def _shell(point: dict[str, float], fold: str = "tangent") -> Banana:
    return Banana(*(point[k] for k in ("R1", "alpha1", "alpha2", "b", "c", "d", "v0")), fold=fold)


def test_builtin_design_scene_is_a_kkt_point_whose_constraints_hold() -> None:
    p = sc.builtin_scene("design").design_problem()
    res = solve(p)
    assert res.status == "optimal" and res.criterion == "gradient_tol", res.table()
    assert res.residual <= p.constraint_tol and res.projected_gradient_scaled <= p.gradient_tol
    sh0, sh = _shell(p.point(p.x0)), _shell(res.point)
    h = p.fixed["h"]
    S0, V0 = sh0.opening_area(h), sh0.volume()
    assert abs(sh.opening_area(h) / S0 - 1.0) <= 1e-10  # the equality, by the plain API
    lo, hi = p.constraints[1].target, p.constraints[2].target
    V = sh.volume()
    assert lo * (1 - 1e-10) <= V <= hi * (1 + 1e-10)
    assert float(sh.total_energy(h, rtol=1e-10)) < float(sh0.total_energy(h, rtol=1e-10))
    # the optimum is the vertex of the opening curve and the volume's upper bound (both active): solve it on values
    assert abs(V / hi - 1.0) <= 1e-10, "expected the volume's upper bound to be active"

    def vertex(a: np.ndarray) -> np.ndarray:
        s = _shell({**res.point, "alpha1": a[0], "alpha2": a[1]})
        return np.array([s.opening_area(h) / S0 - 1.0, s.volume() / hi - 1.0])

    a = fsolve(vertex, [p.start["alpha1"], p.start["alpha2"]], xtol=1e-13)
    assert abs(a[0] - res.x["alpha1"]) < 1e-8 and abs(a[1] - res.x["alpha2"]) < 1e-8
    # the volume's multiplier has the sign of a minimum: more volume allowed would lower the energy
    assert res.solution.kkt.multipliers_ineq[1] > 0 and V0 < hi


def test_evaluator_values_agree_with_the_plain_api() -> None:
    p = sc.builtin_scene("design").design_problem()
    point = p.point(p.x0)
    ev = ShellEvaluator("banana", p.settings, Options(rtol=1e-10))
    sh = _shell(point)
    h = point["h"]
    normalised = sh.opening_area(h, normalised=True)
    plain = {
        "energy": float(sh.total_energy(h, rtol=1e-10)),
        "opening_area": sh.opening_area(h),
        "opening": normalised,
        "opening_normalised": normalised,
        "volume": sh.volume(),
        "lambda": sh.vertical_deformation(h),
    }
    for q, ref in plain.items():
        v, g = ev.quantity(point, q)
        assert v == pytest.approx(ref, rel=1e-9) and g is not None and np.all(np.isfinite(g)), q
        assert ev.quantity(point, q, grad=False)[0] == v  # served from the cache
    assert ev.calls["shell"] == 1


@pytest.mark.slow
def test_fig4d_exact_jacobians_give_the_finite_difference_angles() -> None:
    from goursat_sym.app.design.fig4d import constant_opening_exact
    from goursat_sym.model.families import studies

    ratios = (0.5, 0.9, 1.3)
    fd = studies.vary_R1_constant_opening(0.96, ratios=ratios)
    with counting_calls() as calls:
        ex = constant_opening_exact(0.96, ratios=ratios)
    assert np.array_equal(fd.feasible, ex.feasible) and ex.feasible.any()
    ok = ex.feasible
    np.testing.assert_allclose(ex.alpha1[ok], fd.alpha1[ok], atol=1e-9)
    np.testing.assert_allclose(ex.alpha2[ok], fd.alpha2[ok], atol=1e-9)
    assert np.max(ex.residual[ok]) <= 1e-10
    assert calls["volume(grad)"] == calls["opening_area(grad)"] >= 1


def _opening_per_energy_on_the_volume(point: dict[str, float], h: float, volume: float) -> float:
    """The study's objective at ``point`` with R1 re-solved for the volume: the constraint manifold parametrised by
    the other coordinates, on the plain API (values only, brentq), apart from the optimiser's evaluation."""

    def excess(r: float) -> float:
        return _shell({**point, "R1": r}).volume() / volume - 1.0

    sh = _shell({**point, "R1": brentq(excess, 0.7, 1.5, xtol=1e-15, rtol=1e-15)})
    return sh.opening_area(h, normalised=True) / float(sh.total_energy(h, rtol=1e-10))


@pytest.mark.slow
@pytest.mark.parametrize("ulps", [0, 2])
def test_opening_per_energy_study_is_a_kkt_point(ulps: int) -> None:
    """The study of docs/paper.md, from its start and from one 2 ulp away in R1 (what another CPU's last bits do to
    SLSQP's path: before the Newton polish, 12 and 21 iterations, scaled projected gradients 6.2e-8 and 3.6e-8 here,
    both above the study's gradient_tol 1e-8).  Asserted: what the optimiser guarantees, and checks apart from it."""
    from goursat_sym.app.design.studies import opening_per_energy_problem

    p0 = opening_per_energy_problem()
    assert sc.builtin_scene("opening_per_energy").design_problem() == p0
    p = dataclasses.replace(p0, start={**p0.start, "R1": p0.start["R1"] * (1 + ulps * 2.0**-52)})
    res = solve(p)
    # the guarantee: feasible to constraint_tol, stationary to gradient_tol, which the gradient's accuracy resolves
    assert res.status == "optimal" and res.criterion == "gradient_tol", res.table()
    assert res.residual <= p.constraint_tol and res.projected_gradient_scaled <= p.gradient_tol
    assert 0 < res.gradient_accuracy <= p.gradient_tol / 10
    # the plain API: the volume holds, the objective is the one reported and better than the start's
    sh0, sh = _shell(p.point(p.x0)), _shell(res.point)
    V0 = sh0.volume()
    assert abs(sh.volume() / V0 - 1.0) <= 1e-10
    h = p.fixed["h"]
    ratio = sh.opening_area(h, normalised=True) / float(sh.total_energy(h, rtol=1e-10))
    assert ratio == pytest.approx(res.objective, rel=1e-9)
    assert ratio > sh0.opening_area(h, normalised=True) / float(sh0.total_energy(h, rtol=1e-10))
    assert res.active_bounds() == {"b": "lower", "d": "upper"}
    # along the volume manifold (R1 re-solved): no neighbour is better, and the slope in alpha1, alpha2 (central
    # differences at t and t/2 bound widths, Richardson) vanishes to 1e-7: the gradient_tol 1e-8 times the
    # parametrisation's factor (<= 3), plus the differences' own error (values to ~2e-12: 5e-9 at t/2 = 5e-4)
    f0 = _opening_per_energy_on_the_volume(res.point, h, V0)
    assert f0 == pytest.approx(ratio, rel=1e-12)
    for k, width in (("alpha1", 0.4), ("alpha2", 0.4)):
        slopes = []
        for t in (1e-3, 5e-4):
            up, down = (
                _opening_per_energy_on_the_volume({**res.point, k: res.point[k] + s * t * width}, h, V0)
                for s in (1, -1)
            )
            assert up < f0 and down < f0, (k, t)
            slopes.append((up - down) / (2 * t * f0))
        assert abs((4 * slopes[1] - slopes[0]) / 3) <= 1e-7, (k, slopes)
    # the bounds hold the optimum: into the box (b up, d down) the objective falls
    for k, step in (("b", 1.5e-3), ("d", -7e-3)):
        assert _opening_per_energy_on_the_volume({**res.point, k: res.point[k] + step}, h, V0) < f0, k
