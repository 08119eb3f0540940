"""Meshes of a surface for export and plots: the (u, v) grid, mirror image, caps, point fields.

The mesh is the structured (u, v) grid of :meth:`GoursatSurface.mesh` at
deformation h, on the nodes of :meth:`GoursatSurface.mesh_nodes` (grid lines on
every fold, junction and tangency point, the others spread by arc length;
or explicit ``u_nodes`` / ``v_nodes``).  Vertices and point fields take their
nodes from that one function.  The mesh is optionally completed by

* ``mirror=True``: the mirror image y -> -y.  The u ends whose rest contour
  lies on the x axis (|y| <= 1e-9 scale for every v) are the seams; a seam
  that is still on y = 0 at h is welded (one vertex per seam point, snapped
  to y = 0), otherwise it stays open (the deformed shell opens or overlaps
  there).  No seam at rest raises :class:`MeshExportError`.
* ``caps=True`` (with ``mirror``, for a member whose family closes it,
  :meth:`~goursat_sym.model.families.Family.closed_by_mirror`): a planar fan at each v end
  (z = z(v_end, h) is the same for every u), so the rest shell is closed.
  The fan centre is a point of the cap polygon's kernel (a linear program)
  when it is star-shaped, else its area centroid.  The two centres are the
  last vertices, bottom then top.

Orientation: the horizontal part of S_u x S_v is z' (S_u x e_z) (S_u is
horizontal and z' > 0), so it points out of the section exactly when the rest
section, closed by its chord, runs counter-clockwise; otherwise every
triangle is flipped (:func:`orientation` is -1).  Mirror triangles are
reversed (a reflection reverses orientation) and caps face +z at the top, -z
at the bottom: the closed shell is oriented outward (positive signed volume).

Point fields follow the triangles' orientation: ``normal`` is the unit normal
the triangles face, orientation * S_u x S_v / |S_u x S_v| (the mirror image of
it on mirror vertices, +-e_z at the cap centres), and H, k1, k2 are the mean
and principal curvatures with respect to it.  When the triangles are flipped,
H -> -H and (k1, k2) -> (-k2, -k1), so k1 >= k2 still; K and the bending
density ``bending_density`` = Dk1^2 + 2 nu Dk1 Dk2 + Dk2^2, Dk_i = k_i(h) -
k_i(0) (``nu`` = Poisson's ratio) do not depend on the orientation.  A mirror
vertex carries the curvatures of its original (the reflection maps the outward
normal to the outward normal); cap centres carry 0 (a plane).  Hence a
discrete mean curvature computed from a written file's own triangles agrees in
sign with its H field.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ..constants import POISSON
from ..errors import MeshExportError
from ..model.families import member_family
from ..model.surface import GoursatSurface
from ..runtime.budget import MESH_NODE_BYTES, check, transient
from ..runtime.nodes import check_count, mesh_size
from ..runtime.validate import check_h_scalar

__all__ = [
    "FIELD_NAMES",
    "NORMAL_FIELD",
    "SEAM_RTOL",
    "as_surface",
    "build_mesh",
    "check_grid",
    "check_grid_budget",
    "check_poisson_ratio",
    "gather_fields",
    "grid_fields",
    "mesh_arrays",
    "mesh_bytes",
    "mesh_fields",
    "mesh_grid",
    "orientation",
]

#: The scalar point fields.
FIELD_NAMES = ("K", "H", "k1", "k2", "bending_density")
#: The vector point field: the unit normal the triangles face (H, k1, k2 refer to it).
NORMAL_FIELD = "normal"
#: Seam tolerance relative to the mesh scale (max |coordinate|).
SEAM_RTOL = 1e-9

# Peak bytes per grid node or vertex (a vertex with its two triangles), measured as the resident-memory peak
# of each call on 10^6-node grids in a fresh process (scripts/measure_memory.py), rounded up ~15 %.
#: The mirror image on top of the mesh (the mirrored copies, their concatenation, the vertex map): measured 208.
MIRROR_NODE_BYTES = 240
#: A built mesh: vertices (24 B), two triangles (48 B) and the source index (8 B) per vertex.
KEPT_VERTEX_BYTES = 80
#: :func:`grid_fields` on the grid: the curvatures at h and at rest, the density, the normal: measured 137.
FIELD_NODE_BYTES = 160
#: The gathered point fields of a vertex (5 scalars and the normal).
FIELD_VERTEX_BYTES = 64


def as_surface(surface: Any) -> GoursatSurface:
    """Accept a GoursatSurface or a member of a family (its ``.surface``)."""
    inner = getattr(surface, "surface", None)
    if isinstance(inner, GoursatSurface):
        return inner
    if isinstance(surface, GoursatSurface):
        return surface
    raise MeshExportError(
        f"surface: expected a gs.GoursatSurface or a family's member (an object whose .surface is one), got "
        f"{type(surface).__name__}. Pass the surface, or the member its family built."
    )


def check_grid(n_u: Any, n_v: Any) -> None:
    """Grid counts are integers >= 2, else DomainError."""
    check_count("n_u", n_u)
    check_count("n_v", n_v)


def mesh_bytes(n_nodes: int, mirror: bool = False, fields: bool = False) -> int:
    """Estimated peak bytes of :func:`build_mesh` (``fields``: and of :func:`mesh_fields`) on n_nodes grid nodes.

    The largest of its phases: the mesh being built; the built mesh with the point fields being computed
    and gathered.
    """
    k = 2 if mirror else 1
    build = n_nodes * (MESH_NODE_BYTES + (MIRROR_NODE_BYTES if mirror else 0))
    if fields:
        build = max(build, n_nodes * (k * (KEPT_VERTEX_BYTES + FIELD_VERTEX_BYTES) + FIELD_NODE_BYTES))
    return build + transient(n_nodes)


def check_grid_budget(
    what: str, n_u: Any, n_v: Any, u_nodes: Any, v_nodes: Any, estimate: Callable[[int], int], parts: str = ""
) -> tuple[int, int]:
    """The grid size (n_u, n_v), its counts checked (DomainError), and ``estimate(n_u n_v)`` against the budget.

    Raises :class:`~goursat_sym.errors.MemoryBudgetError` before anything of the grid's size is built.
    """
    cu, cv = mesh_size(n_u, n_v, u_nodes, v_nodes)
    check(what, estimate(cu * cv), f"a {cu:,} x {cv:,} grid{parts}", "Pass smaller n_u, n_v")
    return cu, cv


def mesh_grid(
    s: GoursatSurface, n_u: int | None = None, n_v: int | None = None, *, u_nodes: Any = None, v_nodes: Any = None
) -> tuple[np.ndarray, np.ndarray]:
    """The (u, v) nodes every mesh and field of this module uses (:meth:`GoursatSurface.mesh_nodes`)."""
    return s.mesh_nodes(n_u, n_v, u_nodes=u_nodes, v_nodes=v_nodes)


def orientation(s: GoursatSurface, uu: np.ndarray, vv: np.ndarray) -> int:
    """+1 when the grid triangles (S_u x S_v) face out of the rest section, -1 when they are flipped.

    From the rest section at the middle v node, closed by its chord (see the module docstring).
    """
    rest_mid = s.points(uu, float(vv[vv.size // 2]), 0.0)
    return -1 if _shoelace(rest_mid[:, :2]) < 0 else 1


def _shoelace(xy: np.ndarray) -> float:
    """Signed area of the closed polygon xy (m, 2); > 0 counter-clockwise."""
    x, y = xy[:, 0], xy[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _fan_centre(xy: np.ndarray, scale: float) -> np.ndarray:
    """A point from which every edge of the closed polygon is seen counter-clockwise, else the area centroid.

    Maximises t subject to cross(e_k, c - p_k) >= t |e_k| (scipy.optimize.linprog);
    t > 0 means c lies strictly inside the kernel, so every fan triangle has a
    positive area.
    """
    from scipy.optimize import linprog

    A2 = _shoelace(xy)
    P = xy if A2 > 0 else xy[::-1]
    e = np.roll(P, -1, axis=0) - P
    ln = np.hypot(e[:, 0], e[:, 1])
    keep = ln > 0
    P, e, ln = P[keep], e[keep], ln[keep]
    A_ub = np.stack([e[:, 1], -e[:, 0], ln], axis=1)
    b_ub = e[:, 1] * P[:, 0] - e[:, 0] * P[:, 1]
    res = linprog(
        np.array([0.0, 0.0, -1.0]),
        A_ub=A_ub,
        b_ub=b_ub,
        bounds=[(None, None), (None, None), (None, scale)],
        method="highs",
    )
    if res.status == 0 and res.x[2] > SEAM_RTOL * scale:
        return np.asarray(res.x[:2], dtype=np.float64)
    # area centroid (vertex mean if the area vanishes)
    x, y = xy[:, 0], xy[:, 1]
    cr = x * np.roll(y, -1) - np.roll(x, -1) * y
    if abs(A2) > 0:
        return np.array([np.sum((x + np.roll(x, -1)) * cr), np.sum((y + np.roll(y, -1)) * cr)]) / (6.0 * A2)
    return xy.mean(axis=0)


def build_mesh(
    surface: Any,
    h: float,
    n_u: int | None = None,
    n_v: int | None = None,
    mirror: bool = False,
    caps: bool = False,
    *,
    u_nodes: Any = None,
    v_nodes: Any = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(vertices, triangles, source): source[k] is the grid index (i * n_v + j) of vertex k, -1 for cap centres.

    The grid is :func:`mesh_grid` (``n_u``, ``n_v`` default 64, or explicit nodes).
    """
    s = as_surface(surface)
    h = check_h_scalar(s.compiled, h, "mesh h")
    if caps and not mirror:
        raise MeshExportError(
            "caps: expected mirror=True with caps=True, got mirror=False. The caps close the mirrored shell."
        )
    if caps:
        family = member_family(surface)
        if not family.closed_by_mirror(surface):
            raise MeshExportError(
                f"caps: expected a shell closed by its mirror image and planar caps (a member whose family says "
                f"so), got a member of the family {family.name!r}, which does not: its v ends need not be planar. "
                "Export without caps (mirror=True alone adds the mirror image)."
            )
    check_grid_budget(
        "mesh", n_u, n_v, u_nodes, v_nodes, lambda n: mesh_bytes(n, mirror), " with its mirror image" * bool(mirror)
    )
    uu, vv = mesh_grid(s, n_u, n_v, u_nodes=u_nodes, v_nodes=v_nodes)
    n_u, n_v = uu.size, vv.size
    verts, tri = s.mesh(h, u_nodes=uu, v_nodes=vv)  # fresh arrays: changed in place below
    if orientation(s, uu, vv) < 0:
        first = tri[:, 0].copy()  # each triangle reversed, (a, b, c) -> (c, b, a)
        tri[:, 0] = tri[:, 2]
        tri[:, 2] = first
        del first
    src = np.arange(n_u * n_v, dtype=np.int64)
    if not mirror:
        return verts, tri, src

    scale = max(float(np.max(np.abs(verts))), 1e-300)
    tol = SEAM_RTOL * scale
    grid = verts.reshape(n_u, n_v, 3)
    seams = []
    rest_ends = {0: s.points(uu[0], vv, 0.0), n_u - 1: s.points(uu[-1], vv, 0.0)}
    for i in (0, n_u - 1):
        if float(np.max(np.abs(rest_ends[i][:, 1]))) <= tol:
            seams.append(i)
    if not seams:
        off = min(float(np.max(np.abs(rest_ends[i][:, 1]))) for i in (0, n_u - 1))
        u0, u1 = s.u_range  # type: ignore[misc]  # not None once built
        raise MeshExportError(
            f"mirror: expected the rest contour to start or end on the x axis (|y| <= {SEAM_RTOL:g} * {scale:.6g} at "
            f"u = {u0!r} or u = {u1!r}), got |y| up to {off:.3g} at both ends. "
            "Export without mirror=True (the mirror image would not join the surface)."
        )
    welded = [i for i in seams if float(np.max(np.abs(grid[i, :, 1]))) <= tol]
    for i in welded:
        grid[i, :, 1] = 0.0
    verts = grid.reshape(-1, 3)

    is_welded = np.zeros(n_u, dtype=bool)
    is_welded[welded] = True
    row_w = np.repeat(is_welded, n_v)
    n0, m = n_u * n_v, tri.shape[0]
    mirror_src = np.nonzero(~row_w)[0]
    mapping = np.arange(n0, dtype=np.int64)  # index of the mirror image of grid vertex k
    mapping[mirror_src] = n0 + np.arange(mirror_src.size)
    V = np.empty((n0 + mirror_src.size, 3))
    V[:n0] = verts
    np.take(verts, mirror_src, axis=0, out=V[n0:], mode="clip")  # the image y -> -y, no temporary copy
    V[n0:, 1] *= -1.0
    T = np.empty((2 * m, 3), dtype=np.int64)
    T[:m] = tri
    np.take(mapping, tri[:, ::-1], out=T[m:], mode="clip")  # reversed: a reflection flips the orientation
    del verts, grid, tri
    S = np.concatenate([src, mirror_src])
    if not caps:
        return V, T, S

    centres: list[list[float]] = []
    cap_tris: list[np.ndarray] = []
    for j, top in ((0, False), (n_v - 1, True)):
        orig = np.arange(n_u) * n_v + j
        back = mapping[orig][::-1]
        loop = np.concatenate([orig, back[1:] if is_welded[-1] else back])
        if is_welded[0]:
            loop = loop[:-1]
        xy = V[loop, :2]
        c = _fan_centre(xy, scale)
        k = V.shape[0] + len(centres)
        centres.append([c[0], c[1], float(np.mean(V[loop, 2]))])
        a, b = loop, np.roll(loop, -1)
        fan = np.stack([np.full(loop.size, k), a, b], axis=1)
        if (_shoelace(xy) > 0) != top:
            fan = fan[:, ::-1]
        cap_tris.append(fan)
    V = np.concatenate([V, np.array(centres)])
    T = np.concatenate([T, *cap_tris])
    S = np.concatenate([S, np.full(2, -1, dtype=np.int64)])
    return V, T, S


