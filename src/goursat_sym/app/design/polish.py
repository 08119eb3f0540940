"""A Newton step on the KKT conditions of the active set, from gradients alone: the last digits of a solve.

SLSQP stops when the objective stops changing (``ftol``); near a minimum the change is
``|projected gradient|^2 / (2 lambda)``, so on an objective known to ``rtol`` (an energy) its line
search cannot tell the last digits of stationarity apart and it stops at a projected gradient of
about ``sqrt(ftol)``, where exactly depending on the last bits (``docs/design-notes.md``).  The gradients
are more accurate than that (:mod:`.accuracy`), and
a Newton step that compares no values takes the rest.

:func:`newton_kkt_step`: on the variables off their active bounds, with the active constraint rows
``A`` (equalities and active inequalities, in scaled units) and the multipliers ``y`` of the KKT
check, the tangent space is the null space ``Z`` of ``A``; the reduced Hessian ``Z^T H Z`` of the
Lagrangian comes from forward differences of its exact gradient along the columns of ``Z`` (a step
of ``delta`` bound widths: the gradient's error over ``delta`` and ``delta`` times its third
derivative, both far below the Hessian's size), and the step is ``-Z (Z^T H Z)^-1 Z^T grad L``.
It is refused (None) where the reduced Hessian is not positive definite (not a minimum along the
constraints: the solver, not a Newton step, must move there) or the tangent space is empty (a
vertex).  The caller restores feasibility and keeps the step only if the projected gradient falls.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["newton_kkt_step"]


def _null_space(A: np.ndarray, n: int) -> np.ndarray:
    """Orthonormal basis (n, k) of the null space of A (m, n), by SVD with a relative rank tolerance."""
    if A.shape[0] == 0:
        return np.eye(n)
    _, s, vt = np.linalg.svd(A)
    rank = int(np.sum(s > 1e-12 * (s[0] if s.size else 1.0)))
    return vt[rank:].T


def newton_kkt_step(
    x: np.ndarray,
    lagrangian_grad: Callable[[np.ndarray], np.ndarray],
    A: np.ndarray,
    free: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    delta: float = 1e-4,
    max_step: float = 1e-2,
) -> tuple[np.ndarray, float] | None:
    """The Newton step (in the variables' units) on the tangent space of the active set, and the reduced Hessian's
    smallest eigenvalue; None where there is no tangent space or the reduced Hessian is not positive definite.

    Parameters
    ----------
    x : array (n,)
        The point.
    lagrangian_grad : callable
        ``x -> grad L`` in scaled units (variables in bound widths, objective over ``|f|``), multipliers fixed.
    A : array (m, n)
        The active constraints' Jacobian in scaled units (d c / d z).
    free : bool array (n,)
        The variables off their active bounds (the others stay).
    lower, upper : arrays (n,)
        Bounds (the scale is their width).
    delta, max_step : float
        The differencing step and the largest step taken, in bound widths.

    >>> lg = lambda x: np.array([2.0 * (x[0] - 0.3), 8.0 * (x[1] - 0.6)])   # grad of (x0-.3)^2 + 4 (x1-.6)^2
    >>> step, lam = newton_kkt_step(np.array([0.301, 0.6]), lg, np.zeros((0, 2)), np.ones(2, bool),
    ...                             np.zeros(2), np.ones(2))
    >>> np.round(step, 12).tolist(), round(lam, 6)
    ([-0.001, 0.0], 2.0)
    """
    x = np.asarray(x, dtype=float)
    width = upper - lower
    F = np.asarray(free, dtype=bool)
    Z = _null_space(np.asarray(A, dtype=float).reshape(-1, x.size)[:, F], int(F.sum()))
    k = Z.shape[1]
    if k == 0:
        return None
    r0 = np.asarray(lagrangian_grad(x), dtype=float)[F]
    H = np.zeros((k, k))
    for j in range(k):
        dz = np.zeros(x.size)
        dz[F] = delta * Z[:, j]
        trial = x + dz * width
        sign = 1.0
        if np.any(trial < lower) or np.any(trial > upper):  # the other side keeps inside the bounds
            trial, sign = x - dz * width, -1.0
        H[:, j] = sign * (Z.T @ (np.asarray(lagrangian_grad(trial), dtype=float)[F] - r0)) / delta
    H = 0.5 * (H + H.T)
    lam = float(np.linalg.eigvalsh(H)[0])
    if not lam > 0.0:
        return None
    t = -np.linalg.solve(H, Z.T @ r0)
    dz = np.zeros(x.size)
    dz[F] = Z @ t
    size = float(np.linalg.norm(dz))
    if size > max_step:
        dz *= max_step / size
    return dz * width, lam
