"""See the shell move: one self-contained HTML file with a 3-D view of the shell and an h slider.

:func:`view` draws the shell as a triangle mesh coloured by a field (K, H,
k1, k2 or bending_density, one colour scale for every frame), one frame per
h with a slider and a play button, the folds as lines, and a small E(h)
panel (bending, fold, total) whose markers follow the slider.  The file
inlines plotly.js, so it opens from disk with no server and no network.
With the mirror image the file holds each vertex once: the page's script
draws the image y -> -y (:mod:`~goursat_sym.app.view.page`,
:mod:`~goursat_sym.app.view.mirror`).

plotly is the optional extra ``view`` (``pip install 'goursat_sym[view]'``);
without it :func:`view` raises :class:`~goursat_sym.errors.ExtraNotInstalledError`.
It takes a surface or a family's member (``gs.view(shell, ...)``; the model
knows nothing of views).  What depends on the family
(whether the mirror image closes the shell, how the title names the member) is asked of
it (:func:`goursat_sym.model.families.member_family`).
"""

from __future__ import annotations

import html
import math
import os
import time
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from ...atomic import write_atomic
from ...constants import POISSON
from ...errors import DeformationError, ExtraNotInstalledError, MeshExportError, ViewError
from ...model.families import Family, member_family
from ...model.surface import GoursatSurface
from ...runtime.budget import check
from ..meshing import FIELD_NAMES, as_surface, check_grid, check_poisson_ratio
from ..plots import FIELDS
from .figure import build_figure, mirrored_traces
from .frames import ViewFrames, compute_frames, view_bytes
from .mirror import mirror_figure
from .page import page_html

__all__ = ["DEFAULT_FRAMES", "MAX_VERTEX_FRAMES", "ShellView", "view", "check_hs"]

#: Frames when ``h`` is None: this many values evenly spaced in [0, 0.99 h_max].
DEFAULT_FRAMES = 24
#: Largest (vertices drawn, mirror included) x (frames).  Each vertex-frame stored costs 16 bytes of float32
#: (x, y, z, intensity), 21.3 bytes once base64-encoded (a mirror vertex is computed by the page, not stored):
#: 10^6 of them make up to 21 MB of data next to plotly.js (4.8 MB); the browser keeps every frame decoded in
#: memory and re-uploads the mesh to WebGL on each step.  The default view (64 x 64 grid, mirror, 24 frames)
#: uses 196,608.
MAX_VERTEX_FRAMES = 1_000_000
#: Longest member description in the title (longer ones end in "...").
_TITLE_CHARS = 160


@dataclass(frozen=True)
class ShellView:
    """The written view: ``path`` (the HTML file), ``page`` (the plotly Figure it holds) and ``figure`` (as drawn).

    ``page`` stores the traces listed in ``mirrored`` as one half; ``figure``
    is the figure the page draws, those traces completed by their image
    y -> -y (:func:`~goursat_sym.app.view.mirror.mirror_figure`, built on
    first use), so ``figure.show()`` shows the whole shell.  It is
    path-like (``open(sv)``, ``Path(sv)``, ``str(sv)`` give the file) and
    displays itself in Jupyter: ``_repr_html_`` embeds the file in an iframe
    (``srcdoc``, so the notebook needs no server route and no network).
    ``seconds`` is the time it took to build and write the file.
    """

    path: Path
    page: Any = field(repr=False)
    mirrored: tuple[int, ...] = ()
    seconds: float = 0.0

    @cached_property
    def figure(self) -> Any:
        """The plotly Figure as the page draws it (the mirror image included)."""
        return mirror_figure(self.page, self.mirrored) if self.mirrored else self.page

    def __fspath__(self) -> str:
        return os.fspath(self.path)

    def __str__(self) -> str:
        return str(self.path)

    @property
    def size(self) -> int:
        """Size of the file in bytes."""
        return self.path.stat().st_size

    def _repr_html_(self) -> str:
        try:
            doc = self.path.read_text(encoding="utf-8")
        except OSError:
            doc = page_html(self.page, self.mirrored)
        return (
            f'<iframe srcdoc="{html.escape(doc, quote=True)}" style="width: 100%; height: 700px; border: 0;" '
            'sandbox="allow-scripts"></iframe>'
        )


