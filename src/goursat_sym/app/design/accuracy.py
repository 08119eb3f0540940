"""How accurately the gradients are known, and so which stationarity a KKT check can certify.

The design quantities come from adaptive quadratures at a relative accuracy ``rtol``; their
gradients (exact derivatives, integrated to the same ``rtol``) are known to some error too.  The
scaled projected gradient of the Lagrangian (:class:`~.kkt.KKTReport`) cannot be certified below
that error: a ``gradient_tol`` under it is met or missed by rounding (Numba compiles the kernels for
the host CPU, and AVX-512 Intel and AMD differ in the last bits, which move SLSQP's path).

:func:`lagrangian_gradient_error` estimates the error from the same problem evaluated a second time
at a lower accuracy (energies at ``10 rtol``, :func:`~.solve.solve`): the difference of the two scaled
Lagrangian gradients, with the same multipliers, is about the error of the less accurate one, so an
upper estimate of the error at ``rtol`` (the error falls with ``rtol``; why not a tighter reference:
``docs/design-notes.md``).  A rounding floor (machine epsilon times the terms' size) keeps the estimate
positive for closed forms.

:func:`certified_tolerance` is the tolerance a result is judged by: the requested ``gradient_tol``
when it is at least :data:`ACCURACY_FACTOR` times the estimated error (the computed projected
gradient is then within 10 % of the true one at the tolerance), else that multiple, and the result
says which (``criterion``).

>>> certified_tolerance(1e-8, 4e-11), certified_tolerance(1e-12, 5e-11)
((1e-08, 'gradient_tol'), (5e-10, 'gradient accuracy'))
"""

from __future__ import annotations

import numpy as np

__all__ = ["ACCURACY_FACTOR", "lagrangian_gradient_error", "certified_tolerance"]

#: A tolerance is resolved by the gradient when it is at least this multiple of the gradient's estimated error.
ACCURACY_FACTOR = 10.0


def _scaled_lagrangian(
    grad: np.ndarray, J: np.ndarray, y: np.ndarray, x_scale: np.ndarray, f_scale: float
) -> tuple[np.ndarray, float]:
    """(grad f - J^T y) in scaled units (variables in ``x_scale``, objective in ``f_scale``), and its terms' size."""
    g = np.asarray(grad, dtype=float) * x_scale / f_scale
    c = (J.T @ y) * x_scale / f_scale if J.size else np.zeros_like(g)
    return g - c, float(np.linalg.norm(g) + np.linalg.norm(c))


def lagrangian_gradient_error(
    grad: np.ndarray,
    J: np.ndarray,
    grad_ref: np.ndarray,
    J_ref: np.ndarray,
    y: np.ndarray,
    x_scale: np.ndarray,
    f_scale: float,
) -> float:
    """Estimated error of the scaled Lagrangian gradient: the norm of its difference from a less accurate evaluation.

    Parameters
    ----------
    grad, J : arrays (n,), (m, n)
        Objective gradient and the constraints' Jacobian (equalities, then inequalities) at the point.
    grad_ref, J_ref : arrays (n,), (m, n)
        The same at the same point, evaluated at a lower accuracy (e.g. 10 times the rtol).
    y : array (m,)
        The multipliers (``grad f = J^T y`` at a KKT point; zero for the inactive rows).
    x_scale, f_scale : array (n,), float
        The KKT check's units (bound widths; ``|f|`` at the point).

    >>> g, J = np.array([1.0, 2.0]), np.array([[1.0, 0.0]])
    >>> err = lagrangian_gradient_error(g, J, g + [0.0, 1e-9], J, np.array([1.0]), np.ones(2), 1.0)
    >>> abs(err - 1e-9) < 1e-14       # the difference, and the rounding floor 4 eps (|g| + |J^T y|)
    True
    """
    w = np.asarray(x_scale, dtype=float)
    fs = float(f_scale) if f_scale else 1.0
    yv = np.asarray(y, dtype=float)
    a, size = _scaled_lagrangian(grad, np.asarray(J, dtype=float).reshape(yv.size, w.size), yv, w, fs)
    b, _ = _scaled_lagrangian(grad_ref, np.asarray(J_ref, dtype=float).reshape(yv.size, w.size), yv, w, fs)
    return float(np.linalg.norm(a - b)) + 4.0 * float(np.finfo(float).eps) * size


def certified_tolerance(gradient_tol: float, accuracy: float) -> tuple[float, str]:
    """The scaled projected gradient a result must reach, and which criterion that is.

    ``(gradient_tol, "gradient_tol")`` when ``gradient_tol >= ACCURACY_FACTOR * accuracy``, else
    ``(ACCURACY_FACTOR * accuracy, "gradient accuracy")``: a tolerance the gradient cannot resolve is
    raised to what it can.
    """
    floor = ACCURACY_FACTOR * float(accuracy)
    return (float(gradient_tol), "gradient_tol") if gradient_tol >= floor else (floor, "gradient accuracy")
