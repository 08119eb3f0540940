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
from ..model.renamed import RENAMED_WITH_POISSON, check_renamed
from .meshing import (
    FIELD_NAMES,
    NORMAL_FIELD,
    as_surface,
    build_mesh,
    check_poisson_ratio,
    gather_fields,
    grid_fields,
    mesh_arrays,
    mesh_fields,
)

__all__ = ["FORMATS", "FIELD_NAMES", "NORMAL_FIELD", "mesh_arrays", "mesh_fields", "write_mesh"]

#: Supported formats; the first two carry the point data.
FORMATS = MESH_FORMATS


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


def write_mesh(surface: Any, path: str | os.PathLike[str], h: float, n_u: int | None = None,
               n_v: int | None = None, fmt: str | None = None, mirror: bool = False, caps: bool = False,
               fields: bool = True, nu: float = POISSON, *, u_nodes: Any = None, v_nodes: Any = None,
               **renamed: Any) -> Path:
    """Write the mesh of ``surface`` at deformation ``h`` to ``path`` (atomically) and return the path.

    Parameters
    ----------
    surface : GoursatSurface or Banana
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
        with planar fans (banana family, needs ``mirror``).
    nu : float
        Poisson's ratio in the bending density (default 0.3).
    u_nodes, v_nodes : array_like, optional
        Explicit grid nodes instead of ``n_u`` / ``n_v`` (sorted, from one end
        of the range to the other; ``u_nodes`` must contain every fold,
        junction and tangency point).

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

    check_renamed("write_mesh", renamed, RENAMED_WITH_POISSON)
    path = Path(path)
    f = _format(path, fmt)
    s = as_surface(surface)
    p = check_poisson_ratio(nu)
    nodes = dict(u_nodes=u_nodes, v_nodes=v_nodes)
    V, T, src = build_mesh(s, h, n_u, n_v, mirror, caps, **nodes)
    point_data = (gather_fields(grid_fields(s, float(h), n_u, n_v, p, **nodes), src)
                  if (fields and f in MESH_FIELD_FORMATS) else {})
    if f == "ply":
        T = T.astype(np.int32)  # PLY has no 64-bit integers (meshio would warn and cast)
    mesh = meshio.Mesh(points=V, cells=[("triangle", T)], point_data=point_data)
    kwargs: dict[str, Any] = {"stl": {"binary": True}, "ply": {"binary": True}}.get(f, {})
    _write_atomic_mesh(meshio, mesh, path, f, kwargs)
    return path


def _write_atomic_mesh(meshio: Any, mesh: Any, path: Path, fmt: str, kwargs: dict[str, Any]) -> None:
    """meshio writes the temporary file (its format from the suffix), :func:`~goursat_sym.atomic.replace_atomic` the rest."""
    try:
        replace_atomic(path, lambda tmp: meshio.write(tmp, mesh, file_format=fmt, **kwargs), suffix=f".tmp.{fmt}")
    except OutputError as exc:
        raise MeshExportError(
            f"mesh destination: expected a writable folder and file {str(path)!r}, got {exc}"
        ) from exc
