"""The residuals of a fit and their exact Jacobian.

* Points at given (u, v): r_i = Q S(u_i, v_i) + b - X_i (3 per point; Q = I, b = 0 without a rigid motion).
  dr/dx = Q dS/dx, dr/dh = Q dS/dh, dr/d omega = -Q [S]_x J_r(omega), dr/db = I (:mod:`.rigid`).
* A cloud (variable projection): the points are taken to the surface's frame, y_i = Q^T (X_i - b), each is
  matched to its foot point (:mod:`.foot`, warm-started from the last ones) and r_i is its signed distance
  m_i . (y_i - S_i).  By the envelope theorem (the foot point minimises the distance) the foot point's own
  motion drops out: dr/dx = -m . dS_foot/dx, where a foot point held at a u or v end or on a fold also moves
  with it (S_u du_end/dx, S_v dv_end/dx, S_u dfold/dx), dr/d omega = m . Q^T [X - b]_x J_r(-omega) and
  dr/db = -Q m.

dS/dx and dS/dh at fixed (u, v) come from :func:`goursat_sym.runtime.shape_gradient.shape_sensitivity`.
"""

from __future__ import annotations

import numpy as np

from ...runtime.shape import shape_of
from ...runtime.shape_gradient import shape_sensitivity
from .foot import Feet, nearest
from .problem import Problem, State
from .rigid import d_rotate, d_rotate_back

__all__ = ["UVResiduals", "CloudResiduals"]


class _Cached:
    """Residuals and Jacobian at the last z (the solver asks for both at one point)."""

    def __init__(self, problem: Problem, X: np.ndarray) -> None:
        self.problem, self.X = problem, X
        self._z: bytes | None = None
        self._r: np.ndarray | None = None
        self._J: np.ndarray | None = None
        self.state: State | None = None

    def _at(self, z: np.ndarray) -> None:
        key = np.asarray(z, dtype=float).tobytes()
        if key != self._z:
            self._z, self._J = key, None
            self.state = self.problem.state(np.asarray(z, dtype=float))
            self._r = self._residuals(self.state)

    def residuals(self, z: np.ndarray) -> np.ndarray:
        self._at(z)
        assert self._r is not None
        return self._r

    def jacobian(self, z: np.ndarray) -> np.ndarray:
        self._at(z)
        if self._J is None:
            assert self.state is not None
            self._J = self._jacobian(self.state)
        return self._J

    def _residuals(self, st: State) -> np.ndarray:
        raise NotImplementedError

    def _jacobian(self, st: State) -> np.ndarray:
        raise NotImplementedError

    def _columns(
        self, st: State, d_x: np.ndarray, d_h: np.ndarray, d_rot: np.ndarray | None, d_b: np.ndarray | None
    ) -> np.ndarray:
        """The Jacobian (n_residuals, n_unknowns) from its parts: rows of d_x (n_var, m), d_h (m,), (m, 3) each."""
        cols = list(d_x)
        if self.problem.fit_h:
            cols.append(d_h)
        if self.problem.rigid:
            assert d_rot is not None and d_b is not None
            cols += list(d_rot.T) + list(d_b.T)
        return np.ascontiguousarray(np.stack(cols, axis=1))


class UVResiduals(_Cached):
    """r = Q S(u, v) + b - X at given (u, v) (module docstring)."""

    def __init__(self, problem: Problem, X: np.ndarray, u: np.ndarray, v: np.ndarray) -> None:
        super().__init__(problem, X)
        self.u, self.v = u, v
        self._S: np.ndarray | None = None

    def _residuals(self, st: State) -> np.ndarray:
        self._S = S = np.asarray(shape_of(st.compiled).points(self.u, self.v, st.h)).reshape(-1, 3)
        return (S @ st.Q.T + st.translation - self.X).ravel()

    def _jacobian(self, st: State) -> np.ndarray:
        Q = st.Q
        d_h, d_x = _sensitivity(self.problem, st, self.u, self.v)
        d_x = (d_x @ Q.T).reshape(len(d_x), 3 * len(self.u))
        d_h = (d_h @ Q.T).ravel()
        d_rot = d_b = None
        if self.problem.rigid:
            assert self._S is not None
            d_rot = d_rotate(st.omega, self._S).reshape(-1, 3)  # rows: point i, coordinate j
            d_b = np.tile(np.eye(3), (len(self.u), 1))
        return self._columns(st, d_x, d_h, d_rot, d_b)

    def points_uv(self) -> tuple[np.ndarray, np.ndarray]:
        return self.u, self.v


class CloudResiduals(_Cached):
    """Signed distances of a cloud to its foot points (module docstring)."""

    def __init__(self, problem: Problem, X: np.ndarray) -> None:
        super().__init__(problem, X)
        self.feet: Feet | None = None

    def surface_frame(self, st: State) -> np.ndarray:
        """The points in the surface's frame, Q^T (X - b)."""
        return (self.X - st.translation) @ st.Q

    def _residuals(self, st: State) -> np.ndarray:
        self.feet = nearest(st.surface, st.h, self.surface_frame(st), self.feet)
        return self.feet.distance.copy()

    def _jacobian(self, st: State) -> np.ndarray:
        ft = self.feet
        assert ft is not None
        d_h, d_x = _sensitivity(self.problem, st, ft.u, ft.v)
        if len(d_x):
            d_x = d_x + _held_motion(st, ft)
        m = ft.direction
        dr_x = -np.einsum("kij,ij->ki", d_x, m)
        dr_h = -np.einsum("ij,ij->i", d_h, m)
        d_rot = d_b = None
        if self.problem.rigid:
            d_rot = np.einsum("ij,ijk->ik", m, d_rotate_back(st.omega, self.X - st.translation))
            d_b = -(m @ st.Q.T)
        return self._columns(st, dr_x, dr_h, d_rot, d_b)

    def points_uv(self) -> tuple[np.ndarray, np.ndarray]:
        assert self.feet is not None
        return self.feet.u, self.feet.v


def _sensitivity(problem: Problem, st: State, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(dS/dh, dS/dx) at (u, v); zeros when only the rigid motion is fitted (no sensitivity kernels needed)."""
    if problem.fit_h or problem.params:
        return shape_sensitivity(st.compiled, st.motion, u, v, st.h, "fit")
    return np.zeros((len(u), 3)), np.zeros((0, len(u), 3))


def _held_motion(st: State, ft: Feet) -> np.ndarray:
    """S_u du_bound/dx + S_v dv_bound/dx at foot points held at a moving end or fold: shape (n_var, n, 3)."""
    mo = st.motion
    out = np.zeros((len(mo.names), len(ft.u), 3))
    rate_u = np.zeros((len(mo.names), len(ft.u)))
    rate_u[:, ft.at_u == -1] = mo.u_ends[:, [0]]
    rate_u[:, ft.at_u == 1] = mo.u_ends[:, [1]]
    on_fold = ft.at_u == 2
    if on_fold.any():
        rate_u[:, on_fold] = mo.folds[:, ft.fold[on_fold]]
    rate_v = np.zeros_like(rate_u)
    rate_v[:, ft.at_v == -1] = mo.v_ends[:, [0]]
    rate_v[:, ft.at_v == 1] = mo.v_ends[:, [1]]
    out += rate_u[:, :, None] * ft.T.S_u[None] + rate_v[:, :, None] * ft.T.S_v[None]
    return out
