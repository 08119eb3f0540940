"""A smooth constrained minimisation on exact gradients: :func:`minimise` wraps :func:`scipy.optimize.minimize`.

The problem (:class:`NLP`) gives the objective and its gradient, the equalities and the
inequalities (``c >= 0`` feasible) and their Jacobians as separate callables, each called
once per point (a small memo: SLSQP asks the constraints' values at a point more than once;
a line search asks values without gradients).  The solver sees the variables in units of their bound widths
(``z = (x - lower) / (upper - lower)``) and the objective divided by ``|f(x0)|``; the result
is in the problem's units.  After the solver a restoration step (at most a few
Gauss-Newton steps on the equalities and active inequalities, over the variables not at a
bound) drives the constraint residual to rounding level, then :func:`~.kkt.kkt_check` reports
the first-order optimality, scaled by the bound widths and by ``|f|`` at the point checked.
The tolerance it must meet is ``gradient_tol`` or, where the gradients cannot resolve that, 10 times
their estimated error (:mod:`.accuracy`, against a less accurate ``reference`` evaluation); a failed
check polishes the answer by Newton steps on the active set from gradients alone (:mod:`.polish`:
SLSQP's stop on objective changes leaves a projected gradient of about ``sqrt(ftol)``), then restarts
the solver from there (``restarts``).  No finite differences of values anywhere: the gradients are
exact, and only the polishing step's reduced Hessian differences them.

>>> import numpy as np
>>> nlp = NLP(fun=lambda x: float(x @ x), grad=lambda x: 2 * x, x0=np.array([1.0, 1.0]), lower=np.array([-2.0, -2.0]),
...           upper=np.array([2.0, 2.0]), eq=lambda x: np.array([x[0] + x[1] - 1.0]), eq_jac=lambda x: np.ones((1, 2)))
>>> sol = minimise(nlp)
>>> np.round(sol.x, 8).tolist(), sol.kkt.residual < 1e-12, sol.kkt.projected_gradient < 1e-8
([0.5, 0.5], True, True)
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from .accuracy import certified_tolerance, lagrangian_gradient_error
from .kkt import KKTReport, constraint_residual, kkt_check
from .polish import newton_kkt_step

__all__ = ["NLP", "NLPSolution", "minimise"]

Fn = Callable[[np.ndarray], Any]


@dataclass(frozen=True)
class NLP:
    """``min fun(x)`` subject to ``eq(x) = 0``, ``ineq(x) >= 0``, ``lower <= x <= upper`` (finite bounds).

    ``grad``, ``eq_jac``, ``ineq_jac`` give the gradient (n,) and the Jacobians (m, n).
    """

    fun: Fn
    grad: Fn
    x0: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    eq: Fn | None = None
    eq_jac: Fn | None = None
    ineq: Fn | None = None
    ineq_jac: Fn | None = None


@dataclass(frozen=True)
class NLPSolution:
    """The point found, its values and Jacobians, the KKT report and the solver's counts.

    ``nfev``/``ngev`` count the distinct points at which ``fun``/``grad`` were evaluated;
    ``solver_nfev``/``solver_njev`` are the solver's own calls (the memo serves the repeats).
    ``multipliers`` are the solver's, converted to ``grad f = J^T lam`` (None when it gives none).
    ``gradient_accuracy`` is the scaled Lagrangian gradient's estimated error (0 without a reference),
    ``gradient_tol`` the tolerance the point was judged by (:func:`~.accuracy.certified_tolerance`) and
    ``criterion`` which one it is (``"gradient_tol"``, ``"gradient accuracy"``); ``polish_steps`` the Newton
    steps kept, ``runs`` the solver runs (the first and its restarts).
    """

    x: np.ndarray
    fun: float
    grad: np.ndarray
    c_eq: np.ndarray
    J_eq: np.ndarray
    c_ineq: np.ndarray
    J_ineq: np.ndarray
    kkt: KKTReport
    success: bool
    message: str
    nit: int
    nfev: int
    ngev: int
    solver_nfev: int
    solver_njev: int
    restoration_steps: int
    wall: float
    multipliers: np.ndarray | None = field(default=None, repr=False)
    gradient_accuracy: float = 0.0
    gradient_tol: float = 0.0
    criterion: str = "gradient_tol"
    polish_steps: int = 0
    runs: int = 1


class _Memo:
    """The last few (x -> value, gradient) of one callable, and how many distinct points it saw."""

    def __init__(self, fn: Callable[[np.ndarray], Any]) -> None:
        self.fn = fn
        self.points = 0
        self._seen: dict[bytes, Any] = {}

    def __call__(self, x: np.ndarray) -> Any:
        k = np.asarray(x, dtype=float).tobytes()
        if k not in self._seen:
            if len(self._seen) > 16:
                self._seen.pop(next(iter(self._seen)))
            self._seen[k] = self.fn(np.array(x, dtype=float))
            self.points += 1
        return self._seen[k]


def _pair(f: Fn | None, J: Fn | None, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(values, Jacobian) of a constraint block at x; empty (0,), (0, n) without one."""
    if f is None or J is None:
        return np.zeros(0), np.zeros((0, x.size))
    c = np.atleast_1d(np.asarray(f(x), dtype=float))
    return c, np.asarray(J(x), dtype=float).reshape(c.size, x.size)


