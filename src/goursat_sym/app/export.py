"""Mesh export (meshio): VTU/VTK with curvature fields, PLY/OBJ/STL geometry.

The mesh, its mirror image and caps, and the point data come from
:mod:`goursat_sym.app.meshing`: grid lines on every fold, junction and tangency
point (no triangle cuts a crease), and point fields that follow the file's
triangle orientation (the ``normal`` field is the unit normal the triangles
face; H, k1, k2 refer to it, so a mean curvature computed from the file's own
triangles agrees in sign with H).  Files are written atomically: a temporary file
with the format's suffix in the destination folder (``file_format`` given
explicitly), fsynced, then :func:`os.replace`; on any failure the temporary
file is removed.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import replace_atomic
from ..constants import MESH_FIELD_FORMATS, MESH_FORMATS, POISSON
from ..errors import MeshExportError, OutputError
from ..runtime.budget import check, transient
from .meshing import (
    FIELD_NAMES,
    FIELD_NODE_BYTES,
    FIELD_VERTEX_BYTES,
    KEPT_VERTEX_BYTES,
    NORMAL_FIELD,
    as_surface,
    build_mesh,
    check_grid_budget,
    check_poisson_ratio,
    gather_fields,
    grid_fields,
    mesh_arrays,
    mesh_bytes,
    mesh_fields,
)

__all__ = [
    "FORMATS",
    "FIELD_NAMES",
    "NORMAL_FIELD",
    "check_export",
    "export_bytes",
    "file_bytes",
    "mesh_arrays",
    "mesh_fields",
    "write_mesh",
    "write_points",
]

#: Supported formats; the first two carry the point data.
FORMATS = MESH_FORMATS

# Per-vertex costs of a written mesh (a vertex and its two triangles), measured on 10^5 .. 10^6-node grids
# (scripts/measure_memory.py): the file, and meshio's peak while writing it (beyond the arrays it is given).
#: File bytes per vertex, geometry only (VTU is zlib-compressed: a measured, data-dependent size).
FILE_VERTEX_BYTES = {"vtu": 40, "vtk": 96, "ply": 50, "obj": 106, "stl": 100}
#: File bytes per vertex of the point data (K, H, k1, k2, bending_density, normal) in VTU / VTK.
FILE_FIELD_BYTES = 64
#: meshio's peak while writing, per vertex (rounded up ~15 % from the measured 180, 97, 28, 0, 399).
WRITE_VERTEX_BYTES = {"vtu": 208, "vtk": 112, "ply": 32, "obj": 16, "stl": 464}


def _format(path: Path, fmt: str | None) -> str:
    supported = ", ".join(FORMATS)
    if fmt is None:
        ext = path.suffix.lower().lstrip(".")
        if ext not in FORMATS:
            raise MeshExportError(
                f"mesh format: expected a suffix among {supported}, got {path.suffix or 'none'!r} in {path.name!r}. "
                "Use one of those suffixes or pass fmt=."
            )
        return ext
    f = str(fmt).lower().lstrip(".")
    if f not in FORMATS:
        raise MeshExportError(f"mesh format: expected one of {supported}, got {fmt!r}. Pass one of those as fmt=.")
    return f


def write_mesh(
    surface: Any,
    path: str | os.PathLike[str],
    h: float,
    n_u: int | None = None,
    n_v: int | None = None,
    fmt: str | None = None,
    mirror: bool = False,
    caps: bool = False,
    fields: bool = True,
    nu: float = POISSON,
    *,
    u_nodes: Any = None,
    v_nodes: Any = None,
) -> Path:
    """Write the mesh of ``surface`` at deformation ``h`` to ``path`` (atomically) and return the path.

    Parameters
    ----------
    surface : GoursatSurface, or a member of a family (an object whose ``.surface`` is one)
    path : path-like
        Destination; the format comes from its suffix unless ``fmt`` is given.
    h : float
        Deformation parameter, 0 <= h <= h_max.
    n_u, n_v : int, optional
        Grid points along u and v (>= 2, default 64); grid lines on every fold,
        junction and tangency point, the others spread by arc length.
    fmt : {"vtu", "vtk", "ply", "obj", "stl"}, optional
        "vtu" and "vtk" carry the point data (K, H, k1, k2, bending_density and
        the unit ``normal`` the fields refer to, the one the triangles face)
        when ``fields``; the others hold geometry only.
    mirror, caps : bool
        Add the mirror image y -> -y (welded on the seams); close the v ends
        with planar fans (needs ``mirror``, and a member whose family closes it:
        :meth:`~goursat_sym.model.families.Family.closed_by_mirror`).
    nu : float
        Poisson's ratio in the bending density (default 0.3).
    u_nodes, v_nodes : array_like, optional
        Explicit grid nodes instead of ``n_u`` / ``n_v`` (sorted, from one end
        of the range to the other; ``u_nodes`` must contain every fold,
        junction and tangency point).

    Raises
    ------
    MemoryBudgetError
        The mesh, its fields and meshio's copies (:func:`export_bytes`) would exceed the memory budget;
        raised before anything is built.

    Examples
    --------
    >>> import tempfile, pathlib, meshio, goursat_sym as gs
    >>> s = gs.GoursatSurface(U1="2 + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)",
    ...                       u_range=(0, 2), v_range=(-1, 1))
    >>> p = write_mesh(s, pathlib.Path(tempfile.mkdtemp()) / "s.vtu", 0.3, n_u=8, n_v=5)
    >>> m = meshio.read(p); len(m.points), sorted(m.point_data)
    (40, ['H', 'K', 'bending_density', 'k1', 'k2', 'normal'])
    """
    import meshio

    path = Path(path)
    f = _format(path, fmt)
    s = as_surface(surface)
    p = check_poisson_ratio(nu)
    nodes = dict(u_nodes=u_nodes, v_nodes=v_nodes)
    with_fields = bool(fields) and f in MESH_FIELD_FORMATS
    check_export(n_u, n_v, f, mirror, with_fields, u_nodes=u_nodes, v_nodes=v_nodes)
    V, T, src = build_mesh(s, h, n_u, n_v, mirror, caps, **nodes)
    point_data = gather_fields(grid_fields(s, float(h), n_u, n_v, p, **nodes), src) if with_fields else {}
    if f == "ply":
        T = T.astype(np.int32)  # PLY has no 64-bit integers (meshio would warn and cast)
    mesh = meshio.Mesh(points=V, cells=[("triangle", T)], point_data=point_data)
    kwargs: dict[str, Any] = {"stl": {"binary": True}, "ply": {"binary": True}}.get(f, {})
    _write_atomic_mesh(meshio, mesh, path, f, kwargs)
    return path


def check_export(
    n_u: Any,
    n_v: Any,
    fmt: str,
    mirror: bool = False,
    fields: bool = False,
    *,
    u_nodes: Any = None,
    v_nodes: Any = None,
) -> tuple[int, int]:
    """The grid size of a :func:`write_mesh` call, its counts checked (DomainError) and its peak against the budget.

    Raises :class:`~goursat_sym.errors.MemoryBudgetError` (before anything is built) when
    :func:`export_bytes` exceeds the memory budget.
    """
    with_fields = bool(fields) and fmt in MESH_FIELD_FORMATS
    return check_grid_budget(
        "mesh export",
        n_u,
        n_v,
        u_nodes,
        v_nodes,
        lambda n: export_bytes(n, fmt, mirror, with_fields),
        f"{' with its mirror image' * bool(mirror)} written as {fmt}{' with point fields' * with_fields}",
    )


def export_bytes(n_nodes: int, fmt: str, mirror: bool = False, fields: bool = False) -> int:
    """Estimated peak bytes of :func:`write_mesh` on an n_nodes grid: the largest of its three phases.

    Building the mesh (:func:`~goursat_sym.app.meshing.mesh_bytes`); the point fields beside the mesh;
    meshio writing the mesh and the gathered fields.
    """
    k = 2 if mirror else 1
    kept = n_nodes * k * KEPT_VERTEX_BYTES
    phases = [mesh_bytes(n_nodes, mirror)]
    if fields:
        phases.append(kept + n_nodes * (FIELD_NODE_BYTES + k * FIELD_VERTEX_BYTES) + transient(n_nodes))
    written = WRITE_VERTEX_BYTES[fmt] + (FIELD_VERTEX_BYTES if fields else 0)
    phases.append(kept + n_nodes * k * written + transient(n_nodes))
    return max(phases)


def file_bytes(n_nodes: int, fmt: str, mirror: bool = False, fields: bool = False) -> int:
    """Estimated size of the file :func:`write_mesh` writes for an n_nodes grid (within ~10 %)."""
    per_vertex = FILE_VERTEX_BYTES[fmt] + (FILE_FIELD_BYTES if fields and fmt in MESH_FIELD_FORMATS else 0)
    return n_nodes * (2 if mirror else 1) * per_vertex


def _write_atomic_mesh(meshio: Any, mesh: Any, path: Path, fmt: str, kwargs: dict[str, Any]) -> None:
    """meshio writes the temporary file (its format from the suffix), :func:`~goursat_sym.atomic.replace_atomic`
    the rest.
    """
    try:
        replace_atomic(path, lambda tmp: meshio.write(tmp, mesh, file_format=fmt, **kwargs), suffix=f".tmp.{fmt}")
    except OutputError as exc:
        raise MeshExportError(
            f"mesh destination: expected a writable folder and file {str(path)!r}, got {exc}"
        ) from exc


def write_points(
    path: str | os.PathLike[str],
    points: np.ndarray,
    triangles: np.ndarray | None = None,
    point_data: dict[str, np.ndarray] | None = None,
    fmt: str | None = None,
) -> Path:
    """Write points (n, 3) with their triangles (else one vertex cell per point) and point fields, atomically.

    For measured points and their residuals (``goursat-sym fit``); the fields need vtu or vtk.  Checked
    against the memory budget before meshio copies the arrays.

    >>> import tempfile, pathlib, meshio
    >>> p = write_points(pathlib.Path(tempfile.mkdtemp()) / "r.vtu", np.eye(3), point_data={"d": np.zeros(3)})
    >>> sorted(meshio.read(p).point_data)
    ['d']
    """
    import meshio

    path = Path(path)
    f = _format(path, fmt)
    pts = np.asarray(points, dtype=float)
    fields = dict(point_data or {})
    if fields and f not in MESH_FIELD_FORMATS:
        raise MeshExportError(
            f"points export: expected a format with point data ({', '.join(MESH_FIELD_FORMATS)}) "
            f"for the fields {sorted(fields)}, got {f!r}. Write a .vtu or .vtk file."
        )
    n = len(pts)
    check(
        "points export",
        n * (KEPT_VERTEX_BYTES + WRITE_VERTEX_BYTES[f] + 8 * len(fields)) + transient(n),
        f"{n:,} points written as {f}",
        "Write fewer points",
    )
    cells = (
        [("triangle", np.asarray(triangles, dtype=np.int32 if f == "ply" else np.int64))]
        if triangles is not None
        else [("vertex", np.arange(n, dtype=np.int64)[:, None])]
    )
    mesh = meshio.Mesh(points=pts, cells=cells, point_data={k: np.asarray(x, dtype=float) for k, x in fields.items()})
    kwargs: dict[str, Any] = {"stl": {"binary": True}, "ply": {"binary": True}}.get(f, {})
    _write_atomic_mesh(meshio, mesh, path, f, kwargs)
    return path
