"""How isometric a mesh is: edge-length and triangle-area changes between two deformations.

The deformation is an isometry of the smooth surface, so a mesh whose grid
lines follow the creases (:mod:`goursat_sym.runtime.nodes`) changes its edge
lengths by O(cell^2) only.  :func:`isometry_report` measures it on the
structured mesh of :meth:`ShapeEvaluator.mesh` at h0 and h (same nodes, same
triangles).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .budget import ISOMETRY_NODE_BYTES, check_mesh
from .compiled import CompiledSurface
from .nodes import mesh_nodes, mesh_size
from .shape import shape_of
from .validate import check_h_scalar

__all__ = ["IsometryReport", "isometry_report", "mesh_edges"]


@dataclass(frozen=True)
class IsometryReport:
    """Relative changes |x(h) - x(h0)| / x(h0) of the mesh's edge lengths and triangle areas.

    Attributes
    ----------
    max_edge, mean_edge : float
        Largest and mean relative edge-length change over the unique edges.
    max_area, mean_area : float
        Largest and mean relative triangle-area change.
    n_edges, n_triangles : int
    n_u, n_v : int
        Grid points along u and v.
    h0, h : float
        The two deformations compared.
    """

    max_edge: float
    mean_edge: float
    max_area: float
    mean_area: float
    n_edges: int
    n_triangles: int
    n_u: int
    n_v: int
    h0: float
    h: float

    def __str__(self) -> str:
        return (
            f"mesh isometry h0 = {self.h0:g} -> h = {self.h:g} ({self.n_u} x {self.n_v} grid, "
            f"{self.n_edges} edges, {self.n_triangles} triangles)\n"
            f"  edge length change   max {self.max_edge:.3e}  mean {self.mean_edge:.3e}\n"
            f"  triangle area change max {self.max_area:.3e}  mean {self.mean_area:.3e}"
        )


def mesh_edges(triangles: np.ndarray) -> np.ndarray:
    """The unique undirected edges (m, 2) of a triangle list, each sorted (smaller index first)."""
    e = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    return np.unique(np.sort(e, axis=1), axis=0)


def _areas(V: np.ndarray, T: np.ndarray) -> np.ndarray:
    return 0.5 * np.linalg.norm(np.cross(V[T[:, 1]] - V[T[:, 0]], V[T[:, 2]] - V[T[:, 0]]), axis=1)


def isometry_report(
    cs: CompiledSurface,
    h: float,
    n_u: int | None = None,
    n_v: int | None = None,
    h0: float = 0.0,
    u_nodes: Any = None,
    v_nodes: Any = None,
) -> IsometryReport:
    """Edge-length and triangle-area changes of the structured mesh from h0 to h.

    Parameters
    ----------
    cs : CompiledSurface
    h, h0 : float
        The deformations compared, each in [0, h_max] (h0 default 0, the rest state).
    n_u, n_v, u_nodes, v_nodes
        The grid, as in :func:`~goursat_sym.runtime.nodes.mesh_nodes` (default 64 x 64).
    """
    h, h0 = check_h_scalar(cs, h, "isometry_report h"), check_h_scalar(cs, h0, "isometry_report h0")
    check_mesh("isometry report", *mesh_size(n_u, n_v, u_nodes, v_nodes), ISOMETRY_NODE_BYTES)
    uu, vv = mesh_nodes(cs, n_u, n_v, u_nodes, v_nodes)
    ev = shape_of(cs)
    V0, T = ev.mesh(h0, u_nodes=uu, v_nodes=vv)
    V1, _ = ev.mesh(h, u_nodes=uu, v_nodes=vv)
    E = mesh_edges(T)
    l0 = np.linalg.norm(V0[E[:, 0]] - V0[E[:, 1]], axis=1)
    l1 = np.linalg.norm(V1[E[:, 0]] - V1[E[:, 1]], axis=1)
    de = np.abs(l1 - l0) / l0
    a0, a1 = _areas(V0, T), _areas(V1, T)
    da = np.abs(a1 - a0) / a0
    return IsometryReport(
        max_edge=float(np.max(de)),
        mean_edge=float(np.mean(de)),
        max_area=float(np.max(da)),
        mean_area=float(np.mean(da)),
        n_edges=int(E.shape[0]),
        n_triangles=int(T.shape[0]),
        n_u=int(uu.size),
        n_v=int(vv.size),
        h0=h0,
        h=h,
    )
