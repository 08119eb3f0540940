"""The design solver on the banana's exact gradients: a KKT point whose constraints hold to 1e-10, checked apart.

The optimiser's answer is checked by computations that do not go through it: the
constraints with the plain (gradient-free) API, the vertex of the built-in scene's problem
by a root solve on values only, and Fig. 4d's angles against today's fsolve on finite
differences (:func:`goursat_sym.model.families.studies.vary_R1_constant_opening`).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import fsolve

from goursat_sym.app import scene as sc
from goursat_sym.app.bench.design import counting_calls
from goursat_sym.app.design import solve
from goursat_sym.app.design.evaluate import ShellEvaluator
from goursat_sym.model.families.banana import Banana


def _shell(point: dict[str, float], fold: str = "tangent") -> Banana:
    return Banana(*(point[k] for k in ("R1", "alpha1", "alpha2", "b", "c", "d", "v0")), fold=fold)


def test_builtin_design_scene_is_a_kkt_point_whose_constraints_hold() -> None:
    p = sc.builtin_scene("design").design_problem()
    res = solve(p)
    assert res.status == "optimal", res.table()
    assert res.residual <= 1e-10 and res.projected_gradient_scaled <= 1e-6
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
    ev = ShellEvaluator(p.fold, 1e-10)
    sh = _shell(point)
    h = point["h"]
    plain = {"energy": float(sh.total_energy(h, rtol=1e-10)), "opening": sh.opening_area(h),
             "opening_normalised": sh.opening_area(h, normalised=True), "volume": sh.volume(),
             "lambda": sh.vertical_deformation(h)}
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


def test_opening_per_energy_study_is_a_kkt_point() -> None:
    """The study of docs/paper.md: residual <= 1e-10, scaled projected gradient <= 1e-6."""
    from goursat_sym.app.design.studies import opening_per_energy_problem

    p = opening_per_energy_problem()
    assert sc.builtin_scene("opening_per_energy").design_problem() == p
    res = solve(p)
    assert res.status == "optimal", res.table()
    assert res.residual <= 1e-10 and res.projected_gradient_scaled <= 1e-6
    sh0, sh = _shell(p.point(p.x0)), _shell(res.point)
    assert abs(sh.volume() / sh0.volume() - 1.0) <= 1e-10
    h = p.fixed["h"]
    ratio = sh.opening_area(h, normalised=True) / float(sh.total_energy(h, rtol=1e-10))
    assert ratio == pytest.approx(res.objective, rel=1e-9)
    assert ratio > sh0.opening_area(h, normalised=True) / float(sh0.total_energy(h, rtol=1e-10))


@pytest.mark.slow
def test_bench_design_section_splices_and_its_checks_pass(tmp_path) -> None:
    from goursat_sym.app.bench import run_only

    out = tmp_path / "b.md"
    out.write_text("# Benchmarks\n\n## 8. Gradients\n\nkept\n\n## Cross-checks\n\nkept too\n", encoding="utf-8")
    assert run_only("design", out, quick=True, progress=False) == 0
    text = out.read_text(encoding="utf-8")
    assert text.index("## 8. Gradients") < text.index("## 9. Design") < text.index("## Cross-checks")
    section = text.split("## 9. Design")[1].split("## Cross-checks")[0]
    assert "| fsolve with the exact Jacobian |" in section and "Same feasible R1 values: yes" in section
