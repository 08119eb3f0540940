"""What every figure shares: atomic CSV/PNG/JSON writers for one folder, the Agg figure, styles, progress.

Matplotlib is imported inside :func:`new_figure` and :meth:`Output.png` only; the
figures are built on the Agg canvas (``matplotlib.figure.Figure``, no pyplot
state), so rendering changes no backend of the calling process and needs no display.

>>> out = Output(__import__("tempfile").mkdtemp())
>>> out.csv("x.csv", {"a": [1.0, 2.0], "b": [3.0, 4.5]})
>>> (out.dir / "x.csv").read_text().splitlines()
['a,b', '1,3', '2,4.5']
>>> grays([3.0, 1.0, 2.0])
['0.0', '0.75', '0.375']
"""

from __future__ import annotations

import io
import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from ...atomic import ensure_dir, write_atomic

__all__ = ["Output", "jsonable", "new_figure", "grays", "SECTION_COLOURS", "NullBar", "progress_bar"]

#: Colours of the three horizontal sections of Fig. 3 (rest, h = 0.26, 0.999 h_max).
SECTION_COLOURS = ("tab:red", "tab:green", "gold")
#: Resolution of every PNG.
PNG_DPI = 130


class Output:
    """Atomic writers for CSV, PNG and JSON files in one folder; ``files`` lists the paths written, in order."""

    def __init__(self, directory: str | os.PathLike[str]) -> None:
        self.dir = ensure_dir(directory)
        self.files: list[Path] = []

    def csv(self, name: str, columns: dict[str, Any]) -> None:
        """One column per entry (``numpy.savetxt``, full precision), the header line naming the columns."""
        data = np.column_stack([np.asarray(c, dtype=float).ravel() for c in columns.values()])
        buf = io.StringIO()
        np.savetxt(buf, data, delimiter=",", header=",".join(columns), comments="", fmt="%.17g")
        self.files.append(write_atomic(self.dir / name, buf.getvalue()))

    def png(self, fig: Any, name: str, dpi: int = PNG_DPI) -> None:
        """Render ``fig`` (a Matplotlib Figure) to PNG in memory and write it.

        ``bbox_inches="tight"``: the page grows to hold every label (``tight_layout`` does not see the
        tick labels of 3-D axes, which were clipped at the bottom of Fig. 1).
        """
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight", pad_inches=0.15)
        self.files.append(write_atomic(self.dir / name, buf.getvalue()))

    def json(self, name: str, obj: dict[str, Any]) -> None:
        """``obj`` as indented JSON (NumPy types made plain, NaN and inf written as null)."""
        self.files.append(write_atomic(self.dir / name, json.dumps(jsonable(obj), indent=2, allow_nan=False) + "\n"))


def jsonable(x: Any) -> Any:
    """Plain Python types for :mod:`json`; NaN and inf become None.

    >>> jsonable({"a": np.array([1.0, np.nan]), 2: (np.int64(3), float("inf"))})
    {'a': [1.0, None], '2': [3, None]}
    """
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, (float, np.floating)):
        x = float(x)
        return x if math.isfinite(x) else None
    return x


def new_figure(figsize: tuple[float, float]) -> Any:
    """A Matplotlib Figure on the Agg canvas (not registered with pyplot)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig


def grays(values: Any) -> list[str]:
    """Gray levels, darker for larger values (0.75 = light gray ... 0 = black)."""
    v = np.asarray(values, dtype=float)
    order = np.argsort(np.argsort(v))
    n = max(len(v) - 1, 1)
    return [str(0.75 * (1.0 - k / n)) for k in order]


class NullBar:
    """The part of ``tqdm``'s interface the figures use, doing nothing (quiet runs, no terminal)."""

    def update(self, n: int = 1) -> None:
        """Advance by ``n`` steps (ignored)."""

    def set_postfix_str(self, s: str) -> None:
        """Show ``s`` after the bar (ignored)."""

    def __enter__(self) -> NullBar:
        return self

    def __exit__(self, *exc: object) -> None:
        return None


def progress_bar(total: int, desc: str, show: bool) -> Any:
    """A ``tqdm`` bar of ``total`` steps if ``show`` (tqdm imported only then), else a :class:`NullBar`."""
    if not show:
        return NullBar()
    from tqdm import tqdm

    return tqdm(total=total, desc=desc)
