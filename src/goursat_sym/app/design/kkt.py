"""First-order optimality (KKT) of a point of a bound- and constraint-limited minimisation, from its gradients.

For ``min f(x)`` subject to ``c_eq(x) = 0``, ``c_in(x) >= 0`` and ``lower <= x <= upper``, the
Lagrangian gradient is ``r = grad f - J_eq^T lam - J_A^T mu - nu_lower + nu_upper`` over the
active inequalities A and the active bounds.  :func:`kkt_check` estimates the multipliers by
bounded least squares (``lam`` free, ``mu, nu >= 0``; :func:`scipy.optimize.lsq_linear`) and
reports ``|r|_2``, the norm of the gradient of the Lagrangian projected on the bound-active set
(at a lower bound only a negative component counts, at an upper one only a positive one).  The
estimate is made in scaled units, ``x`` in units of ``x_scale`` and ``f`` of ``f_scale``, where the
norm is also reported (``projected_gradient_scaled``): that one is independent of the units.

>>> import numpy as np
>>> rep = kkt_check(np.array([-2.0, 0.0]), np.array([1.0, 3.0]), lower=np.array([0.0, 0.0]),
...                 upper=np.array([1.0, 5.0]))
>>> rep.projected_gradient, rep.active_upper, rep.residual
(0.0, (0,), 0.0)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["KKTReport", "kkt_check", "constraint_residual"]


@dataclass(frozen=True)
class KKTReport:
    """The constraint residual, the projected Lagrangian gradient and the multipliers estimated at a point.

    ``multipliers_eq`` (free sign) and ``multipliers_ineq`` (>= 0, zero on inactive rows) are in
    the units of ``f`` over those of the constraints: ``grad f = J_eq^T lam + J_in^T mu`` on the
    free variables; ``multipliers_lower``/``multipliers_upper`` (>= 0, zero off the bound) are the
    bounds', d f_min / d bound up to sign, in the units of ``f`` per unit of the variable.
    ``active_lower``/``active_upper`` are indices of the variables at a bound, ``active_ineq`` those
    of the active inequality rows.
    """

    residual: float
    projected_gradient: float
    projected_gradient_scaled: float
    multipliers_eq: np.ndarray
    multipliers_ineq: np.ndarray
    multipliers_lower: np.ndarray
    multipliers_upper: np.ndarray
    active_lower: tuple[int, ...]
    active_upper: tuple[int, ...]
    active_ineq: tuple[int, ...]

    def ok(self, residual_tol: float = 1e-10, gradient_tol: float = 1e-6) -> bool:
        """Residual and scaled projected gradient both within their tolerances."""
        return bool(self.residual <= residual_tol and self.projected_gradient_scaled <= gradient_tol)


def constraint_residual(
    x: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    c_eq: np.ndarray | None = None,
    c_ineq: np.ndarray | None = None,
) -> float:
    """max(|c_eq|, -c_in where negative, distance outside the bounds); 0 at a feasible point.

    >>> constraint_residual(np.array([1.5]), np.array([0.0]), np.array([1.0]), np.array([1e-3]), np.array([0.2]))
    0.5
    """
    parts = [
        0.0,
        float(np.max(np.maximum(lower - x, 0.0), initial=0.0)),
        float(np.max(np.maximum(x - upper, 0.0), initial=0.0)),
    ]
    if c_eq is not None and np.size(c_eq):
        parts.append(float(np.max(np.abs(c_eq))))
    if c_ineq is not None and np.size(c_ineq):
        parts.append(float(np.max(np.maximum(-np.asarray(c_ineq), 0.0))))
    return max(parts)


def kkt_check(
    grad: np.ndarray,
    x: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    c_eq: np.ndarray | None = None,
    J_eq: np.ndarray | None = None,
    c_ineq: np.ndarray | None = None,
    J_ineq: np.ndarray | None = None,
    *,
    x_scale: np.ndarray | None = None,
    f_scale: float = 1.0,
    active_tol: float = 1e-8,
) -> KKTReport:
    """The KKT report of ``x`` for ``min f`` (``grad`` = grad f at x); see the module docstring.

    Parameters
    ----------
    grad, x, lower, upper : arrays (n,)
        Gradient of the objective (to minimise), the point and its bounds (+-inf: none).
    c_eq, J_eq, c_ineq, J_ineq : arrays (m,), (m, n)
        Constraint values and Jacobians (``c_ineq >= 0`` is feasible).
    x_scale, f_scale : array (n,), float
        Units of the variables and of the objective for the scaled norm and the estimate (default 1).
    active_tol : float
        A bound is active within ``active_tol * x_scale``, an inequality when ``c <= active_tol``.
    """
    x = np.asarray(x, dtype=float)
    n = x.size
    g = np.asarray(grad, dtype=float)
    w = np.ones(n) if x_scale is None else np.asarray(x_scale, dtype=float)
    fs = float(f_scale) if f_scale else 1.0
    ce = np.zeros(0) if c_eq is None else np.atleast_1d(np.asarray(c_eq, dtype=float))
    Je = np.zeros((ce.size, n)) if J_eq is None else np.asarray(J_eq, dtype=float).reshape(ce.size, n)
    ci = np.zeros(0) if c_ineq is None else np.atleast_1d(np.asarray(c_ineq, dtype=float))
    Ji = np.zeros((ci.size, n)) if J_ineq is None else np.asarray(J_ineq, dtype=float).reshape(ci.size, n)
    lo_act = tuple(int(i) for i in np.nonzero(x - lower <= active_tol * w)[0])
    hi_act = tuple(int(i) for i in np.nonzero(upper - x <= active_tol * w)[0] if i not in lo_act)
    in_act = tuple(int(i) for i in np.nonzero(ci <= active_tol)[0])
    # columns, scaled: d/dz = w * d/dx, objective / fs
    cols = [Je.T * w[:, None] / fs, Ji[list(in_act)].T * w[:, None] / fs]
    eye = np.eye(n)
    cols += [eye[:, list(lo_act)], -eye[:, list(hi_act)]]
    M = np.hstack(cols) if any(c.size for c in cols) else np.zeros((n, 0))
    b = g * w / fs
    k_eq, k_in = ce.size, len(in_act)
    y = np.zeros(M.shape[1])
    if M.shape[1]:
        from scipy.optimize import lsq_linear

        lb = np.concatenate([np.full(k_eq, -np.inf), np.zeros(M.shape[1] - k_eq)])
        sol = lsq_linear(M, b, bounds=(lb, np.full(M.shape[1], np.inf)), method="bvls", tol=1e-15)
        y = sol.x
    r_scaled = b - M @ y
    r = r_scaled * fs / w
    mu = np.zeros(ci.size)
    mu[list(in_act)] = y[k_eq : k_eq + k_in]
    nu_lo, nu_hi = np.zeros(n), np.zeros(n)
    nu_lo[list(lo_act)] = y[k_eq + k_in : k_eq + k_in + len(lo_act)] * fs / w[list(lo_act)]
    nu_hi[list(hi_act)] = y[k_eq + k_in + len(lo_act) :] * fs / w[list(hi_act)]
    return KKTReport(
        residual=constraint_residual(x, lower, upper, ce, ci),
        projected_gradient=float(np.linalg.norm(r)),
        projected_gradient_scaled=float(np.linalg.norm(r_scaled)),
        multipliers_eq=y[:k_eq].copy(),
        multipliers_ineq=mu,
        multipliers_lower=nu_lo,
        multipliers_upper=nu_hi,
        active_lower=lo_act,
        active_upper=hi_act,
        active_ineq=in_act,
    )
