"""Curves and meshes the figures draw: u grids through the corners, z = 0 traces, mirrored shells.

>>> xy = np.array([[1.0, 0.0], [0.0, 1.0]])
>>> closed(xy).tolist()
[[1.0, 0.0], [0.0, 1.0], [0.0, -1.0], [1.0, -0.0]]
>>> np.round(clustered(1.0, 5), 4).tolist()
[0.0, 0.1464, 0.5, 0.8536, 1.0]
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ...model.families import Banana
from .common import Output

__all__ = ["u_grid", "z0_trace", "closed", "shell_mesh", "draw_shell", "mesh_csv", "clustered"]


def u_grid(sh: Banana, n: int) -> np.ndarray:
    """u on [0, u_cl0] with the junctions and folds included (the trace has corners there)."""
    lo, hi = sh.surface.u_range  # type: ignore[misc]  # not None once built
    extra = [x for x in (sh.u_jun1, sh.u_jun2, *sh.folds) if lo < x < hi]
    return np.union1d(np.linspace(lo, hi, n), extra)


def z0_trace(sh: Banana, h: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """u and the (x, y) points of the z = 0 trace (v = 0) at deformation h (half contour)."""
    uu = u_grid(sh, n)
    return uu, sh.surface.points(uu, 0.0, h)[:, :2]


def closed(xy: np.ndarray) -> np.ndarray:
    """Half contour followed by its mirror image y -> -y (traversed backwards)."""
    mirror = xy[::-1] * np.array([1.0, -1.0])
    return np.vstack([xy, mirror])


def shell_mesh(sh: Banana, h: float, n_u: int, n_v: int) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of the shell and of its mirror image y -> -y."""
    verts, tri = sh.surface.mesh(h, n_u, n_v)
    mirror = verts * np.array([1.0, -1.0, 1.0])
    return np.vstack([verts, mirror]), np.vstack([tri, tri + len(verts)])


def draw_shell(
    ax: Any, verts: np.ndarray, tri: np.ndarray, colour: str = "lightsteelblue", z_scale: float = 1.0
) -> None:
    """plot_trisurf with equal axis scales (the z axis drawn z_scale times shorter if z_scale < 1)."""
    ax.plot_trisurf(
        verts[:, 0], verts[:, 1], verts[:, 2], triangles=tri, color=colour, linewidth=0.0, antialiased=True, shade=True
    )
    span = np.ptp(verts, axis=0) * np.array([1.0, 1.0, z_scale])
    ax.set_box_aspect(np.maximum(span, 1e-3 * span.max()))
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")


def mesh_csv(out: Output, name: str, sh: Banana, h: float, n_u: int, n_v: int) -> None:
    """The shell's points on an n_u x n_v grid of (u, v) as a CSV with columns u, v, x, y, z."""
    uu = np.linspace(*sh.surface.u_range, n_u)  # type: ignore[call-overload, misc]  # not None once built
    vv = np.linspace(*sh.surface.v_range, n_v)  # type: ignore[call-overload, misc]  # not None once built
    U, V = np.meshgrid(uu, vv, indexing="ij")
    P = sh.surface.points(U.ravel(), V.ravel(), h)
    out.csv(name, {"u": U.ravel(), "v": V.ravel(), "x": P[:, 0], "y": P[:, 1], "z": P[:, 2]})


def clustered(top: float, n: int) -> np.ndarray:
    """n points on [0, top], clustered at both ends."""
    return top * 0.5 * (1.0 - np.cos(np.pi * np.linspace(0.0, 1.0, n)))
