"""Initial quadrature panels of the energies: breakpoints and grading in u and v.

u panels are broken at junctions, folds and zeros of w and graded geometrically
toward each zero of w down to its layer width (~ sqrt(h)), and, when rtol or
the node spacing asks for it, further down to the width of its sub-layer (~ h,
see :func:`u_breaks`), at a ratio set by rtol (:func:`grading_ratio`); v panels
are graded toward an end where V2'^2 - h V1'^2 is small (h near h_max).
"""

from __future__ import annotations

import math

import numpy as np

from .compiled import CompiledSurface
from .quadrature import graded_breaks, graded_points

__all__ = ["u_breaks", "v_breaks", "refine", "grading_ratio", "SUBLAYER_WIDTH", "MIN_RATIO"]

#: Innermost u panel at a zero of w, in units of h, when its sub-layer is graded (see :func:`u_breaks`).
SUBLAYER_WIDTH = 3.0
#: Gauss-Kronrod nodes come within this fraction of a panel's width of its ends ((1 - x_max) / 2).
_NEAREST_NODE = 0.5 * (1.0 - 0.991455371120812639)

_PROBES = "panels.tangency_probes"
#: Coarsest grading ratio (rtol >= 2e-4): coarser panels next to a conical kink at an umbilic let the Kronrod-Gauss
#: estimate fall below the error.
MIN_RATIO = 0.25


def grading_ratio(rtol: float | None) -> float:
    """Width ratio of consecutive graded panels for ``rtol`` (0.3 without one).

    A panel [r D, D] of a grading toward a singularity at 0 has its end
    x = 2 r / (1 - r) half-widths from it; with rho = x + sqrt(x^2 + 1) (the
    Bernstein ellipse through a point x half-widths off the panel's centre, a
    conservative stand-in for the layer's branch points near the real axis),
    the Gauss-7 error, which the Kronrod-Gauss estimate measures, is ~ rho^-14
    relative.  r is chosen so that rho^-14 = rtol: graded panels then need no
    splitting to meet rtol (0.46 at rtol 1e-8, 0.64 at 1e-12), and at least
    ``MIN_RATIO`` (rtol >= 2e-4).
    """
    if rtol is None:
        return 0.3
    rho = rtol ** (-1.0 / 14.0)
    x = 0.5 * (rho - 1.0 / rho)
    return max(x / (2.0 + x), MIN_RATIO)


def _profile(cs: CompiledSurface, x: np.ndarray) -> np.ndarray:
    return cs.kernels("profile", cs.param_values, x, pid=cs.piece_index(x))


def _tangency_probes(cs: CompiledSurface) -> tuple[tuple[float, float, tuple[tuple[np.ndarray, np.ndarray], ...]], ...]:
    """Per zero z of w: z, |U'|^2 at z, and per side the distances L 2^-k (k = 1 ... 54) inside u_range with |w| there.

    h-independent, so computed once per surface (``s.memo``) with one profile call.
    """
    got = cs.memo.get(_PROBES)
    if got is not None:
        return got
    L = cs.u_range[1] - cs.u_range[0]
    ks = L * 2.0 ** -np.arange(1, 55)
    zs = np.asarray(cs.structure.tangency, dtype=float)
    x = (zs[:, None, None] + np.array([1.0, -1.0])[None, :, None] * ks).reshape(-1)
    inside = (x > cs.u_range[0]) & (x < cs.u_range[1])
    pts = np.concatenate([zs, x[inside]])
    vals = _profile(cs, pts) if pts.size else np.zeros((0, 7))
    w = np.zeros(x.size)
    w[inside] = np.abs(vals[len(zs) :, 4])
    w, inside = w.reshape(len(zs), 2, ks.size), inside.reshape(len(zs), 2, ks.size)
    got = tuple(
        (float(z), float(vals[i, 6]), tuple((ks[inside[i, j]], w[i, j][inside[i, j]]) for j in range(2)))
        for i, z in enumerate(zs)
    )
    cs.memo[_PROBES] = got
    return got


def _sublayer_target(h: float, rtol: float | None, width: float) -> float | None:
    """Innermost panel width for the sub-layer at a zero of w, or None (not graded)."""
    target = SUBLAYER_WIDTH * h
    if rtol is None or target >= width:
        return None
    visible = _NEAREST_NODE * width <= h  # the nodes of the sqrt(h)-layer panel resolve the sub-layer
    return target if rtol < h or (not visible and rtol < 1e4 * h) else None


def u_breaks(cs: CompiledSurface, h: float, rtol: float | None = None) -> np.ndarray:
    """u panels: breakpoints, then grading toward each zero of w down to its layer width.

    The density has a second, narrower layer there: the kink of its u
    derivative at the zero of w is smoothed over a width ~h, with a relative
    weight ~h in the energy.  With ``rtol < h`` the grading continues down to
    ``SUBLAYER_WIDTH * h``, and with ``rtol < 1e4 h`` when no node of the layer
    panel comes within h of the zero of w (h < ~1e-5), where the error estimate
    cannot see the sub-layer.  The grading ratio is :func:`grading_ratio` (rtol).
    Why graded a priori: ``docs/design-notes.md``.
    """
    br = cs.structure.breaks
    L = cs.u_range[1] - cs.u_range[0]
    widths: dict[float, tuple[float, float | None]] = {}
    if h > 0:
        for z, c2, sides in _tangency_probes(cs):
            thr = math.sqrt(h * c2)
            best = math.inf
            for d, w in sides:
                if d.size:
                    small = np.nonzero(w < thr)[0]
                    best = min(best, float(d[small[0]] if small.size else d[0]))
            width = 0.5 * (best if math.isfinite(best) else L)
            widths[z] = (width, _sublayer_target(h, rtol, width))
    pts: list[float] = []
    ratio = grading_ratio(rtol)
    for a, b in zip(br[:-1].tolist(), br[1:].tolist()):
        ta, tb = widths.get(a, (None, None)), widths.get(b, (None, None))
        pts += graded_points(a, b, ta[0], tb[0], ratio=ratio, finer=(ta[1], tb[1]))
    return np.unique(np.array(pts))


def v_breaks(cs: CompiledSurface, h: float) -> np.ndarray:
    """v panels: graded toward an end where V2'^2 - h V1'^2 is small (h near h_max)."""
    a, b = cs.v_range
    L = b - a
    d = 1e-3 * L
    x = np.array([a, a + d, b - d, b])
    m = cs.kernels("meridian", cs.param_values, x, np.zeros(4))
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
