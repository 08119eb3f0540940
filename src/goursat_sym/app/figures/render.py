"""Render the paper's Figures 1-4 into one folder: PNGs, one CSV per plotted curve, ``summary.json``.

Every file is written atomically (a temporary file in the destination folder, then
``os.replace``).  ``summary.json`` holds the key numbers of the figures rendered,
``quick`` and the wall time of each.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from ...errors import PlotError
from . import fig1, fig2, fig3, fig4
from .common import Output, progress_bar

__all__ = ["FIGURES", "render_figures", "describe"]

#: Figure name -> (progress steps, renderer(out, quick, bar) -> summary dict), in the order they are rendered.
FIGURES: dict[str, tuple[int, Callable[[Output, bool, Any], dict[str, Any]]]] = {
    "fig1": (fig1.STEPS, fig1.render),
    "fig2": (fig2.STEPS, fig2.render),
    "fig3": (fig3.STEPS, fig3.render),
    "fig4": (fig4.STEPS, fig4.render),
}


def _names(names: Iterable[str] | str | None) -> list[str]:
    if names is None:
        return list(FIGURES)
    if isinstance(names, str):
        names = names.split(",")
    chosen = {n.strip() for n in names if n.strip()}
    unknown = sorted(chosen - set(FIGURES))
    if unknown:
        raise PlotError(
            f"figures: expected names among {', '.join(FIGURES)}, got {', '.join(map(repr, unknown))}. "
            "Write e.g. names=('fig1', 'fig3') (command line: --only fig1,fig3)."
        )
    return [n for n in FIGURES if n in chosen]


def render_figures(
    names: Iterable[str] | str | None = ("fig1", "fig2", "fig3", "fig4"),
    out_dir: str | os.PathLike[str] = "docs/figures",
    quick: bool = False,
    quiet: bool = False,
) -> dict[str, list[Path]]:
    """Render the named paper figures into ``out_dir`` and write ``summary.json`` beside them.

    Parameters
    ----------
    names : iterable of str, str or None
        Figures among ``fig1`` ... ``fig4`` (rendered in that order whatever the order
        given); a string is a comma-separated list; None means all four.
    out_dir : path
        Output folder, created if needed; relative to the current directory.
    quick : bool
        Coarse grids (for tests); the numbers in ``summary.json`` then differ.
    quiet : bool
        No progress bars (they are shown only on a terminal anyway).

    Returns
    -------
    dict
        Figure name -> the files written for it, its PNG first (``out_dir/<name>.png``),
        then its CSVs; and ``"summary"`` -> ``[out_dir/summary.json]``.

    Raises
    ------
    PlotError
        An unknown figure name (before anything is computed).
    OutputError
        ``out_dir`` cannot be created or written.
    """
    chosen = _names(names)
    show = not quiet and sys.stderr.isatty()
    out = Output(out_dir)
    summary: dict[str, Any] = {"quick": quick}
    timings: dict[str, float] = {}
    written: dict[str, list[Path]] = {}
    t0 = time.perf_counter()
    for name in chosen:
        steps, fn = FIGURES[name]
        start, t = len(out.files), time.perf_counter()
        with progress_bar(steps, name, show) as bar:
            summary[name] = fn(out, quick, bar)
        timings[name] = round(time.perf_counter() - t, 2)
        files = out.files[start:]
        png = out.dir / f"{name}.png"
        written[name] = [png] + [p for p in files if p != png]
    summary["wall_time_s"] = {**timings, "total": round(time.perf_counter() - t0, 2)}
    out.json("summary.json", summary)
    written["summary"] = [out.files[-1]]
    return written


def describe(written: dict[str, list[Path]], out_dir: str | os.PathLike[str], seconds: float) -> str:
    """The two lines the command line prints after :func:`render_figures`: files written, wall time."""
    return f"wrote {sum(map(len, written.values()))} files to {out_dir}\nwall time: {seconds:.1f} s"
