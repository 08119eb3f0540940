"""The numbers behind the interactive view: vertices, one field, fold lines and energies at each h (NumPy only).

Every frame shares one triangulation: the structured (u, v) grid of
:func:`~goursat_sym.app.meshing.mesh_arrays` (``mirror=False``, no caps), so
a frame only carries new coordinates and field values.  The arrays hold that
one half even with ``mirror``: the page draws the image y -> -y itself
(:mod:`goursat_sym.app.view.mirror`), unwelded at the seams (unlike the exported mesh, whose
welding depends on h: the closing seam of a closed shell opens for h > 0).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from ...errors import DivergenceWarning, ViewError
from ...model.surface import GoursatSurface
from ...runtime.budget import transient
from ..meshing import mesh_arrays, mesh_fields

__all__ = [
    "ENERGY_RTOL",
    "ENERGY_CURVE_POINTS",
    "VIEW_VERTEX_BYTES",
    "VIEW_FRAME_BYTES",
    "ViewFrames",
    "compute_frames",
    "colour_range",
    "view_bytes",
]

#: Relative accuracy of the energies of the E(h) panel (a plot, not a table).
ENERGY_RTOL = 1e-6
#: Points of the E(h) curve on [0, 0.99 h_max], besides the frames' own h values.
ENERGY_CURVE_POINTS = 33
# Peak bytes of a view (:func:`view_bytes`), fitted to the resident-memory peaks of views of 1 frame of
# 1000 x 1000 and 24 frames of 204 x 204 (scripts/measure_memory.py: 403 and 207 B), rounded up ~10 %.
#: Per vertex drawn: one frame's mesh and fields being computed, the shared triangles in the figure and file.
VIEW_VERTEX_BYTES = 448
#: Per vertex and frame: the stacked float32 vertices and float64 values, plotly's copies, the base64 text.
VIEW_FRAME_BYTES = 232


def view_bytes(n_nodes: int, frames: int, mirror: bool) -> int:
    """Estimated peak bytes of a view of ``frames`` frames of an n_nodes grid (doubled by the mirror).

    The file holds one half, but the figure as drawn (``ShellView.figure``, built on first use) holds
    the image too: the estimate keeps counting it.
    """
    drawn = n_nodes * (2 if mirror else 1)
    return drawn * (VIEW_VERTEX_BYTES + frames * VIEW_FRAME_BYTES) + transient(n_nodes)


@dataclass(frozen=True)
class ViewFrames:
    """Per-frame arrays of the view (frame k is h = ``hs[k]``).

    Attributes
    ----------
    hs : (F,) float64
    triangles : (m, 3) int32, shared by every frame
    vertices : (F, n, 3) float32, the grid (without its mirror image)
    values : (F, n) float64, the field at each vertex (+-inf where it diverges at h = h_max)
    folds : (F, L, 3) float32, the fold lines u = u_fold as one polyline with NaN rows
        between the pieces; L = 0 without folds
    energy_h : (P,) float64, sorted h of the E(h) curve (includes every frame's h); empty without energies
    energies : dict "bending", "fold", "total" -> (P,) float64 (+inf where divergent); empty without energies
    frame_index : (F,) int, position of ``hs[k]`` in ``energy_h``
    mirror : bool, whether the view draws the image y -> -y of the grid and the fold lines too
    """

    hs: np.ndarray
    triangles: np.ndarray
    vertices: np.ndarray
    values: np.ndarray
    folds: np.ndarray
    energy_h: np.ndarray
    energies: dict[str, np.ndarray]
    frame_index: np.ndarray
    mirror: bool = False


def _fold_lines(s: GoursatSurface, h: float, n_v: int) -> np.ndarray:
    """S(u_fold, v, h) for v on the grid's n_v values, per fold, NaN rows between them."""
    vv = np.linspace(*s.v_range, n_v)  # type: ignore[call-overload, misc]  # not None once built
    pieces = [s.points(float(uf), vv, h) for uf in s.folds]
    if not pieces:
        return np.zeros((0, 3), dtype=np.float32)
    gap = np.full((1, 3), np.nan)
    rows = [x for p in pieces for x in (p, gap)][:-1]
    return np.concatenate(rows).astype(np.float32)


def _energies(s: GoursatSurface, hs: np.ndarray, nu: float) -> tuple[np.ndarray, dict[str, np.ndarray], np.ndarray]:
    """Bending, fold and total energy on [0, 0.99 h_max] plus the frames' h (sorted, unique)."""
    grid = np.linspace(0.0, 0.99 * s.h_max, ENERGY_CURVE_POINTS)
    eh = np.unique(np.concatenate([grid, hs]))
    with warnings.catch_warnings():
        # +inf at h = h_max is expected here: the panel leaves that point out.
        warnings.simplefilter("ignore", DivergenceWarning)
        eb = np.asarray(s.bending_energy(eh, nu=nu, rtol=ENERGY_RTOL), dtype=np.float64)
    ef = np.asarray(s.fold_energy(eh, rtol=ENERGY_RTOL), dtype=np.float64) if s.folds else np.zeros_like(eh)
    idx = np.searchsorted(eh, hs)
    return eh, {"bending": eb, "fold": ef, "total": eb + ef}, idx


def compute_frames(
    s: GoursatSurface, hs: np.ndarray, field: str, n_u: int, n_v: int, mirror: bool, nu: float, energy: bool
) -> ViewFrames:
    """The arrays of every frame (arguments already checked by :func:`goursat_sym.app.view.view`)."""
    verts, vals, folds = [], [], []
    T0: np.ndarray | None = None
    tri = np.zeros((0, 3), dtype=np.int64)
    for h in hs:
        V, T = mesh_arrays(s, float(h), n_u, n_v, False, False)
        f = mesh_fields(s, float(h), n_u, n_v, False, False, nu)[field]
        if T0 is None:
            T0 = T
        elif not np.array_equal(T, T0):
            raise ViewError(
                f"mesh: expected one triangulation for every h, got a different one at h = {float(h)!r} "
                f"({T.shape[0]} triangles, {T0.shape[0]} at h = {float(hs[0])!r}). Draw one h at a time."
            )
        tri = T
        verts.append(V.astype(np.float32))
        vals.append(np.asarray(f, dtype=np.float64))
        folds.append(_fold_lines(s, float(h), n_v))
    if energy:
        eh, en, idx = _energies(s, hs, nu)
    else:
        eh, en, idx = np.zeros(0), {}, np.zeros(hs.size, dtype=np.int64)
    return ViewFrames(
        hs=hs,
        triangles=tri.astype(np.int32),
        vertices=np.stack(verts),
        values=np.stack(vals),
        folds=np.stack(folds),
        energy_h=eh,
        energies=en,
        frame_index=idx,
        mirror=mirror,
    )


def colour_range(values: np.ndarray) -> tuple[float, float]:
    """(cmin, cmax) over every frame's finite values; a constant field gets a symmetric margin."""
    finite = values[np.isfinite(values)]
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    if not hi > lo:
        pad = 0.5 * max(abs(lo), 1.0)
        lo, hi = lo - pad, hi + pad
    return lo, hi