def _plotly() -> Any:
    try:
        import plotly
        import plotly.graph_objects as go
    except ImportError as exc:
        raise ExtraNotInstalledError(
            f"view: expected plotly (the optional extra 'view'), got ImportError: {exc}. "
            "Install it with pip install 'goursat_sym[view]' (or pip install plotly)."
        ) from exc
    major = int(str(plotly.__version__).split(".")[0])
    if major < 6:
        raise ExtraNotInstalledError(
            f"view: expected plotly >= 6 (it writes float arrays as base64, which keeps the file small), got "
            f"plotly {plotly.__version__}. Upgrade with pip install -U 'goursat_sym[view]'."
        )
    return go


def check_hs(h: Any, h_max: float) -> np.ndarray:
    """The frames' h values: None gives :data:`DEFAULT_FRAMES` values in [0, 0.99 h_max]; else each in [0, h_max]."""
    if h is None:
        if not math.isfinite(h_max):
            raise ViewError(
                f"h: expected explicit h values for a surface with h_max = {h_max!r} (the default "
                "frames span [0, 0.99 h_max]), got h=None. Pass e.g. h=[0, 0.5, 1]."
            )
        return np.linspace(0.0, 0.99 * h_max, DEFAULT_FRAMES)
    try:
        hs = np.atleast_1d(np.asarray(h, dtype=np.float64))
    except (TypeError, ValueError):
        raise DeformationError(
            f"h: expected a number or a sequence of numbers, got {h!r}. Pass e.g. "
            "h=[0, 0.1, 0.2], or h=None for the default frames."
        ) from None
    if hs.ndim != 1 or hs.size == 0:
        raise ViewError(
            f"h: expected a non-empty 1-D sequence of h values, got shape {hs.shape}. "
            "Pass e.g. h=[0, 0.1, 0.2], or h=None for the default frames."
        )
    bad = ~np.isfinite(hs) | (hs < 0) | (hs > h_max)
    if bad.any():
        k = int(np.argmax(bad))
        raise DeformationError(
            f"h: expected every h in [0, h_max] = [0, {h_max!r}], got {float(hs[k])!r} "
            f"(index {k} of {hs.size}). Pass h values in that range, or leave h out (h=None, no --h) for "
            f"{DEFAULT_FRAMES} values in [0, 0.99 h_max]."
        )
    return hs


def _title(family: Family, obj: Any, s: GoursatSurface, field_name: str, n_u: int, n_v: int, mirror: bool) -> str:
    what = family.describe(obj)
    what = what if len(what) <= _TITLE_CHARS else what[: _TITLE_CHARS - 3] + "..."
    folds = ", ".join(f"{f:.6g}" for f in s.folds) or "none"
    return (
        f"{what}<br>h_max = {s.h_max:.6g} · folds at u = {folds} · colour: {field_name} · grid {n_u} x {n_v}"
        f"{' + mirror' if mirror else ''}"
    )


