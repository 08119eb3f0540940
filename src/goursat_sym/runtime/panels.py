"""Initial quadrature panels of the energies: breakpoints and grading in u and v.

u panels are broken at junctions, folds and zeros of w and graded geometrically
toward each zero of w down to its layer width (~ sqrt(h)); v panels are graded
toward an end where V2'^2 - h V1'^2 is small (h near h_max).
"""

from __future__ import annotations

import math

import numpy as np

from .compiled import CompiledSurface
from .quadrature import graded_breaks

__all__ = ["u_breaks", "v_breaks", "refine", "panel_list"]


def _profile(s: CompiledSurface, x: np.ndarray) -> np.ndarray:
    return s.kernels("profile", s.param_values, x, pid=s.piece_index(x))


def u_breaks(s: CompiledSurface, h: float) -> np.ndarray:
    """u panels: breakpoints, then grading toward each zero of w down to its layer width."""
    st = s.structure
    br = st.breaks
    L = s.u_range[1] - s.u_range[0]
    widths: dict[float, float] = {}
    ks = L * 2.0 ** -np.arange(1, 55)
    for z in st.tangency:
        pr = _profile(s, np.array([z]))
        thr = math.sqrt(h * pr[0, 6])
        best = None
        for sign in (1.0, -1.0):
            x = z + sign * ks
            inside = (x > s.u_range[0]) & (x < s.u_range[1])
            if not inside.any():
                continue
            w = np.abs(_profile(s, x[inside])[:, 4])
            small = np.nonzero(w < thr)[0]
            d = ks[inside][small[0]] if small.size else ks[inside][0]
            best = d if best is None else min(best, d)
        widths[float(z)] = 0.5 * (best if best is not None else L)
    out = []
    for a, b in zip(br[:-1], br[1:]):
        ta = widths.get(float(a)) if h > 0 else None
        tb = widths.get(float(b)) if h > 0 else None
        out.append(graded_breaks(a, b, ta, tb))
    return np.unique(np.concatenate(out))


def v_breaks(s: CompiledSurface, h: float) -> np.ndarray:
    """v panels: graded toward an end where V2'^2 - h V1'^2 is small (h near h_max)."""
    a, b = s.v_range
    L = b - a
    d = 1e-3 * L
    x = np.array([a, a + d, b - d, b])
    m = s.kernels("meridian", s.param_values, x, np.zeros(4))
    z2 = m[:, 3] ** 2 - h * m[:, 2] ** 2
    targets = []
    for e, i in ((0, 1), (3, 2)):
        slope = abs(z2[i] - z2[e]) / d
        width = z2[e] / slope if slope > 0 else math.inf
        targets.append(0.5 * width if width < L / 4 else None)
    return graded_breaks(a, b, targets[0], targets[1], n_base=2)


def refine(breaks: np.ndarray, split: np.ndarray) -> np.ndarray:
    """``breaks`` with the panels where ``split`` is True halved."""
    return np.unique(np.concatenate([breaks, 0.5 * (breaks[:-1] + breaks[1:])[split]]))


def panel_list(breaks: np.ndarray) -> list[tuple[float, float]]:
    """Consecutive breakpoints as (a, b) pairs."""
    return list(zip(breaks[:-1].tolist(), breaks[1:].tolist()))
