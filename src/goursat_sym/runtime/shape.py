"""The deformed shape: theta^eps(u, h), the U3 integral, z(v, h), points, meshes.

    S(u, v, h) = V1(v) f(u, h) e_r(theta) + int_{u0}^{u} U3 Gamma dt + z(v, h) e_z

* theta^eps(u, h) = theta^eps(u, 0) + int_{u0}^{u} eps D(t, h) dt, where the
  rest angle is exact (polar-angle increments, :mod:`goursat_sym.runtime.profile`)
  and D = |theta_u(h)| - |theta_u(0)| is generated in a cancellation-free
  form, integrated by :func:`goursat_sym.runtime.quadrature.cumulative` with
  breakpoints at junctions, folds and zeros of w.
* z(v, h) = V2(v) + int_{v_a}^{v} Dz, Dz = sqrt(V2'^2 - h V1'^2) - V2'.
* The U3 term is computed only for pieces with U3 != 0.

Per-h integrals are cached (a small LRU per surface).  The public calls run in
chunks of points (:func:`goursat_sym.runtime.chunks.map_points`: temporaries of
one chunk, results as from one call) after a check against the memory budget
(:mod:`goursat_sym.runtime.budget`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..memo import LRU
from .budget import MESH_NODE_BYTES, check_mesh
from .chunks import map_points
from .compiled import CompiledSurface
from .edge import z_slope
from .meridian import anchor
from .nodes import mesh_nodes, mesh_size
from .quadrature import PiecewiseChebyshev, cumulative
from .validate import check_h_scalar, check_u, check_v, operands

__all__ = ["ShapeEvaluator", "shape_of", "grid_triangles"]

_CACHE_SIZE = 64
RTOL = 1e-14


def grid_triangles(n_u: int, n_v: int) -> np.ndarray:
    """The 2 (n_u - 1) (n_v - 1) triangles of the structured grid (vertex (i, j) = row i n_v + j), int64.

    Cell (i, j) gives (a, a + n_v, a + n_v + 1) in the first half and
    (a, a + n_v + 1, a + 1) in the second, a = i n_v + j: counter-clockwise in
    (u, v).  Written in place (no stacked copies).
    """
    a = (np.arange(n_u - 1, dtype=np.int64)[:, None] * n_v + np.arange(n_v - 1, dtype=np.int64)).reshape(-1)
    m = a.size
    tri = np.empty((2 * m, 3), dtype=np.int64)
    tri[:m, 0] = a
    np.add(a, n_v, out=tri[:m, 1])
    np.add(a, n_v + 1, out=tri[:m, 2])
    tri[m:, 0] = a
    tri[m:, 1] = tri[:m, 2]
    np.add(a, 1, out=tri[m:, 2])
    return tri


def shape_of(surface: CompiledSurface) -> ShapeEvaluator:
    """The shape evaluator of ``surface`` (one per compiled surface, with its integral caches)."""
    ev = surface.memo.get("shape")
    if ev is None:
        ev = surface.memo.setdefault("shape", ShapeEvaluator(surface))
    return ev


class ShapeEvaluator:
    """Evaluates theta, z and points of one compiled surface (get it with :func:`shape_of`)."""

    def __init__(self, surface: CompiledSurface) -> None:
        self.s = surface
        self._theta: LRU[Any] = LRU(_CACHE_SIZE)
        self._u3: LRU[Any] = LRU(_CACHE_SIZE)
        self._z: LRU[Any] = LRU(_CACHE_SIZE)
        self.has_u3 = surface.has_u3

    # ---------------------------------------------------------------- theta
    def _kernel(self, family: str, *args: np.ndarray, pid: np.ndarray | None = None) -> np.ndarray:
        return self.s.kernels(family, self.s.param_values, *args, pid=pid)

    def theta_delta(self, h: float) -> PiecewiseChebyshev | None:
        """int_{u0}^{u} eps D(t, h) dt as a piecewise Chebyshev expansion (None at h = 0)."""
        if h == 0.0:
            return None
        st = self.s.structure

        def integrand(x: np.ndarray) -> np.ndarray:
            pid = self.s.piece_index(x)
            D = self._kernel("theta", x, np.full(x.shape, h), pid=pid)[:, 0]
            return st.eps_at(x) * D

        def make() -> PiecewiseChebyshev:
            # rtol refers to max |U'|/|U| >= |theta_u(h)| (every h), not only to max |D| ~ sqrt(h):
            # near a zero of w the rounding of w = U1 U2' - U2 U1' puts a floor ~ 1e-16 under D.
            K = st.knots
            pr = self._kernel("profile", K, pid=self.s.piece_index(K))
            bound = float(np.max(np.sqrt(pr[:, 6] / pr[:, 5])))
            return cumulative(integrand, st.breaks, rtol=RTOL, what="theta_u(u, h)", scale_floor=bound)

        return self._theta.get_or(h, make)

    def _theta_raw(self, uu: np.ndarray, h: float) -> np.ndarray:
        st = self.s.structure
        U = self._kernel("profile", uu, pid=self.s.piece_index(uu))[:, :2]
        th = st.rest_theta(uu, U)
        d = self.theta_delta(h)
        if d is not None:
            th = th + d(uu)[:, 0]
        return th

    def u3_integral(self, h: float) -> PiecewiseChebyshev | None:
        """int_{u0}^{u} U3 Gamma dt (x, y components), None when U3 = 0 on every piece."""
        if not self.has_u3:
            return None
        st = self.s.structure

        def integrand(x: np.ndarray) -> np.ndarray:
            pid = self.s.piece_index(x)
            out = self._kernel("theta", x, np.full(x.shape, h), pid=pid)
            f_u, ft, U3 = out[:, 2], st.eps_at(x) * out[:, 3], out[:, 4]
            th = self._theta_raw(x, h)
            c, s = np.cos(th), np.sin(th)
            return np.stack([U3 * (f_u * c - ft * s), U3 * (f_u * s + ft * c)], axis=1)

        return self._u3.get_or(h, lambda: cumulative(integrand, st.breaks, rtol=RTOL, what="U3 Gamma(u, h)"))

    # -------------------------------------------------------------------- z
    def z_delta(self, h: float) -> PiecewiseChebyshev | None:
        """int_{v_range[0]}^{v} Dz(t, h) dt (None at h = 0)."""
        if h == 0.0:
            return None
        a, b = self.s.v_range
        va = anchor(self.s.v_range)
        br = sorted({a, va, b})

        def integrand(x: np.ndarray) -> np.ndarray:
            return self._kernel("meridian", x, np.full(x.shape, h))[:, 4]

        return self._z.get_or(h, lambda: cumulative(integrand, br, rtol=RTOL, what="z'(v, h)"))

    def _z_raw(self, vv: np.ndarray, h: float) -> np.ndarray:
        V2 = self._kernel("meridian", vv, np.zeros_like(vv))[:, 1]
        d = self.z_delta(h)
        if d is None:
            return V2
        va = np.array([anchor(self.s.v_range)])
        return V2 + d(vv)[:, 0] - d(va)[0, 0]

    # ------------------------------------------------------------ public API
    def theta(self, u: Any, h: Any) -> np.ndarray:
        """theta^eps(u, h), shape broadcast(u, h)."""
        return map_points(lambda hv, x: self._theta_raw(x, hv), operands(self.s, u=u, h=h), group=1, what="theta")

    def theta_at(self, u: float, h: float) -> float:
        """theta^eps(u, h) at one u as :meth:`theta` computes it, without its input checks.

        For callers that call it many times and know their inputs valid: u inside ``u_range`` and
        0 <= h <= h_max (a root finder inside a bracket that :meth:`theta` has scanned at that h).
        The same bits as :meth:`theta` of that one point.

        Examples
        --------
        >>> import goursat_sym as gs
        >>> s = gs.GoursatSurface(U1="2 + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)",
        ...                       u_range=(0, 2), v_range=(-1, 1))
        >>> s.shape.theta_at(1.5, 0.2) == float(s.theta(1.5, 0.2))
        True
        """
        return float(self._theta_raw(np.array([float(u)]), float(h))[0])

    def z(self, v: Any, h: Any) -> np.ndarray:
        """z(v, h), shape broadcast(v, h)."""
        return map_points(lambda hv, x: self._z_raw(x, hv), operands(self.s, v=v, h=h), group=1, what="z")

    def _points_raw(self, h: float, uu: np.ndarray, vv: np.ndarray) -> np.ndarray:
        pid = self.s.piece_index(uu)
        f = self._kernel("theta", uu, np.full(uu.shape, h), pid=pid)[:, 1]
        V1 = self._kernel("meridian", vv, np.zeros_like(vv))[:, 0]
        th = self._theta_raw(uu, h)
        r = V1 * f
        out = np.empty((uu.size, 3))
        out[:, 0] = r * np.cos(th)
        out[:, 1] = r * np.sin(th)
        out[:, 2] = self._z_raw(vv, h)
        I3 = self.u3_integral(h)
        if I3 is not None:
            out[:, :2] += I3(uu)
        return out

    def points(self, u: Any, v: Any, h: Any) -> np.ndarray:
        """S(u, v, h), shape broadcast(u, v, h).shape + (3,).

        Examples
        --------
        >>> import goursat_sym as gs
        >>> s = gs.GoursatSurface(U1="2 + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)",
        ...                       u_range=(0, 2), v_range=(-1, 1))
        >>> s.points([0.0, 1.0], 0.5, 0.0).shape
        (2, 3)
        """
        return map_points(self._points_raw, operands(self.s, u=u, v=v, h=h), (3,), group=2, what="points")

    def unit_normal(self, h: float, uu: np.ndarray, vv: np.ndarray) -> np.ndarray:
        """S_u x S_v / |S_u x S_v| (Cartesian, shape (n, 3)) at flat (u, v) from the shape kernels only.

        S_u = (V1 + U3) Gamma, Gamma = f_u e_r + f theta_u e_theta, S_v = V1' f e_r + z' e_z, so in the
        moving frame S_u x S_v = (V1 + U3) (f theta_u z', -f_u z', -f theta_u f V1'), with
        f theta_u = eps f |theta_u| (eps of the panel containing u, as in the field kernels).  Meshes use
        it so that a surface generated with the shape families alone still gets its normals.
        """
        h = check_h_scalar(self.s, h, "unit_normal h")
        uu, vv = check_u(self.s, uu).ravel(), check_v(self.s, vv).ravel()
        return map_points(lambda x, y: self._unit_normal_raw(h, x, y), (uu, vv), (3,), what="unit_normal")

    def _unit_normal_raw(self, h: float, uu: np.ndarray, vv: np.ndarray) -> np.ndarray:
        th_out = self._kernel("theta", uu, np.full(uu.shape, h), pid=self.s.piece_index(uu))
        f, f_u, U3 = th_out[:, 1], th_out[:, 2], th_out[:, 4]
        ft = self.s.structure.eps_at(uu) * th_out[:, 3]
        m = self._kernel("meridian", vv, np.full(vv.shape, h))
        V1, dV1, dz = m[:, 0], m[:, 2], z_slope(m[:, 2], m[:, 3], m[:, 4], h)  # z' = 0, not NaN, on the edge
        n = np.stack([ft * dz, -f_u * dz, -ft * f * dV1], axis=1) * np.sign(V1 + U3)[:, None]
        n /= np.linalg.norm(n, axis=1)[:, None]
        th = self._theta_raw(uu, h)
        c, s = np.cos(th), np.sin(th)
        return np.stack([n[:, 0] * c - n[:, 1] * s, n[:, 0] * s + n[:, 1] * c, n[:, 2]], axis=1)

    def mesh(
        self, h: float, n_u: int | None = None, n_v: int | None = None, u_nodes: Any = None, v_nodes: Any = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Structured triangle mesh at deformation h on the nodes of :func:`~goursat_sym.runtime.nodes.mesh_nodes`.

        Grid lines lie on every fold, junction and tangency point; the other
        lines are spread by arc length (n_u, n_v default 64), or given
        explicitly by ``u_nodes`` / ``v_nodes`` (which replace the counts).

        Returns
        -------
        vertices : ndarray, shape (n_u * n_v, 3)
            Vertex (i, j) (u index i, v index j) is row i * n_v + j.
        triangles : ndarray of int64, shape (2 (n_u - 1) (n_v - 1), 3)
            Counter-clockwise in (u, v), so normals follow S_u x S_v (:func:`grid_triangles`).

        Raises
        ------
        MemoryBudgetError
            n_u n_v nodes at :data:`~goursat_sym.runtime.budget.MESH_NODE_BYTES` each exceed the memory
            budget (checked from the counts, before the nodes are built).
        """
        h = check_h_scalar(self.s, h, "mesh h")
        check_mesh("mesh", *mesh_size(n_u, n_v, u_nodes, v_nodes), MESH_NODE_BYTES)
        uu, vv = mesh_nodes(self.s, n_u, n_v, u_nodes, v_nodes)
        return self.grid_points(h, uu, vv).reshape(-1, 3), grid_triangles(uu.size, vv.size)

    def grid_points(self, h: float, uu: np.ndarray, vv: np.ndarray) -> np.ndarray:
        """S(u_i, v_j, h) on the tensor grid uu x vv, shape (len(uu), len(vv), 3).

        The functions of u (f, theta, the U3 integral) are evaluated once per u node and those of
        v (V1, z) once per v node: n_u + n_v kernel points instead of n_u n_v, with each vertex
        computed by the arithmetic of :meth:`points` (``V1 f cos(theta)``, ...).  The caller checks
        the nodes and the memory (:meth:`mesh`).
        """
        pid = self.s.piece_index(uu)
        f = self._kernel("theta", uu, np.full(uu.shape, h), pid=pid)[:, 1]
        th = self._theta_raw(uu, h)
        V1 = self._kernel("meridian", vv, np.zeros_like(vv))[:, 0]
        out = np.empty((uu.size, vv.size, 3))
        r = V1[None, :] * f[:, None]
        np.multiply(r, np.cos(th)[:, None], out=out[:, :, 0])
        np.multiply(r, np.sin(th)[:, None], out=out[:, :, 1])
        out[:, :, 2] = self._z_raw(vv, h)[None, :]
        I3 = self.u3_integral(h)
        if I3 is not None:
            out[:, :, :2] += I3(uu)[:, None, :]
        return out