def view(
    surface: Any,
    h: Any = None,
    field: str = "H",
    out: str | os.PathLike[str] = "shell.html",
    n_u: int = 64,
    n_v: int = 64,
    mirror: bool | None = None,
    nu: float = POISSON,
    energy: bool = True,
) -> ShellView:
    """Write an interactive 3-D view of the shell (one self-contained HTML file); returns a :class:`ShellView`.

    Parameters
    ----------
    surface : GoursatSurface, or a member of a family (an object whose ``.surface`` is one)
    h : float, sequence of float, or None
        One frame per value, each in [0, h_max]; None: 24 values evenly spaced in [0, 0.99 h_max].
    field : {"K", "H", "k1", "k2", "bending_density"}
        The colour (one scale for all frames, from their finite values; +-inf at h = h_max is clipped).
    out : path
        The HTML file, written atomically.
    n_u, n_v : int
        Grid points along u and v (:func:`goursat_sym.app.meshing.mesh_arrays`).
    mirror : bool or None
        Draw the mirror image y -> -y too (the page computes it: the file holds one half); None: when the
        member's family says it closes the shell (:meth:`~goursat_sym.model.families.Family.closed_by_mirror`),
        else not.
    nu : float
        Poisson's ratio (bending density and bending energy).
    energy : bool
        Draw the E(h) panel (bending, fold and total energy at rtol 1e-6); False skips the energies.

    Returns
    -------
    ShellView
        ``.path`` the file, ``.figure`` the plotly Figure as drawn (``.page`` as stored: one half of a mirrored
        shell); path-like, and shown inline by Jupyter.

    Raises
    ------
    ViewError
        Unknown field, neither a surface nor a member, nu out of range, or more than :data:`MAX_VERTEX_FRAMES`
        vertex-frames.
    MemoryBudgetError
        The frames would exceed the memory budget (:func:`~goursat_sym.app.view.frames.view_bytes`).
    DeformationError
        An h outside [0, h_max].
    OutputError
        ``out`` cannot be written (nothing is left behind).
    ExtraNotInstalledError
        plotly (>= 6) is not installed.

    Examples
    --------
    >>> import goursat_sym as gs
    >>> s = gs.GoursatSurface(U1="2 + a*cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)",
    ...                       u_range=(0, 2), v_range=(-1, 1), folds=(1.0,), params={"a": 1.0})
    >>> gs.view(s, out="shell.html").path  # doctest: +SKIP
    PosixPath('shell.html')
    >>> gs.view(s, [0.0, 0.2], field="K", out="k.html", n_u=32, n_v=32, mirror=True)  # doctest: +SKIP
    """
    t0 = time.perf_counter()
    if field not in FIELD_NAMES:
        raise ViewError(f"field: expected one of {', '.join(FIELD_NAMES)}, got {field!r}. Pick one of those.")
    try:
        s = as_surface(surface)
        p = check_poisson_ratio(nu)
    except MeshExportError as exc:
        raise ViewError(f"view {exc}") from None
    check_grid(n_u, n_v)
    family = member_family(surface)
    if mirror is None:
        mirror = family.closed_by_mirror(surface)
    hs = check_hs(h, s.h_max)
    drawn = n_u * n_v * (2 if mirror else 1)
    if drawn * hs.size > MAX_VERTEX_FRAMES:
        raise ViewError(
            f"grid: expected at most {MAX_VERTEX_FRAMES:,} vertex-frames (vertices drawn x frames) for a browser, "
            f"got {n_u} x {n_v}{' x 2 (mirror)' if mirror else ''} x {hs.size} frames = {drawn * hs.size:,}. "
            "Use fewer frames or a coarser grid (e.g. n_u=n_v=64, 24 frames)."
        )
    check(
        "view",
        view_bytes(n_u * n_v, hs.size, bool(mirror)),
        f"{n_u} x {n_v}{' x 2 (mirror)' * bool(mirror)} vertices x {hs.size} frames",
        "Use fewer frames or a coarser grid",
    )
    go = _plotly()
    frames: ViewFrames = compute_frames(s, hs, field, n_u, n_v, bool(mirror), p, bool(energy))
    page = build_figure(go, frames, FIELDS[field], _title(family, surface, s, field, n_u, n_v, bool(mirror)))
    halves = mirrored_traces(frames)
    path = write_atomic(Path(out), page_html(page, halves))
    return ShellView(path=path, page=page, mirrored=halves, seconds=time.perf_counter() - t0)