def minimise(
    nlp: NLP,
    method: str = "SLSQP",
    tol: float = 1e-12,
    maxiter: int = 200,
    restore: bool = True,
    active_tol: float = 1e-8,
    gradient_tol: float = 1e-6,
    restarts: int = 2,
    reference: NLP | None = None,
    residual_tol: float = 1e-10,
    polish_steps: int = 3,
) -> NLPSolution:
    """Solve ``nlp`` with ``scipy.optimize.minimize`` (``"SLSQP"`` or ``"trust-constr"``); see the module docstring.

    The answer must reach the scaled projected gradient of :func:`~.accuracy.certified_tolerance`:
    ``gradient_tol``, or 10 times the gradient's estimated error where that is larger (estimated at the
    first answer, and again at the last if it moved, against ``reference``: the same problem evaluated less
    accurately; without one the gradients are taken as exact to rounding).  While it does not, the answer
    is polished by at most ``polish_steps`` Newton steps on the active set (:func:`~.polish.newton_kkt_step`,
    gradients only: a line search on values known to rtol cannot take the last digits), each kept only if
    it lowers the projected gradient and keeps the constraint residual within ``residual_tol`` (or the
    residual before); then the solver is restarted from there, at most ``restarts`` times and while that
    lowers the projected gradient.  Counts and wall time add up over the runs.
    """
    t0 = time.perf_counter()
    lo, hi = np.asarray(nlp.lower, dtype=float), np.asarray(nlp.upper, dtype=float)
    fun, grad = _Memo(nlp.fun), _Memo(nlp.grad)
    memo = {
        k: _Memo(f) if f is not None else None
        for k, f in (("eq", nlp.eq), ("eq_jac", nlp.eq_jac), ("ineq", nlp.ineq), ("ineq_jac", nlp.ineq_jac))
    }
    eq, eq_jac, ineq, ineq_jac = memo["eq"], memo["eq_jac"], memo["ineq"], memo["ineq_jac"]
    width = hi - lo
    x = np.asarray(nlp.x0, dtype=float)
    best: _Point | None = None
    accuracy, target, criterion = 0.0, float(gradient_tol), "gradient_tol"
    totals = np.zeros(5, dtype=int)  # nit, solver nfev, solver njev, restoration steps, polishing steps
    runs = 0
    x_acc = x

    def point(x: np.ndarray) -> _Point:
        f, g = float(fun(x)), np.asarray(grad(x), dtype=float)
        (ce, Je), (ci, Ji) = _pair(eq, eq_jac, x), _pair(ineq, ineq_jac, x)
        rep = kkt_check(g, x, lo, hi, ce, Je, ci, Ji, x_scale=width, f_scale=abs(f) or 1.0, active_tol=active_tol)
        return _Point(x, f, g, ce, Je, ci, Ji, rep)

    for k in range(1 + max(0, restarts)):  # a restart asks for more digits of f: its steps are small
        res, lam, x = _run(
            method, x, lo, hi, fun, grad, eq, eq_jac, ineq, ineq_jac, tol if k == 0 else tol * 1e-2, maxiter
        )
        runs += 1
        if method != "SLSQP":  # an interior point stops ~sqrt(barrier) inside an active bound: put it on the bound
            x = _snap(x, np.asarray(grad(x), dtype=float), lo, hi, width)
        steps = 0
        if restore:
            x, steps = _restore(x, lo, hi, width, eq, eq_jac, ineq, ineq_jac, active_tol)
        totals += (int(getattr(res, "nit", 0)), int(getattr(res, "nfev", 0)), int(getattr(res, "njev", 0)), steps, 0)
        cand = point(x)
        if best is not None and not cand.rep.projected_gradient_scaled < best.rep.projected_gradient_scaled:
            break  # no better than the last run: keep that one
        best = cand._replace(success=bool(res.success), message=str(res.message), lam=lam)
        if k == 0 and reference is not None:
            accuracy, x_acc = _accuracy(best, reference, width), best.x
            target, criterion = certified_tolerance(gradient_tol, accuracy)
        if best.rep.projected_gradient_scaled <= target or best.rep.residual > 0.5:
            break
        best, n_polish, n_restore = _polish(
            best, point, grad, eq_jac, ineq_jac, lo, hi, width, eq, ineq, active_tol, target, residual_tol, polish_steps
        )
        totals[3:] += (n_restore, n_polish)
        x = best.x
        if best.rep.projected_gradient_scaled <= target:
            break
    assert best is not None
    if reference is not None and np.max(np.abs(best.x - x_acc) / width) > 1e-6:  # moved since: estimate it there
        accuracy = _accuracy(best, reference, width)
        target, criterion = certified_tolerance(gradient_tol, accuracy)
    return NLPSolution(
        best.x,
        best.f,
        best.g,
        best.ce,
        best.Je,
        best.ci,
        best.Ji,
        best.rep,
        best.success,
        best.message,
        int(totals[0]),
        fun.points,
        grad.points,
        int(totals[1]),
        int(totals[2]),
        int(totals[3]),
        time.perf_counter() - t0,
        best.lam,
        gradient_accuracy=accuracy,
        gradient_tol=target,
        criterion=criterion,
        polish_steps=int(totals[4]),
        runs=runs,
    )


