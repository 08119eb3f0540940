"""Measured points: an array, or a scan file (PLY, STL, OBJ, VTU, VTK through meshio; CSV or TXT with NumPy).

A mesh file gives its vertices (duplicates merged: an STL repeats each vertex in every triangle) and its
triangles, which the residual mesh keeps; a CSV gives x, y, z columns (the columns named x, y, z when the
first line is a header, else the first three; comma- or whitespace-separated).  The cost of reading, from
the file's size, is checked against the memory budget before it is read (:mod:`goursat_sym.runtime.budget`),
and the fit's from the number of points and unknowns (:func:`check_fit_budget`).

>>> import tempfile, pathlib
>>> p = pathlib.Path(tempfile.mkdtemp()) / "c.csv"
>>> _ = p.write_text("x,y,z\\n0,0,1\\n1,0,1\\n")
>>> read_scan(p).points.tolist()
[[0.0, 0.0, 1.0], [1.0, 0.0, 1.0]]
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ...errors import ExtraNotInstalledError, FitError
from ...runtime.budget import check, transient

__all__ = [
    "Scan",
    "MESH_SUFFIXES",
    "TEXT_SUFFIXES",
    "READ_BYTES_PER_FILE_BYTE",
    "FIT_POINT_BYTES",
    "read_scan",
    "as_points",
    "check_fit_budget",
]

#: Suffixes read by meshio (the optional extra "export").
MESH_SUFFIXES = (".ply", ".stl", ".obj", ".vtu", ".vtk")
#: Suffixes read as text columns by NumPy.
TEXT_SUFFIXES = (".csv", ".txt", ".xyz")
#: Peak memory of reading a file, per byte of the file (measured on 2 x 10^5-point files, full-precision text,
#: two triangles per vertex: 3.3 CSV, 4.9 PLY, 6.3 STL, 6.5 OBJ; rounded up).
READ_BYTES_PER_FILE_BYTE = {".csv": 6, ".txt": 6, ".xyz": 6, ".ply": 8, ".stl": 10, ".obj": 10, ".vtu": 10, ".vtk": 10}
#: A fit of a cloud, per point and per point and unknown: the foot points of every seed with their tangents and
#: Gauss-Newton temporaries, the residuals, the Jacobian and the solver's copies of it (peak increase measured on
#: 10^5 points: 1.7 KB per point with 2 unknowns, 1.9 KB with 8; rounded up).
FIT_POINT_BYTES = 2048
FIT_UNKNOWN_BYTES = 64


@dataclass(frozen=True)
class Scan:
    """Points (n, 3) and, for a mesh file, its triangles (m, 3) (None for a cloud)."""

    points: np.ndarray
    triangles: np.ndarray | None = None
    source: str = "<array>"


def check_fit_budget(n: int, unknowns: int, what: str = "fit") -> None:
    """A fit on ``n`` points with ``unknowns`` unknowns, against the memory budget (before anything is built)."""
    check(
        what,
        n * (FIT_POINT_BYTES + FIT_UNKNOWN_BYTES * unknowns) + transient(n),
        f"{n:,} points x {unknowns} unknown{'s' if unknowns != 1 else ''}",
        "Fit a subsample of the points (e.g. points[::10])",
    )


def as_points(points: Any, what: str = "points") -> np.ndarray:
    """``points`` as a finite float array (n, 3), or a :class:`~goursat_sym.errors.FitError` naming the first
    bad row.
    """
    try:
        arr = np.asarray(points, dtype=float)
    except (TypeError, ValueError) as exc:
        raise FitError(
            f"{what}: expected an array of shape (n, 3) of real numbers (x, y, z rows), got "
            f"{type(points).__name__} ({exc}). Pass an (n, 3) array or a scan file's path."
        ) from None
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise FitError(
            f"{what}: expected an array of shape (n, 3) (x, y, z rows), got shape {arr.shape}. Pass one point per row."
        )
    bad = ~np.all(np.isfinite(arr), axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        raise FitError(
            f"{what}: expected finite coordinates, got {int(bad.sum())} point(s) with NaN or inf, the "
            f"first at row {i}: {arr[i].tolist()}. Drop those rows (e.g. points[np.isfinite(points).all(1)])."
        )
    return arr


def read_scan(path: str | os.PathLike[str]) -> Scan:
    """The points (and triangles) of a scan file; typed errors for a missing, unknown or malformed file.

    Raises
    ------
    FitError
        A missing file, a suffix other than :data:`MESH_SUFFIXES` and :data:`TEXT_SUFFIXES`, an unreadable
        or empty file, non-finite coordinates.
    ExtraNotInstalledError
        A mesh file without meshio (``pip install 'goursat_sym[export]'``).
    MemoryBudgetError
        The points the file can hold would exceed the memory budget.
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in MESH_SUFFIXES + TEXT_SUFFIXES:
        raise FitError(
            f"points file {str(p)!r}: expected a suffix among {', '.join(MESH_SUFFIXES + TEXT_SUFFIXES)}, "
            f"got {p.suffix or 'none'!r}. Convert the scan to PLY, STL, OBJ or CSV (x, y, z columns)."
        )
    if not p.is_file():
        raise FitError(f"points file {str(p)!r}: expected an existing file, got none there. Check the path.")
    size = p.stat().st_size
    check(
        "points file",
        size * READ_BYTES_PER_FILE_BYTE[suffix],
        f"reading {p.name} ({size:,} bytes)",
        "Subsample the scan first",
    )
    points, triangles = _read_mesh(p) if suffix in MESH_SUFFIXES else (_read_text(p), None)
    if len(points) == 0:
        raise FitError(f"points file {str(p)!r}: expected at least one point, got none. Check the file.")
    return Scan(as_points(points, f"points file {str(p)!r}"), triangles, str(p))


