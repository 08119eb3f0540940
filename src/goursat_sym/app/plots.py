"""Matplotlib figures: the shell coloured by a field, energies against h, z = 0 traces.

Matplotlib is imported inside the functions; figures are built on the Agg
canvas (``matplotlib.figure.Figure``, no pyplot state), so nothing here needs
a display.  Each ``plot_*`` function returns its Figure (the one of ``ax``
when an axes is given); :func:`save_figure` writes it atomically.
"""

from __future__ import annotations

import io
import os
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import write_atomic
from ..constants import POISSON
from ..errors import DivergenceWarning, PlotError
from ..model.families import member_family
from .meshing import as_surface, build_mesh, check_grid_budget, check_poisson_ratio, gather_fields, grid_fields

__all__ = [
    "FIELDS",
    "DEFAULT_H_SPAN",
    "default_h_grid",
    "plot_shell",
    "plot_shells",
    "plot_energy",
    "force_lines",
    "plot_traces",
    "save_figure",
]

#: The h range of :func:`default_h_grid` when h_max is infinite (V1' = 0 on v_range: every h >= 0 is allowed).
DEFAULT_H_SPAN = 1.0

#: Field name -> colour bar label; "bending" is an alias of "bending_density".
FIELDS = {
    "K": "Gaussian curvature K",
    "H": "mean curvature H",
    "k1": "principal curvature k1",
    "k2": "principal curvature k2",
    "bending_density": "bending density Dk1² + 2ν Dk1 Dk2 + Dk2²",
}
_ALIASES = {"bending": "bending_density"}
#: Peak bytes per vertex of a shell panel: the mesh, its fields and matplotlib's polygons (measured 1233 on a
#: 600 x 600 grid, scripts/measure_memory.py), rounded up.
PLOT_VERTEX_BYTES = 1400


def _new_figure(ax: Any, projection: str | None = None, figsize: tuple[float, float] = (6.4, 4.8)):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    if ax is not None:
        if projection == "3d" and getattr(ax, "name", None) != "3d":
            raise PlotError(
                f"ax: expected a 3-D axes (projection='3d'), got {type(ax).__name__}. "
                "Create it with fig.add_subplot(projection='3d') or pass ax=None."
            )
        return ax.figure, ax
    fig = Figure(figsize=figsize, dpi=120)
    FigureCanvasAgg(fig)
    return fig, fig.add_subplot(projection=projection) if projection else fig.add_subplot()


def plot_shell(
    surface: Any,
    h: float,
    field: str = "K",
    n_u: int = 64,
    n_v: int = 64,
    mirror: bool = False,
    ax: Any = None,
    nu: float = POISSON,
) -> Any:
    """3-D view of the shell at h, each triangle coloured by the mean of ``field`` at its vertices.

    ``field`` is one of K, H, k1, k2, bending_density (alias bending); see
    :func:`goursat_sym.app.export.mesh_fields`.
    """
    from matplotlib import colormaps
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    name = _ALIASES.get(field, field)
    if name not in FIELDS:
        raise PlotError(
            f"field: expected one of {sorted(FIELDS) + sorted(_ALIASES)}, got {field!r}. Pick one of those."
        )
    s = as_surface(surface)
    p = check_poisson_ratio(nu)
    _check_panels(n_u, n_v, mirror, 1)
    V, T, src = build_mesh(s, h, n_u, n_v, mirror, False)
    vals = gather_fields(grid_fields(s, float(h), n_u, n_v, p), src)[name][T].mean(axis=1)
    fig, ax = _new_figure(ax, "3d", figsize=(7.0, 5.6))
    finite = vals[np.isfinite(vals)]  # +-inf at h = h_max on the v ends: drawn with the end colours
    lo, hi = (float(np.min(finite)), float(np.max(finite))) if finite.size else (0.0, 1.0)
    if not hi > lo:
        lo, hi = lo - 0.5 * max(abs(lo), 1e-300), hi + 0.5 * max(abs(hi), 1e-300)
    norm = Normalize(lo, hi)
    cmap = colormaps["viridis"]
    poly = Poly3DCollection(V[T], facecolors=cmap(norm(vals)), edgecolors="none", linewidths=0.0)
    ax.add_collection3d(poly)
    lo_v, hi_v = V.min(axis=0), V.max(axis=0)
    mid, half = 0.5 * (lo_v + hi_v), 0.5 * float(np.max(hi_v - lo_v))
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(mid[2] - half, mid[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")
    ax.set_title(f"{name} at h = {float(h):.4g}")
    fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), ax=ax, shrink=0.7, label=FIELDS[name])
    return fig


