"""A rigid motion x -> Q(omega) x + b (omega a rotation vector) and its derivatives.

Q(omega) = exp([omega]_x) (Rodrigues).  With the right Jacobian J_r(omega) = I - (1 - cos t) / t^2 [omega]_x
+ (t - sin t) / t^3 [omega]_x^2 (t = |omega|), Q(omega + delta) = Q(omega) exp([J_r delta]_x) + O(delta^2), so

    d(Q a)/d omega   = -Q [a]_x J_r(omega)
    d(Q^T a)/d omega =  Q^T [a]_x J_r(-omega)      (Q(omega)^T = Q(-omega))

>>> import numpy as np
>>> bool(np.allclose(rotation(np.array([0.0, 0.0, np.pi / 2])) @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]))
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["RIGID_NAMES", "RigidMotion", "skew", "rotation", "right_jacobian", "d_rotate", "d_rotate_back"]

#: The unknowns of a rigid motion: the rotation vector's components and the translation's.
RIGID_NAMES = ("rot_x", "rot_y", "rot_z", "t_x", "t_y", "t_z")


def skew(a: np.ndarray) -> np.ndarray:
    """[a]_x for rows a (..., 3): shape (..., 3, 3), [a]_x b = a x b."""
    a = np.asarray(a, dtype=float)
    z = np.zeros(a.shape[:-1])
    x, y, w = a[..., 0], a[..., 1], a[..., 2]
    return np.stack([np.stack([z, -w, y], -1), np.stack([w, z, -x], -1), np.stack([-y, x, z], -1)], -2)


def _coefficients(t: float) -> tuple[float, float, float, float]:
    """sin t / t, (1 - cos t) / t^2, (t - sin t) / t^3 (series below t = 1e-4)."""
    if t < 1e-4:
        t2 = t * t
        return 1 - t2 / 6, 0.5 - t2 / 24, 1 / 6 - t2 / 120, t2
    return math.sin(t) / t, (1 - math.cos(t)) / (t * t), (t - math.sin(t)) / t**3, t * t


def rotation(omega: np.ndarray) -> np.ndarray:
    """Q(omega) = I + sin t / t [omega]_x + (1 - cos t) / t^2 [omega]_x^2, shape (3, 3)."""
    w = np.asarray(omega, dtype=float)
    a, b, _, _ = _coefficients(float(np.linalg.norm(w)))
    K = skew(w)
    return np.eye(3) + a * K + b * (K @ K)


def right_jacobian(omega: np.ndarray) -> np.ndarray:
    """J_r(omega), shape (3, 3) (module docstring)."""
    w = np.asarray(omega, dtype=float)
    _, b, c, _ = _coefficients(float(np.linalg.norm(w)))
    K = skew(w)
    return np.eye(3) - b * K + c * (K @ K)


def d_rotate(omega: np.ndarray, a: np.ndarray) -> np.ndarray:
    """d(Q(omega) a_i)/d omega for rows a (n, 3): shape (n, 3, 3) (row i: the 3 x 3 Jacobian of point i)."""
    Q, J = rotation(omega), right_jacobian(omega)
    return -np.einsum("jk,nkl,lm->njm", Q, skew(a), J)


def d_rotate_back(omega: np.ndarray, a: np.ndarray) -> np.ndarray:
    """d(Q(omega)^T a_i)/d omega for rows a (n, 3): shape (n, 3, 3)."""
    Q, J = rotation(omega), right_jacobian(-np.asarray(omega, dtype=float))
    return np.einsum("kj,nkl,lm->njm", Q, skew(a), J)


@dataclass(frozen=True)
class RigidMotion:
    """The placement of the surface in the points' frame: x_points = Q(rotation) x_surface + translation.

    Attributes
    ----------
    rotation : ndarray, shape (3,)
        Rotation vector (axis times angle, radians).
    translation : ndarray, shape (3,)
    """

    rotation: np.ndarray
    translation: np.ndarray

    @property
    def matrix(self) -> np.ndarray:
        """Q, shape (3, 3)."""
        return rotation(self.rotation)

    def apply(self, x: np.ndarray) -> np.ndarray:
        """Surface-frame points (n, 3) in the points' frame."""
        return np.asarray(x, dtype=float) @ self.matrix.T + self.translation

    def inverse(self, y: np.ndarray) -> np.ndarray:
        """Points-frame points (n, 3) in the surface's frame."""
        return (np.asarray(y, dtype=float) - self.translation) @ self.matrix
