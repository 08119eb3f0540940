"""Meshes of a surface for export and plots: the (u, v) grid, mirror image, caps, point fields.

The mesh is the structured (u, v) grid of :meth:`GoursatSurface.mesh` at
deformation h, optionally completed by

* ``mirror=True``: the mirror image y -> -y.  The u ends whose rest contour
  lies on the x axis (|y| <= 1e-9 scale for every v) are the seams; a seam
  that is still on y = 0 at h is welded (one vertex per seam point, snapped
  to y = 0), otherwise it stays open (the deformed shell opens or overlaps
  there).  No seam at rest raises :class:`MeshExportError`.
* ``caps=True`` (banana family, with ``mirror``): a planar fan at each v end
  (z = z(v_end, h) is the same for every u), so the rest shell is closed.
  The fan centre is a point of the cap polygon's kernel (a linear program)
  when it is star-shaped, else its area centroid.

Orientation: the horizontal part of S_u x S_v is z' (S_u x e_z) (S_u is
horizontal and z' > 0), so it points out of the section exactly when the rest
section, closed by its chord, runs counter-clockwise; otherwise every
triangle is flipped.  Mirror triangles are reversed (a reflection reverses
orientation) and caps face +z at the top, -z at the bottom: the closed shell is
oriented outward (positive signed volume).

Point data (VTU, VTK): K, H, k1, k2 of :meth:`GoursatSurface.curvatures` at h
(H, k1, k2 refer to n = S_u x S_v of the parametrisation; a mirror vertex
carries the values of its original) and the bending energy density
``bending_density`` = Dk1^2 + 2 nu Dk1 Dk2 + Dk2^2, Dk_i = k_i(h) - k_i(0)
(``nu`` = Poisson's ratio).  Cap centres carry 0 (a plane).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import DomainError, MeshExportError
from ..model.surface import GoursatSurface

__all__ = ["FIELD_NAMES", "SEAM_RTOL", "as_surface", "build_mesh", "check_grid", "check_poisson_ratio",
           "gather_fields", "grid_fields", "mesh_arrays", "mesh_fields"]

FIELD_NAMES = ("K", "H", "k1", "k2", "bending_density")
#: Seam tolerance relative to the mesh scale (max |coordinate|).
SEAM_RTOL = 1e-9
_BANANA_NAMES = ("banana", "banana_circle")


def as_surface(surface: Any) -> GoursatSurface:
    """Accept a GoursatSurface or a Banana (its ``.surface``)."""
    inner = getattr(surface, "surface", None)
    if isinstance(inner, GoursatSurface):
        return inner
    if isinstance(surface, GoursatSurface):
        return surface
    raise MeshExportError(
        f"surface: expected a gs.GoursatSurface or a gs.Banana, got {type(surface).__name__}. Pass e.g. gs.banana(...).surface."
    )


def check_grid(n_u: Any, n_v: Any) -> None:
    """Grid counts are integers >= 2, else DomainError."""
    for name, n in (("n_u", n_u), ("n_v", n_v)):
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2:
            raise DomainError(f"mesh {name}: expected an integer >= 2, got {n!r}. Pass e.g. {name}=64.")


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
    res = linprog(np.array([0.0, 0.0, -1.0]), A_ub=A_ub, b_ub=b_ub,
                  bounds=[(None, None), (None, None), (None, scale)], method="highs")
    if res.status == 0 and res.x[2] > SEAM_RTOL * scale:
        return np.asarray(res.x[:2], dtype=np.float64)
    # area centroid (vertex mean if the area vanishes)
    x, y = xy[:, 0], xy[:, 1]
    cr = x * np.roll(y, -1) - np.roll(x, -1) * y
    if abs(A2) > 0:
        return np.array([np.sum((x + np.roll(x, -1)) * cr), np.sum((y + np.roll(y, -1)) * cr)]) / (6.0 * A2)
    return xy.mean(axis=0)


def build_mesh(surface: Any, h: float, n_u: int, n_v: int, mirror: bool,
               caps: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(vertices, triangles, source): source[k] is the grid index (i * n_v + j) of vertex k, -1 for cap centres."""
    s = as_surface(surface)
    check_grid(n_u, n_v)
    h = float(h)
    if caps and not mirror:
        raise MeshExportError("caps: expected mirror=True with caps=True, got mirror=False. The caps close the mirrored shell.")
    if caps and s.name not in _BANANA_NAMES:
        raise MeshExportError(
            f"caps: expected a banana-family surface (gs.banana(...).surface), got a surface named {s.name!r}. "
            "Export without caps."
        )
    verts, tri = s.mesh(h, n_u, n_v)
    verts = np.array(verts, dtype=np.float64)
    tri = np.array(tri, dtype=np.int64)
    uu = np.linspace(*s.u_range, n_u)
    v_mid = float(np.linspace(*s.v_range, n_v)[n_v // 2])
    # Orientation from the rest section (see the module docstring).
    rest_mid = s.points(uu, v_mid, 0.0)
    if _shoelace(rest_mid[:, :2]) < 0:
        tri = tri[:, ::-1].copy()
    src = np.arange(n_u * n_v, dtype=np.int64)
    if not mirror:
        return verts, tri, src

    scale = max(float(np.max(np.abs(verts))), 1e-300)
    tol = SEAM_RTOL * scale
    grid = verts.reshape(n_u, n_v, 3)
    seams = []
    rest_ends = {0: s.points(uu[0], np.linspace(*s.v_range, n_v), 0.0), n_u - 1: s.points(uu[-1], np.linspace(*s.v_range, n_v), 0.0)}
    for i in (0, n_u - 1):
        if float(np.max(np.abs(rest_ends[i][:, 1]))) <= tol:
            seams.append(i)
    if not seams:
        off = min(float(np.max(np.abs(rest_ends[i][:, 1]))) for i in (0, n_u - 1))
        raise MeshExportError(
            f"mirror: expected the rest contour to start or end on the x axis (|y| <= {SEAM_RTOL:g} * {scale:.6g} at "
            f"u = {s.u_range[0]!r} or u = {s.u_range[1]!r}), got |y| up to {off:.3g} at both ends. "
            "Export without mirror=True (the mirror image would not join the surface)."
        )
    welded = [i for i in seams if float(np.max(np.abs(grid[i, :, 1]))) <= tol]
    for i in welded:
        grid[i, :, 1] = 0.0
    verts = grid.reshape(-1, 3)

    is_welded = np.zeros(n_u, dtype=bool)
    is_welded[welded] = True
    row_w = np.repeat(is_welded, n_v)
    n0 = n_u * n_v
    mirror_src = np.nonzero(~row_w)[0]
    mapping = np.arange(n0, dtype=np.int64)  # index of the mirror image of grid vertex k
    mapping[mirror_src] = n0 + np.arange(mirror_src.size)
    mverts = verts[mirror_src] * np.array([1.0, -1.0, 1.0])
    mtri = mapping[tri][:, ::-1]
    V = np.concatenate([verts, mverts])
    T = np.concatenate([tri, mtri])
    S = np.concatenate([src, mirror_src])
    if not caps:
        return V, T, S

    centres, cap_tris = [], []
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


def mesh_arrays(surface: Any, h: float, n_u: int = 64, n_v: int = 64, mirror: bool = False,
                caps: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (n, 3) and triangles (m, 3) int64 of the exported mesh (see the module docstring).

    Without mirror or caps: the grid of :meth:`GoursatSurface.mesh` (vertex
    (i, j) is row i * n_v + j), triangles oriented outward.

    Examples
    --------
    >>> import goursat_sym as gs
    >>> s = gs.GoursatSurface(U1="2 + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)",
    ...                       u_range=(0, 2), v_range=(-1, 1))
    >>> V, T = mesh_arrays(s, 0.0, 8, 5)
    >>> V.shape, T.shape
    ((40, 3), (56, 3))
    """
    V, T, _ = build_mesh(surface, h, n_u, n_v, mirror, caps)
    return V, T


def grid_fields(s: GoursatSurface, h: float, n_u: int, n_v: int, nu: float) -> dict[str, np.ndarray]:
    """The five point fields on the flat (u, v) grid, index i * n_v + j."""
    U, V = np.meshgrid(np.linspace(*s.u_range, n_u), np.linspace(*s.v_range, n_v), indexing="ij")
    U, V = U.ravel(), V.ravel()
    c = s.curvatures(U, V, h)
    c0 = s.curvatures(U, V, 0.0)
    d1, d2 = c.k1 - c0.k1, c.k2 - c0.k2
    with np.errstate(invalid="ignore"):
        dens = d1 * d1 + 2.0 * nu * d1 * d2 + d2 * d2
    # A positive definite form (|nu| < 1) of an infinite curvature change is +inf (h = h_max at the v ends).
    dens = np.where(np.isfinite(d1) & np.isfinite(d2), dens, np.inf)
    return {"K": c.K, "H": c.H, "k1": c.k1, "k2": c.k2, "bending_density": dens}


def check_poisson_ratio(nu: Any) -> float:
    """``nu`` as a float in (-1, 0.5], else MeshExportError."""
    try:
        p = float(nu)
    except (TypeError, ValueError):
        p = math.nan
    if not (math.isfinite(p) and -1.0 < p <= 0.5):
        raise MeshExportError(f"nu: expected Poisson's ratio in (-1, 0.5], got {nu!r}. Pass e.g. nu=0.3 "
                              "(grid counts are n_u, n_v).")
    return p


def mesh_fields(surface: Any, h: float, n_u: int = 64, n_v: int = 64, mirror: bool = False, caps: bool = False,
                nu: float = 0.3) -> dict[str, np.ndarray]:
    """Per-vertex K, H, k1, k2 and bending_density, aligned with :func:`mesh_arrays` (cap centres 0)."""
    s = as_surface(surface)
    p = check_poisson_ratio(nu)
    _, _, src = build_mesh(s, h, n_u, n_v, mirror, caps)
    return gather_fields(grid_fields(s, float(h), n_u, n_v, p), src)


def gather_fields(grid: dict[str, np.ndarray], src: np.ndarray) -> dict[str, np.ndarray]:
    """The grid fields at each mesh vertex (``src`` from :func:`build_mesh`; cap centres get 0)."""
    out = {}
    for name in FIELD_NAMES:
        vals = np.zeros(src.size)
        m = src >= 0
        vals[m] = grid[name][src[m]]
        out[name] = vals
    return out