def _check_panels(n_u: Any, n_v: Any, mirror: bool, panels: int) -> None:
    """DomainError for bad counts; MemoryBudgetError when the panels' polygons would exceed the budget."""
    per = PLOT_VERTEX_BYTES * (2 if mirror else 1) * panels
    check_grid_budget(
        "plot shell",
        n_u,
        n_v,
        None,
        None,
        lambda n: n * per,
        f"{' with its mirror image' * bool(mirror)} in {panels} panel{'s' * (panels > 1)}",
    )


def plot_shells(
    surface: Any, hs: Any, field: str = "K", n_u: int = 64, n_v: int = 64, mirror: bool = False, nu: float = POISSON
) -> Any:
    """One 3-D panel per h (side by side), each as :func:`plot_shell` draws it; returns the Figure."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    hh = np.atleast_1d(np.asarray(hs, dtype=np.float64))
    if hh.ndim != 1 or hh.size == 0:
        raise PlotError(f"hs: expected a non-empty 1-D sequence of h values, got shape {hh.shape}. Pass e.g. [0, 0.3].")
    if hh.size > 6:
        raise PlotError(f"hs: expected at most 6 panels, got {hh.size} values of h. Pass fewer, or use plot energy.")
    _check_panels(n_u, n_v, mirror, hh.size)
    fig = Figure(figsize=(6.0 * hh.size, 5.2), dpi=120)
    FigureCanvasAgg(fig)
    for k, hv in enumerate(hh):
        ax = fig.add_subplot(1, hh.size, k + 1, projection="3d")
        plot_shell(surface, float(hv), field=field, n_u=n_u, n_v=n_v, mirror=mirror, ax=ax, nu=nu)
    return fig


def default_h_grid(surface: Any, n: int = 50) -> np.ndarray:
    """``n`` values of h from 0 to 0.99 h_max, or to :data:`DEFAULT_H_SPAN` when h_max is infinite.

    h_max = inf where V1' = 0 on the whole v_range (V1 constant): then every h >= 0
    is allowed and no fraction of h_max is a number.
    """
    h_max = as_surface(surface).h_max
    top = 0.99 * h_max if np.isfinite(h_max) else DEFAULT_H_SPAN
    return np.linspace(0.0, top, n)


def plot_energy(surface: Any, hs: Any = None, ax: Any = None, force: bool = True, **energy_kw: Any):
    """Bending, fold and total energy against h and, beside them, the actuation force dE/dh.

    ``energy_kw`` go to the energies and forces (nu, B, sigma, rtol, model).  Without
    ``ax``: two panels, E(h) on the left and dE/dh (bending, fold, total) on the right;
    with ``ax``: the energies on it and the total force on a second y axis
    (``ax.twinx()``).  ``force=False`` draws the energies only.  Where the force is
    infinite (h = 0 when w has a zero on u_range, h = h_max) nothing is drawn.
    ``hs=None``: :func:`default_h_grid` (50 values up to 0.99 h_max, or up to
    :data:`DEFAULT_H_SPAN` when h_max is infinite).
    """
    s = as_surface(surface)
    hh = np.atleast_1d(np.asarray(default_h_grid(s) if hs is None else hs, dtype=np.float64))
    if hh.ndim != 1 or hh.size == 0:
        raise PlotError(
            f"hs: expected a non-empty 1-D sequence of h values, got shape {hh.shape}. "
            "Pass e.g. np.linspace(0, 0.2, 9)."
        )
    bend_kw: dict[str, Any] = {k: energy_kw[k] for k in ("nu", "B", "rtol", "model") if k in energy_kw}
    fold_kw: dict[str, Any] = {k: energy_kw[k] for k in ("sigma", "B", "rtol") if k in energy_kw}
    eb = np.asarray(s.bending_energy(hh, **bend_kw), dtype=np.float64)
    ef = np.asarray(s.fold_energy(hh, **fold_kw), dtype=np.float64)
    twin = ax is not None
    if twin:
        fig = ax.figure
    else:
        fig, axes = _panels(2 if force else 1)
        ax = axes[0]
    energy_lines(ax, hh, eb, ef, fold_label=f"fold ({len(s.folds)} fold{'s' if len(s.folds) != 1 else ''})")
    ax.set_ylabel("energy (B = 1 units)" if "B" not in energy_kw else "energy")
    ax.grid(True, alpha=0.3)
    if force:
        fb, ff = _forces(s, hh, bend_kw, fold_kw)
        if twin:
            ax_f = ax.twinx()
            ax_f.plot(hh, fb + ff, "r--", label="total force")
            ax_f.set_ylabel("actuation force dE/dh")
            ax_f.legend(loc="lower right")
        else:
            force_lines(axes[1], hh, fb, ff)
    return fig


def _panels(n: int) -> tuple[Any, list[Any]]:
    """A Figure (Agg canvas) with one row of n 2-D panels."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4 * n, 4.8), dpi=120)
    FigureCanvasAgg(fig)
    return fig, [fig.add_subplot(1, n, k + 1) for k in range(n)]