def mesh_arrays(
    surface: Any,
    h: float,
    n_u: int | None = None,
    n_v: int | None = None,
    mirror: bool = False,
    caps: bool = False,
    *,
    u_nodes: Any = None,
    v_nodes: Any = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (n, 3) and triangles (m, 3) int64 of the exported mesh (see the module docstring).

    Without mirror or caps: the grid of :meth:`GoursatSurface.mesh` (vertex
    (i, j) is row i * n_v + j), triangles oriented outward.  ``n_u``, ``n_v``
    default 64; ``u_nodes`` / ``v_nodes`` give the nodes instead.

    Examples
    --------
    >>> import goursat_sym as gs
    >>> s = gs.GoursatSurface(U1="2 + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)",
    ...                       u_range=(0, 2), v_range=(-1, 1))
    >>> V, T = mesh_arrays(s, 0.0, 8, 5)
    >>> V.shape, T.shape
    ((40, 3), (56, 3))
    """
    V, T, _ = build_mesh(surface, h, n_u, n_v, mirror, caps, u_nodes=u_nodes, v_nodes=v_nodes)
    return V, T


def grid_fields(
    s: GoursatSurface,
    h: float,
    n_u: int | None = None,
    n_v: int | None = None,
    nu: float = POISSON,
    *,
    u_nodes: Any = None,
    v_nodes: Any = None,
) -> dict[str, np.ndarray]:
    """The point fields on the flat (u, v) grid of :func:`mesh_grid`, index i * n_v + j.

    K, H, k1, k2, bending_density (each shape (n_u n_v,)) and ``normal``
    (shape (n_u n_v, 3)), oriented like the triangles of :func:`build_mesh`
    (see the module docstring).
    """
    check_grid_budget(
        "mesh fields", n_u, n_v, u_nodes, v_nodes, lambda n: n * FIELD_NODE_BYTES + transient(n), " (point fields)"
    )
    uu, vv = mesh_grid(s, n_u, n_v, u_nodes=u_nodes, v_nodes=v_nodes)
    U, V = np.meshgrid(uu, vv, indexing="ij")
    U, V = U.ravel(), V.ravel()
    c = s.curvatures(U, V, h)
    c0 = s.curvatures(U, V, 0.0)
    d1, d2 = c.k1 - c0.k1, c.k2 - c0.k2
    del c0
    with np.errstate(invalid="ignore"):
        dens = d1 * d1 + 2.0 * nu * d1 * d2 + d2 * d2
    # A positive definite form (|nu| < 1) of an infinite curvature change is +inf (h = h_max at the v ends).
    dens = np.where(np.isfinite(d1) & np.isfinite(d2), dens, np.inf)
    sign = orientation(s, uu, vv)
    H, k1, k2 = (c.H, c.k1, c.k2) if sign > 0 else (-c.H, -c.k2, -c.k1)
    normal = s.shape.unit_normal(float(h), U, V)
    normal *= sign
    return {"K": c.K, "H": H, "k1": k1, "k2": k2, "bending_density": dens, NORMAL_FIELD: normal}


def check_poisson_ratio(nu: Any) -> float:
    """``nu`` as a float in (-1, 0.5], else MeshExportError."""
    try:
        p = float(nu)
    except (TypeError, ValueError):
        p = math.nan
    if not (math.isfinite(p) and -1.0 < p <= 0.5):
        raise MeshExportError(
            f"nu: expected Poisson's ratio in (-1, 0.5], got {nu!r}. Pass e.g. nu=0.3 (grid counts are n_u, n_v)."
        )
    return p


def mesh_fields(
    surface: Any,
    h: float,
    n_u: int | None = None,
    n_v: int | None = None,
    mirror: bool = False,
    caps: bool = False,
    nu: float = POISSON,
    *,
    u_nodes: Any = None,
    v_nodes: Any = None,
) -> dict[str, np.ndarray]:
    """Per-vertex point fields aligned with :func:`mesh_arrays`, oriented like its triangles.

    K, H, k1, k2, bending_density (cap centres 0) and ``normal`` (n, 3), the
    unit normal the triangles face, which H, k1, k2 refer to: when the
    triangles are flipped (:func:`orientation` -1), H, k1, k2 are those of
    -S_u x S_v (H -> -H, (k1, k2) -> (-k2, -k1)); see the module docstring.
    """
    s = as_surface(surface)
    p = check_poisson_ratio(nu)
    check_grid_budget(
        "mesh fields",
        n_u,
        n_v,
        u_nodes,
        v_nodes,
        lambda n: mesh_bytes(n, mirror, fields=True),
        " with its mirror image" * bool(mirror) + " and point fields",
    )
    _, _, src = build_mesh(s, h, n_u, n_v, mirror, caps, u_nodes=u_nodes, v_nodes=v_nodes)
    return gather_fields(grid_fields(s, float(h), n_u, n_v, p, u_nodes=u_nodes, v_nodes=v_nodes), src)


def gather_fields(grid: dict[str, np.ndarray], src: np.ndarray) -> dict[str, np.ndarray]:
    """The grid fields at each mesh vertex (``src`` from :func:`build_mesh`).

    Cap centres get 0 and the normal -e_z (bottom, the first) or +e_z (top);
    mirror vertices (after the grid, source >= 0) get the mirror image of
    their original's normal.
    """
    out: dict[str, np.ndarray] = {}
    m = src >= 0
    for name in FIELD_NAMES:
        vals = np.zeros(src.size)
        vals[m] = grid[name][src[m]]
        out[name] = vals
    if NORMAL_FIELD in grid:
        n = np.zeros((src.size, 3))
        n[m] = grid[NORMAL_FIELD][src[m]]
        n[m & (np.arange(src.size) >= grid[NORMAL_FIELD].shape[0]), 1] *= -1.0
        centres = np.nonzero(~m)[0]
        n[centres, 2] = np.where(np.arange(centres.size) == 0, -1.0, 1.0)
        out[NORMAL_FIELD] = n
    return out