class _Point(NamedTuple):
    """A point with its values, Jacobians and KKT report (and the solver's word on the run that gave it)."""

    x: np.ndarray
    f: float
    g: np.ndarray
    ce: np.ndarray
    Je: np.ndarray
    ci: np.ndarray
    Ji: np.ndarray
    rep: KKTReport
    success: bool = False
    message: str = ""
    lam: np.ndarray | None = None


def _multipliers(rep: KKTReport) -> np.ndarray:
    """The KKT check's multipliers of every constraint row (equalities, then inequalities; 0 when inactive)."""
    return np.concatenate([rep.multipliers_eq, rep.multipliers_ineq])


def _accuracy(p: _Point, reference: NLP, width: np.ndarray) -> float:
    """The scaled Lagrangian gradient's estimated error at ``p``: against ``reference``'s gradients there."""
    g_ref = np.asarray(reference.grad(p.x), dtype=float)
    J = np.vstack([p.Je, p.Ji])
    J_ref = np.vstack(
        [_pair(reference.eq, reference.eq_jac, p.x)[1], _pair(reference.ineq, reference.ineq_jac, p.x)[1]]
    )
    return lagrangian_gradient_error(p.g, J, g_ref, J_ref, _multipliers(p.rep), width, abs(p.f) or 1.0)