def _forces(s: Any, hh: np.ndarray, bend_kw: dict[str, Any], fold_kw: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """(dE_b/dh, dE_fold/dh) on hh, +inf at h = h_max (the energy is +inf there) and at an infinite h = 0 limit."""
    ok = hh < s.h_max * (1 - 1e-15)
    fb, ff = np.full(hh.shape, np.inf), np.full(hh.shape, np.inf)
    with warnings.catch_warnings():  # +inf at h = 0 (E ~ sqrt(h)): expected here, and not drawn
        warnings.simplefilter("ignore", DivergenceWarning)
        fb[ok] = s.bending_force(hh[ok], **bend_kw)
    ff[ok] = s.fold_force(hh[ok], **fold_kw)
    return fb, ff


def force_lines(ax: Any, hs: Any, F_b: Any, F_fold: Any) -> None:
    """Draw the bending, fold and total actuation force dE/dh against h on ``ax`` (already computed values)."""
    ax.plot(hs, F_b, "o-", label="bending")
    ax.plot(hs, F_fold, "s-", label="fold")
    ax.plot(hs, np.asarray(F_b) + np.asarray(F_fold), "k-", lw=2, label="total")
    ax.set_xlabel("h")
    ax.set_ylabel("actuation force dE/dh")
    ax.grid(True, alpha=0.3)
    ax.legend()


def energy_lines(ax: Any, hs: Any, E_b: Any, E_fold: Any, paper_style: bool = False, fold_label: str = "fold") -> None:
    """Draw bending, fold and total energy against h on ``ax`` (already computed values).

    ``paper_style``: black dotted / dashed / plain lines, as in the paper's Fig. 3e caption.
    """
    styles = ("k:", "k--", "k-") if paper_style else ("o-", "s-", "k-")
    ax.plot(hs, E_b, styles[0], label="bending")
    ax.plot(hs, E_fold, styles[1], label=fold_label)
    ax.plot(hs, np.asarray(E_b) + np.asarray(E_fold), styles[2], lw=1.5 if paper_style else 2, label="total")
    ax.set_xlabel("h")
    ax.legend(fontsize=8 if paper_style else None)


def plot_traces(surface: Any, hs: Any, ax: Any = None, n: int = 400):
    """Horizontal sections points(u, v_a, h), v_a = 0 clipped to v_range (the z = 0 trace when V2(0) = 0).

    A family's member (not a bare surface) that its mirror image closes
    (:meth:`~goursat_sym.model.families.Family.closed_by_mirror`) also draws the mirror half y -> -y.
    """
    from matplotlib import colormaps

    s = as_surface(surface)
    mirror = s is not surface and member_family(surface).closed_by_mirror(surface)
    hh = np.atleast_1d(np.asarray(hs, dtype=np.float64))
    if hh.ndim != 1 or hh.size == 0:
        raise PlotError(
            f"hs: expected a non-empty 1-D sequence of h values, got shape {hh.shape}. Pass e.g. [0, 0.1, 0.2]."
        )
    va = float(np.clip(0.0, *s.v_range))  # type: ignore[misc]  # not None once built
    uu = np.linspace(*s.u_range, int(n))  # type: ignore[call-overload, misc]  # not None once built
    fig, ax = _new_figure(ax)
    cmap = colormaps["plasma"]
    for k, hv in enumerate(hh):
        p = s.points(uu, va, float(hv))
        x, y = p[:, 0], p[:, 1]
        if mirror:
            x, y = np.concatenate([x, x[::-1]]), np.concatenate([y, -y[::-1]])
        ax.plot(x, y, color=cmap(k / max(hh.size - 1, 1) * 0.85), label=f"h = {hv:.4g}")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_title(f"sections at v = {va:.4g}")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    return fig


def save_figure(fig: Any, path: str | os.PathLike[str], dpi: float | None = None) -> Path:
    """Render ``fig`` to memory in the format of the suffix of ``path`` and write it atomically."""
    path = Path(path)
    fmt = path.suffix.lower().lstrip(".")
    supported = sorted(fig.canvas.get_supported_filetypes())
    if fmt not in supported:
        raise PlotError(
            f"figure format: expected a suffix among {', '.join(supported)}, got {path.suffix or 'none'!r} in "
            f"{path.name!r}. Use e.g. .png."
        )
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=dpi if dpi is not None else "figure")
    return write_atomic(path, buf.getvalue())
