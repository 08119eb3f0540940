"""The view's mirror rule in Python: the figure its page draws from the stored half.

The page (:mod:`goursat_sym.app.view.page`) stores each mirrored trace once;
its script ``js/mirror.js`` appends the image y -> -y in the browser, in the
base figure and in every frame.  :func:`mirror_figure` applies the same rule to
the page's figure and gives the figure as drawn (``ShellView.figure``):

* mesh3d: x, z and intensity repeated, y -> [y, -y]; each triangle (i, j, k)
  gains (k + n, j + n, i + n), n the vertices of the half (a reflection flips
  the orientation); the image is not welded at the seams;
* scatter3d: the polyline, a gap (a NaN row), then its image.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ...errors import ViewError
from .figure import triangle_dtype

__all__ = ["MIRRORED_KINDS", "mirror_arrays", "mirror_figure"]

#: The trace types the rule knows.
MIRRORED_KINDS = ("mesh3d", "scatter3d")
_COORDS = ("x", "y", "z", "intensity")


def mirror_arrays(kind: str, arrays: Mapping[str, Any]) -> dict[str, np.ndarray]:
    """A trace's arrays with the image y -> -y appended (keys present among x, y, z, intensity, i, j, k).

    ``i``, ``j``, ``k`` need ``x`` (their offset is the half's vertex count).

    Examples
    --------
    >>> out = mirror_arrays("mesh3d", {"x": [0.0, 1, 1], "y": [0.0, 0, 1], "i": [0], "j": [1], "k": [2]})
    >>> out["y"].tolist(), out["i"].tolist(), out["j"].tolist(), out["k"].tolist()
    ([0.0, 0.0, 1.0, -0.0, -0.0, -1.0], [0, 5], [1, 4], [2, 3])
    """
    if kind not in MIRRORED_KINDS:
        raise ViewError(f"mirror: expected a trace of type {' or '.join(MIRRORED_KINDS)}, got {kind!r}. Mirror those.")
    gap = kind == "scatter3d"
    out: dict[str, np.ndarray] = {}
    for key in _COORDS[:3] if gap else _COORDS:
        if arrays.get(key) is None:
            continue
        a = np.asarray(arrays[key])
        image = -a if key == "y" else a
        parts = [a, np.full(1, np.nan, dtype=a.dtype), image] if gap else [a, image]
        out[key] = np.concatenate(parts)
    if not gap and arrays.get("i") is not None:
        n = len(arrays["x"])
        i, j, k = (np.asarray(arrays[c], dtype=np.int64) for c in "ijk")
        dtype = triangle_dtype(2 * n)
        out["i"], out["j"], out["k"] = (np.concatenate([a, b + n]).astype(dtype) for a, b in ((i, k), (j, j), (k, i)))
    return out


def _trace_arrays(trace: Any) -> dict[str, Any]:
    return {key: trace[key] for key in (*_COORDS, "i", "j", "k") if key in trace and trace[key] is not None}


def mirror_figure(page: Any, traces: Sequence[int]) -> Any:
    """A copy of the page's plotly Figure with the base traces ``traces`` (and their frames' data) mirrored."""
    fig = type(page)(page)
    kinds = {t: fig.data[t].type for t in traces}
    for t, kind in kinds.items():
        fig.data[t].update(mirror_arrays(kind, _trace_arrays(fig.data[t])))
    for frame in fig.frames:
        for q, t in enumerate(frame.traces or ()):
            if t in kinds:
                frame.data[q].update(mirror_arrays(kinds[t], _trace_arrays(frame.data[q])))
    return fig