def _polish(
    p: _Point,
    point: Callable[[np.ndarray], _Point],
    grad: _Memo,
    eq_jac: _Memo | None,
    ineq_jac: _Memo | None,
    lo: np.ndarray,
    hi: np.ndarray,
    width: np.ndarray,
    eq: _Memo | None,
    ineq: _Memo | None,
    active_tol: float,
    target: float,
    residual_tol: float,
    steps: int,
) -> tuple[_Point, int, int]:
    """At most ``steps`` Newton steps on the active set from ``p`` (:func:`~.polish.newton_kkt_step`), each restored
    onto the constraints and kept while it lowers the projected gradient; (the point, steps kept, restorations)."""
    kept = restored = 0
    for _ in range(steps):
        rep = p.rep
        if rep.projected_gradient_scaled <= target:
            break
        y, fs = _multipliers(rep), abs(p.f) or 1.0
        active = np.zeros(p.x.size, dtype=bool)
        active[list(rep.active_lower) + list(rep.active_upper)] = True
        rows = np.concatenate([np.ones(p.ce.size, dtype=bool), np.isin(np.arange(p.ci.size), rep.active_ineq)])
        A = np.vstack([p.Je, p.Ji])[rows] * width

        def lagrangian_grad(x: np.ndarray, y: np.ndarray = y, fs: float = fs) -> np.ndarray:
            J = np.vstack([_pair(eq, eq_jac, x)[1], _pair(ineq, ineq_jac, x)[1]])
            return (np.asarray(grad(x), dtype=float) - J.T @ y) * width / fs

        step = newton_kkt_step(p.x, lagrangian_grad, A, ~active, lo, hi)
        if step is None:
            break
        x, n = _restore(np.clip(p.x + step[0], lo, hi), lo, hi, width, eq, eq_jac, ineq, ineq_jac, active_tol)
        cand = point(x)
        if not (
            cand.rep.projected_gradient_scaled < rep.projected_gradient_scaled
            and cand.rep.residual <= max(residual_tol, rep.residual)
        ):
            break
        p, kept, restored = cand._replace(success=p.success, message=p.message, lam=p.lam), kept + 1, restored + n
    return p, kept, restored


def _run(
    method: str,
    x0: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    fun: _Memo,
    grad: _Memo,
    eq: _Memo | None,
    eq_jac: _Memo | None,
    ineq: _Memo | None,
    ineq_jac: _Memo | None,
    tol: float,
    maxiter: int,
) -> tuple[Any, np.ndarray | None, np.ndarray]:
    """One solver run from ``x0`` in scaled units; (its result, its multipliers in ``grad f = J^T lam`` units, x)."""
    from scipy.optimize import minimize

    n, width = lo.size, hi - lo
    f0 = abs(float(fun(x0)))
    fs = f0 if f0 > 0 else 1.0

    def x_of(z: np.ndarray) -> np.ndarray:
        return np.clip(lo + width * z, lo, hi)

    def obj(z: np.ndarray) -> float:
        return float(fun(x_of(z))) / fs

    def jac(z: np.ndarray) -> np.ndarray:
        return np.asarray(grad(x_of(z)), dtype=float) * width / fs

    def cons(c: _Memo, J: _Memo) -> tuple[Callable[[np.ndarray], np.ndarray], Callable[[np.ndarray], np.ndarray]]:
        return (lambda z: np.atleast_1d(np.asarray(c(x_of(z)), dtype=float))), (
            lambda z: _pair(c, J, x_of(z))[1] * width
        )

    z0 = (x0 - lo) / width
    kinds = [(k, c, J) for k, c, J in (("eq", eq, eq_jac), ("ineq", ineq, ineq_jac)) if c is not None and J is not None]
    if method == "SLSQP":
        cl = [{"type": k, "fun": cons(c, J)[0], "jac": cons(c, J)[1]} for k, c, J in kinds]
        res = minimize(
            obj,
            z0,
            jac=jac,
            bounds=[(0.0, 1.0)] * n,
            constraints=cl,
            method="SLSQP",
            options={"ftol": tol, "maxiter": maxiter},
        )
        lam = getattr(res, "multipliers", None)
        lam = None if lam is None else np.asarray(lam, dtype=float) * fs
    else:
        from scipy.optimize import BFGS, Bounds, NonlinearConstraint

        cl = [
            NonlinearConstraint(cons(c, J)[0], 0.0, 0.0 if k == "eq" else np.inf, jac=cons(c, J)[1], hess=BFGS())
            for k, c, J in kinds
        ]
        res = minimize(
            obj,
            z0,
            jac=jac,
            hess=BFGS(),
            bounds=Bounds(np.zeros(n), np.ones(n)),
            constraints=cl,
            method="trust-constr",
            options={"gtol": tol, "xtol": tol, "barrier_tol": tol, "maxiter": maxiter},
        )
        vs = [np.atleast_1d(v) for v in list(getattr(res, "v", []))[: len(kinds)]]  # (then the bounds')
        lam = -np.concatenate(vs) * fs if vs else None  # trust-constr's L = f + v^T c
    return res, lam, x_of(np.asarray(res.x, dtype=float))


