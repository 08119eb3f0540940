"""Solve a :class:`~.problem.DesignProblem` on exact gradients: the family's quantities as an :class:`~.nlp.NLP`.

The NLP's variables are the problem's; its objective ``sign * value`` (``sign`` -1 to maximise);
its equalities and inequalities the problem's constraints, each relative to its target,
``(value - target) / |target|`` (absolute for a zero target), and those kept for feasibility
(:func:`feasibility_rows`):

* ``larger - smaller - margin >= 0`` for each of the family's :class:`~goursat_sym.model.families.Order`
  whose parameters are free (linear; e.g. alpha2 < alpha1, row ``"alpha"``: at alpha1 = alpha2
  the gradients are refused);
* ``((1 - margin) h_max(x) - h) / h_max(x0) >= 0`` (row ``"h_max"``) when h is free or h_max moves with a
  free parameter (its gradient there is not 0), h_max and its gradient from the family's ``h_max``
  quantity (:meth:`~.evaluate.ShellEvaluator.h_max`: a family's closed form, a user surface's envelope
  derivative at the minimiser of V2'^2 / V1'^2).  A family without h_max's gradient may free h alone
  (h_max is then a number); with parameters free it is refused (a :class:`~goursat_sym.errors.DesignError`).

The solve is judged by the tolerance of :func:`~.accuracy.certified_tolerance`: the problem's
``gradient_tol``, or 10 times the gradient's estimated error where that is larger, the error estimated
against the same NLP on a second evaluator at :data:`REFERENCE_RTOL_FACTOR` times the ``rtol``
(one extra gradient of each quantity, cheaper than one at ``rtol``).

A target no point reaches is not an exception here: the result says ``status = "infeasible"``
with the residual (:meth:`DesignResult.check` raises :class:`~goursat_sym.errors.DesignError`,
which ``goursat-sym optimize`` does after writing the result).  An infeasible *start*, an
unknown quantity or a bad bound are refused before the solve (:class:`~.problem.DesignProblem`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .evaluate import ShellEvaluator
from .nlp import NLP, minimise
from .problem import Constraint, DesignProblem
from .result import DesignResult

__all__ = ["solve", "build_nlp", "feasibility_rows", "REFERENCE_RTOL_FACTOR"]

#: The gradient's accuracy is estimated against the same problem evaluated at this multiple of rtol (:mod:`.accuracy`).
REFERENCE_RTOL_FACTOR = 10.0


def _scale(target: float) -> float:
    return abs(target) if target != 0.0 else 1.0


def feasibility_rows(problem: DesignProblem, ev: ShellEvaluator | None = None) -> tuple[str, ...]:
    """Names of the feasibility inequalities the solver adds for this problem: the family's orders with a free
    parameter, then ``"h_max"`` if h is free or h_max moves with a free parameter at the start (asked of ``ev``)."""
    free = set(problem.variable_names)
    rows = tuple(o.name for o in problem.shells.orders if free & {o.smaller, o.larger})
    if "h" in free:
        return (*rows, "h_max")
    ev = ev or ShellEvaluator.of(problem, size=2)
    g = ev.h_max(problem.point(problem.x0))[1]
    assert g is not None
    moves = any(g[ev.coordinates.index(n)] != 0.0 for n in free)
    return (*rows, "h_max") if moves else rows


def build_nlp(
    problem: DesignProblem, ev: ShellEvaluator, targets: tuple[float, ...] | None = None
) -> tuple[NLP, tuple[float, ...]]:
    """The NLP of ``problem`` evaluated by ``ev``, and the constraints' resolved targets (start values for None).

    Values are plain model calls; gradients ``grad=True`` calls, made only where the solver asks for them.
    ``targets`` given: those (e.g. another evaluator's), not resolved again.
    """
    names, coords = problem.variable_names, problem.coordinates
    idx = [coords.index(n) for n in names]
    x0 = np.array(problem.x0)
    p0 = problem.point(x0)
    if targets is None:
        targets = tuple(
            float(ev.expr(p0, c.expr, False)[0]) if c.target is None else float(c.target) for c in problem.constraints
        )
    hm0 = ev.h_max(p0, grad=False)[0]
    rows = feasibility_rows(problem, ev)
    orders = [o for o in problem.shells.orders if o.name in rows]
    ih = coords.index("h")
    objective = problem.objective
    assert objective is not None  # DesignProblem refuses a missing objective
    m, sign = problem.margin, objective.sign
    eqs = [(c, t) for c, t in zip(problem.constraints, targets) if c.kind == "eq"]
    ins = [(c, t) for c, t in zip(problem.constraints, targets) if c.kind != "eq"]

    def fun(x: np.ndarray) -> float:
        return sign * ev.expr(problem.point(x), objective.expr, False)[0]

    def grad(x: np.ndarray) -> np.ndarray:
        return sign * _g(ev.expr(problem.point(x), objective.expr))[idx]

    def user(x: np.ndarray, cs: list[tuple[Constraint, float]], jac: bool) -> list[Any]:
        """Each constraint as ``+-(value - target) / |target|`` (>= 0 feasible), or its gradient row."""
        p, out = problem.point(x), []
        for c, t in cs:
            k = (-1.0 if c.kind == "le" else 1.0) / _scale(t)
            out.append(k * _g(ev.expr(p, c.expr))[idx] if jac else k * (ev.expr(p, c.expr, False)[0] - t))
        return out

    def ineq(x: np.ndarray) -> np.ndarray:
        p = problem.point(x)
        out = user(x, ins, False)
        out += [p[o.larger] - p[o.smaller] - m for o in orders]
        if "h_max" in rows:
            out.append(((1.0 - m) * ev.h_max(p, grad=False)[0] - p["h"]) / hm0)
        return np.array(out, dtype=float)

    def ineq_jac(x: np.ndarray) -> np.ndarray:
        p = problem.point(x)
        out = user(x, ins, True)
        for o in orders:
            g = np.zeros(len(coords))
            g[coords.index(o.larger)], g[coords.index(o.smaller)] = 1.0, -1.0
            out.append(g[idx])
        if "h_max" in rows:
            g = (1.0 - m) * _g(ev.h_max(p))
            g[ih] -= 1.0
            out.append(g[idx] / hm0)
        return np.array(out, dtype=float).reshape(len(out), len(idx))

    def eq(x: np.ndarray) -> np.ndarray:
        return np.array(user(x, eqs, False), dtype=float)

    def eq_jac(x: np.ndarray) -> np.ndarray:
        return np.array(user(x, eqs, True), dtype=float).reshape(len(eqs), len(idx))

    lower = np.array([v.lower for v in problem.variables])
    upper = np.array([v.upper for v in problem.variables])
    has_in = bool(ins) or bool(rows)
    return NLP(
        fun,
        grad,
        x0,
        lower,
        upper,
        eq=eq if eqs else None,
        eq_jac=eq_jac if eqs else None,
        ineq=ineq if has_in else None,
        ineq_jac=ineq_jac if has_in else None,
    ), targets


def _g(vg: tuple[float, np.ndarray | None]) -> np.ndarray:
    assert vg[1] is not None  # asked with grad=True
    return vg[1]


def solve(problem: DesignProblem, evaluator: ShellEvaluator | None = None) -> DesignResult:
    """Optimise ``problem`` (SLSQP or trust-constr on the exact gradients) and check the result's KKT conditions.

    Raises :class:`~goursat_sym.errors.DesignError` when the start is refused by the model or the solver
    reaches a point the model refuses; an unreachable target gives a result with ``status="infeasible"``.
    """
    ev = evaluator or ShellEvaluator.of(problem)
    start_values = _values(problem, ev, problem.x0)
    nlp, targets = build_nlp(problem, ev)
    # the gradient's accuracy: the same problem at REFERENCE_RTOL_FACTOR x rtol (the targets kept: the same rows)
    ref_ev = ShellEvaluator.of(problem, rtol=min(REFERENCE_RTOL_FACTOR * ev.rtol, 0.1), size=4)
    reference = build_nlp(problem, ref_ev, targets)[0]
    sol = minimise(
        nlp,
        method=problem.method,
        tol=problem.tol,
        maxiter=problem.maxiter,
        gradient_tol=problem.gradient_tol,
        reference=reference,
        residual_tol=problem.constraint_tol,
    )
    x = tuple(float(t) for t in sol.x)
    calls = dict(ev.calls) | {f"{k} at {REFERENCE_RTOL_FACTOR:g} rtol": n for k, n in ref_ev.calls.items()}
    return DesignResult(
        problem=problem,
        x=dict(zip(problem.variable_names, x)),
        point=problem.point(x),
        objective=problem.objective.sign * sol.fun,  # type: ignore[union-attr]  # checked by DesignProblem
        values=_values(problem, ev, x),
        start_values=start_values,
        targets=targets,
        feasibility=feasibility_rows(problem, ev),
        solution=sol,
        calls=calls,
    )


def _values(problem: DesignProblem, ev: ShellEvaluator, x: tuple[float, ...]) -> dict[str, float]:
    """Objective and constraint expressions at ``x`` (by their text) and h_max."""
    p = problem.point(x)
    assert problem.objective is not None  # DesignProblem refuses a missing objective
    out = {
        str(e): float(ev.expr(p, e, False)[0]) for e in (problem.objective.expr, *(c.expr for c in problem.constraints))
    }
    out["h_max"] = ev.h_max(p, grad=False)[0]
    return out