def _read_mesh(p: Path) -> tuple[np.ndarray, np.ndarray | None]:
    try:
        import meshio
    except ImportError as exc:
        raise ExtraNotInstalledError(
            f"points file {str(p)!r}: expected meshio to read {p.suffix} (the optional extra 'export'), got "
            f"ImportError: {exc}. Install it with pip install 'goursat_sym[export]', or give the points as CSV."
        ) from exc
    try:
        mesh = meshio.read(p)
    except Exception as exc:  # meshio raises many kinds (ReadError, ValueError, struct.error ...)
        raise FitError(
            f"points file {str(p)!r}: expected a readable {p.suffix} mesh, got {type(exc).__name__}: "
            f"{exc}. Check the file (or export it again)."
        ) from None
    pts = np.asarray(mesh.points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] not in (2, 3):
        raise FitError(
            f"points file {str(p)!r}: expected 3-D points, got an array of shape {pts.shape}. Export the "
            "scan with x, y, z coordinates."
        )
    if pts.shape[1] == 2:
        raise FitError(f"points file {str(p)!r}: expected 3-D points, got 2-D ones. Export x, y, z.")
    tris = [np.asarray(c.data, dtype=np.int64) for c in mesh.cells if c.type == "triangle"]
    tri = np.concatenate(tris) if tris else None
    uniq, inverse = np.unique(pts, axis=0, return_inverse=True)  # an STL repeats every vertex of every facet
    if len(uniq) < len(pts):
        pts = uniq
        tri = inverse.reshape(-1)[tri] if tri is not None else None
    return pts, tri


def _read_text(p: Path) -> np.ndarray:
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise FitError(
            f"points file {str(p)!r}: expected a readable UTF-8 text file, got {type(exc).__name__}: "
            f"{exc}. Check the file."
        ) from None
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        return np.zeros((0, 3))
    sep = "," if "," in lines[0] else None
    first = [c.strip().lower() for c in lines[0].split(sep)]
    header = not all(_is_float(c) for c in first)
    cols = [0, 1, 2]
    if header:
        if not {"x", "y", "z"} <= set(first):
            raise FitError(
                f"points file {str(p)!r}: expected a header naming the columns x, y, z (or no header), "
                f"got {lines[0]!r}. Name the coordinate columns x, y, z."
            )
        cols = [first.index(c) for c in ("x", "y", "z")]
    body = lines[1:] if header else lines
    try:
        arr = np.loadtxt(body, delimiter=sep, usecols=cols, ndmin=2, dtype=float)
    except (ValueError, IndexError) as exc:
        raise FitError(
            f"points file {str(p)!r}: expected rows of at least three numbers (x, y, z), got "
            f"{type(exc).__name__}: {exc}. Fix the malformed rows."
        ) from None
    return arr


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