def _snap(
    x: np.ndarray, g: np.ndarray, lo: np.ndarray, hi: np.ndarray, width: np.ndarray, within: float = 1e-5
) -> np.ndarray:
    """``x`` with the variables within ``within`` bound widths of a bound the objective's gradient pushes against
    moved onto it (the active set an interior-point method approaches but does not reach)."""
    x = x.copy()
    at_lo = (x - lo <= within * width) & (g > 0)
    at_hi = (hi - x <= within * width) & (g < 0)
    x[at_lo], x[at_hi] = lo[at_lo], hi[at_hi]
    return x


def _restore(
    x: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    width: np.ndarray,
    eq: Fn | None,
    eq_jac: Fn | None,
    ineq: Fn | None,
    ineq_jac: Fn | None,
    active_tol: float,
    steps: int = 4,
) -> tuple[np.ndarray, int]:
    """Gauss-Newton steps onto the equalities and active (or violated) inequalities, over the free variables.

    A step is the minimum-norm one (in bound-width units) that zeroes the linearised rows; it is kept only if
    the constraint residual decreases (trial points cost values only).  Returns the point and the steps kept.
    """
    n = x.size

    def values(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ce = np.atleast_1d(np.asarray(eq(p), float)) if eq is not None else np.zeros(0)
        ci = np.atleast_1d(np.asarray(ineq(p), float)) if ineq is not None else np.zeros(0)
        return ce, ci

    kept = 0
    ce, ci = values(x)
    for _ in range(steps):
        r0 = constraint_residual(x, lo, hi, ce, ci)
        free = (x - lo > active_tol * width) & (hi - x > active_tol * width)
        act = ci <= active_tol
        if r0 == 0.0 or not free.any() or not (ce.size or act.any()):
            break
        Je = np.asarray(eq_jac(x), float).reshape(ce.size, n) if ce.size and eq_jac is not None else np.zeros((0, n))
        Ji = (
            np.asarray(ineq_jac(x), float).reshape(ci.size, n) if ci.size and ineq_jac is not None else np.zeros((0, n))
        )
        A = np.vstack([Je, Ji[act]]) * width
        b = -np.concatenate([ce, ci[act]])
        dz = np.zeros(n)
        dz[free] = np.linalg.lstsq(A[:, free], b, rcond=None)[0]
        trial = np.clip(x + dz * width, lo, hi)
        ce2, ci2 = values(trial)
        if not constraint_residual(trial, lo, hi, ce2, ci2) < r0:
            break
        x, ce, ci, kept = trial, ce2, ci2, kept + 1
    return x, kept
