"""The result of a design solve: the point, its values, the KKT report, the counts; as text, JSON and CSV.

``status`` is ``"optimal"`` (constraint residual <= ``constraint_tol`` and scaled projected
gradient <= the tolerance of :func:`~.accuracy.certified_tolerance`), ``"infeasible"`` (residual
above the tolerance: a target no point within the bounds reaches, or a solver that stopped outside)
or ``"not converged"`` (feasible, the gradient test failed).  The tolerance is the problem's
``gradient_tol`` where the gradients resolve it (``criterion == "gradient_tol"``: it is at least 10
times their estimated error, :attr:`DesignResult.gradient_accuracy`), else that multiple of the
error (``criterion == "gradient accuracy"``).  :meth:`DesignResult.check` raises
:class:`~goursat_sym.errors.DesignError` unless optimal.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ...atomic import write_atomic
from ...errors import DesignError
from .nlp import NLPSolution
from .problem import DesignProblem

__all__ = ["DesignResult", "write_result"]


@dataclass(frozen=True)
class DesignResult:
    """A solved design: ``x`` (the variables), ``point`` (every coordinate), values, KKT and counts.

    ``values``/``start_values`` hold the objective and constraint expressions (by their text)
    and ``h_max``; ``targets`` the constraints' resolved targets; ``feasibility`` the names of
    the rows the solver added (the family's orders, ``"h_max"``); ``calls`` the model calls per
    quantity (each a value with its gradient) and ``"shell"``, the members built.
    """

    problem: DesignProblem
    x: dict[str, float]
    point: dict[str, float]
    objective: float
    values: dict[str, float]
    start_values: dict[str, float]
    targets: tuple[float, ...]
    feasibility: tuple[str, ...]
    solution: NLPSolution
    calls: dict[str, int]

    @property
    def residual(self) -> float:
        """Largest violation of a constraint (relative to its target), a feasibility row or a bound."""
        return self.solution.kkt.residual

    @property
    def projected_gradient(self) -> float:
        """|grad L| projected on the bound-active set, in the problem's units (objective as minimised)."""
        return self.solution.kkt.projected_gradient

    @property
    def projected_gradient_scaled(self) -> float:
        """The same with the variables in bound widths and the objective divided by its value there."""
        return self.solution.kkt.projected_gradient_scaled

    @property
    def gradient_accuracy(self) -> float:
        """The scaled Lagrangian gradient's estimated error (:mod:`.accuracy`)."""
        return self.solution.gradient_accuracy

    @property
    def gradient_tol(self) -> float:
        """The scaled projected gradient an optimal result reaches: ``problem.gradient_tol`` or, where the
        gradients cannot resolve that, 10 times their estimated error (:attr:`criterion` says which)."""
        return max(self.solution.gradient_tol, self.problem.gradient_tol)

    @property
    def criterion(self) -> str:
        """``"gradient_tol"`` (the problem's tolerance) or ``"gradient accuracy"`` (the tolerance the
        gradient resolves).
        """
        return "gradient_tol" if self.gradient_tol == self.problem.gradient_tol else "gradient accuracy"

    @property
    def status(self) -> str:
        if not self.residual <= self.problem.constraint_tol:
            return "infeasible"
        return "optimal" if self.projected_gradient_scaled <= self.gradient_tol else "not converged"

    def status_line(self) -> str:
        """The status and the criterion it was judged by, in words."""
        pg, tol, acc = self.projected_gradient_scaled, self.gradient_tol, self.gradient_accuracy
        st = self.status
        if st == "infeasible":
            return (
                f"status: infeasible (constraint residual {self.residual:.2e} > constraint_tol "
                f"{self.problem.constraint_tol:g})"
            )
        op = "<=" if st == "optimal" else ">"
        if self.criterion == "gradient_tol":
            why = f"gradient_tol {tol:g}; the gradient is accurate to {acc:.1e}"
        else:
            why = (
                f"10 x the gradient's estimated error {acc:.1e}, as gradient_tol {self.problem.gradient_tol:g} is "
                "below what it resolves"
            )
        return f"status: {st} (scaled projected gradient {pg:.2e} {op} {why})"

    @property
    def wall(self) -> float:
        return self.solution.wall

    def active_bounds(self) -> dict[str, str]:
        """Variable -> ``"lower"``/``"upper"`` for the variables at a bound."""
        names = self.problem.variable_names
        k = self.solution.kkt
        return {**{names[i]: "lower" for i in k.active_lower}, **{names[i]: "upper" for i in k.active_upper}}

    def check(self) -> DesignResult:
        """``self`` if optimal; else :class:`~goursat_sym.errors.DesignError` saying what failed and by how much."""
        p, st = self.problem, self.status
        if st == "infeasible":
            raise DesignError(
                f"design: expected the constraints to hold within constraint_tol={p.constraint_tol:g}, "
                f"got a residual of {self.residual:.3g} (solver: {self.solution.message}). Fix: a "
                "target no point within the bounds reaches? Loosen the target or widen the bounds."
            )
        if st == "not converged":
            raise DesignError(
                f"design: expected a KKT point (scaled projected gradient <= {self.gradient_tol:g}, "
                f"the {self.criterion}), got {self.projected_gradient_scaled:.3g} after "
                f"{self.solution.nit} iterations, {self.solution.runs} solver runs and "
                f"{self.solution.polish_steps} Newton polishing steps (gradient accurate to "
                f"{self.gradient_accuracy:.1e}; solver: {self.solution.message}). Fix: raise maxiter, "
                "lower rtol, or start closer."
            )
        return self

    # ------------------------------------------------------------ output
    def to_dict(self) -> dict[str, Any]:
        """Everything as JSON-ready types."""
        s, k, p = self.solution, self.solution.kkt, self.problem
        return {
            "status": self.status,
            "criterion": self.criterion,
            "objective": {"expression": str(p.objective), "value": self.objective},
            "x": self.x,
            "point": self.point,
            "start": {**dict(p.start), "h": self.problem.point(p.x0)["h"]},
            "bounds": {v.name: [v.lower, v.upper] for v in p.variables},
            "active_bounds": self.active_bounds(),
            "constraints": [
                {"constraint": str(c), "target": t, "value": self.values[str(c.expr)]}
                for c, t in zip(p.constraints, self.targets)
            ],
            "values": self.values,
            "start_values": self.start_values,
            "feasibility_rows": list(self.feasibility),
            "kkt": {
                "residual": k.residual,
                "projected_gradient": k.projected_gradient,
                "projected_gradient_scaled": k.projected_gradient_scaled,
                "gradient_tol": self.gradient_tol,
                "gradient_accuracy": self.gradient_accuracy,
                "multipliers_eq": k.multipliers_eq.tolist(),
                "multipliers_ineq": k.multipliers_ineq.tolist(),
                "multipliers_bounds": {
                    p.variable_names[i]: float(k.multipliers_lower[i] or -k.multipliers_upper[i])
                    for i in (*k.active_lower, *k.active_upper)
                },
                "solver_multipliers": None if s.multipliers is None else s.multipliers.tolist(),
            },
            "solver": {
                "method": p.method,
                "success": s.success,
                "message": s.message,
                "nit": s.nit,
                "points": s.nfev,
                "gradient_points": s.ngev,
                "nfev": s.solver_nfev,
                "njev": s.solver_njev,
                "restoration_steps": s.restoration_steps,
                "polish_steps": s.polish_steps,
                "runs": s.runs,
                "wall_s": s.wall,
            },
            "model_calls": self.calls,
            "family": p.shells.name,
            "settings": p.settings,
            "rtol": p.rtol,
            "margin": p.margin,
        }

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2, default=float) + "\n"

    def to_csv(self) -> str:
        """One row per coordinate: name, start, value, lower, upper, free, active (``%.17g`` numbers)."""
        p = self.problem
        start = p.point(p.x0)
        bounds = {v.name: (v.lower, v.upper) for v in p.variables}
        act = self.active_bounds()
        lines = ["name,start,value,lower,upper,free,active"]
        for n in p.coordinates:
            lo, hi = bounds.get(n, (math.nan, math.nan))
            lines.append(
                f"{n},{start[n]:.17g},{self.point[n]:.17g},{lo:.17g},{hi:.17g},{int(n in bounds)},{act.get(n, '')}"
            )
        return "\n".join(lines) + "\n"

    def table(self) -> str:
        """A small text table: the variables (start, optimum, bounds), the values, the KKT numbers and the counts."""
        p = self.problem
        start = p.point(p.x0)
        act = self.active_bounds()
        out = [f"{'variable':>10s} {'start':>14s} {'optimum':>14s} {'lower':>10s} {'upper':>10s}"]
        for v in p.variables:
            out.append(
                f"{v.name:>10s} {start[v.name]:14.8g} {self.point[v.name]:14.8g} {v.lower:10.4g} "
                f"{v.upper:10.4g}" + (f"  at {act[v.name]}" if v.name in act else "")
            )
        fixed = ", ".join([f"{k}={x:.6g}" for k, x in p.fixed.items()] + [f"{k}={x!r}" for k, x in p.settings.items()])
        out += [
            f"{p.shells.name} family; fixed: {fixed or 'nothing'}",
            "",
            f"{'quantity':>30s} {'start':>16s} {'optimum':>16s}",
        ]
        for name, val in self.values.items():
            out.append(f"{name:>30s} {self.start_values[name]:16.10g} {val:16.10g}")
        for c, t in zip(p.constraints, self.targets):
            out.append(f"constraint {c}: target {t:.10g}")
        s = self.solution
        out += [
            "",
            f"{p.objective}: {self.objective:.10g}",
            self.status_line(),
            f"constraint residual {self.residual:.2e}, projected gradient {self.projected_gradient:.2e} "
            f"(scaled {self.projected_gradient_scaled:.2e})",
            f"{p.method}: {s.nit} iterations in {s.runs} run{'s' if s.runs > 1 else ''}, {s.polish_steps} Newton "
            f"polishing step{'' if s.polish_steps == 1 else 's'}, objective at {s.nfev} points, "
            f"its gradient at {s.ngev}, {s.restoration_steps} "
            f"restoration steps, {s.wall:.2f} s; {s.message}",
        ]
        return "\n".join(out)


def write_result(result: DesignResult, out_dir: str | Path) -> tuple[Path, Path]:
    """``design.json`` and ``design.csv`` in ``out_dir`` (created if needed), each written atomically."""
    out = Path(out_dir)
    return (write_atomic(out / "design.json", result.to_json()), write_atomic(out / "design.csv", result.to_csv()))
