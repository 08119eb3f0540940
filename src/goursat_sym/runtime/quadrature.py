"""Adaptive piecewise-Chebyshev cumulative integration.

``cumulative(func, segments)`` returns F(x) = int_{x0}^{x} func, for a
vector-valued ``func``, as a piecewise Chebyshev expansion: on each panel
the integrand is sampled at the n Chebyshev points of the first kind (so
never at a panel end: breakpoints where the integrand has a kink or a jump
are never evaluated), its coefficients come from ``scipy.fft.dct``, the
antiderivative from ``numpy.polynomial.chebyshev.chebint``, and evaluation
anywhere from ``chebvander``.  A panel is split in two until its last two
coefficients fall below ``rtol`` times the largest integrand value seen
(Chebyshev tail criterion, as in Chebfun).  Splitting in halves refines
geometrically toward layers, such as the sqrt(h)-wide layer of theta_u
around a zero of w, or the square-root end behaviour of z' near h_max.

scipy.integrate has no cumulative integrator that is both adaptive and
evaluable at arbitrary points (``cumulative_trapezoid``/``cumulative_simpson``
work on fixed samples), which is why this small routine exists.

The energies' Gauss-Kronrod (7, 15) rule is QUADPACK's table, kept as module
constants: importing this module imports NumPy only (``scipy.fft`` is imported
by the first cumulative integral).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import chebyshev as C

from ..errors import NonFiniteError

__all__ = [
    "PiecewiseChebyshev",
    "cumulative",
    "chebyshev_nodes",
    "graded_breaks",
    "graded_points",
    "gauss_kronrod",
    "kronrod_panels",
]

N_NODES = 16
MAX_PANELS = 200_000


def chebyshev_nodes(n: int = N_NODES) -> np.ndarray:
    """Chebyshev points of the first kind on [-1, 1], in DCT-II order (descending)."""
    return np.cos(np.pi * (np.arange(n) + 0.5) / n)


@dataclass(frozen=True)
class PiecewiseChebyshev:
    """F(x) = offset[p] + half_width[p] * sum_j coef[p, j] T_j(t), t local in [-1, 1].

    Attributes
    ----------
    breaks : ndarray, shape (P + 1,)
    coef : ndarray, shape (P, n + 1, k)
    offset : ndarray, shape (P, k)
    """

    breaks: np.ndarray
    coef: np.ndarray
    offset: np.ndarray

    @property
    def n_panels(self) -> int:
        return len(self.breaks) - 1

    @property
    def total(self) -> np.ndarray:
        """F at the right end, shape (k,)."""
        hw = 0.5 * (self.breaks[-1] - self.breaks[-2])
        return self.offset[-1] + hw * self.coef[-1].sum(axis=0)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """F at the points x (1-D), shape (len(x), k)."""
        x = np.asarray(x, dtype=float)
        p = np.clip(np.searchsorted(self.breaks, x, side="right") - 1, 0, self.n_panels - 1)
        a, b = self.breaks[p], self.breaks[p + 1]
        hw = 0.5 * (b - a)
        t = np.clip((x - 0.5 * (a + b)) / hw, -1.0, 1.0)
        T = C.chebvander(t, self.coef.shape[1] - 1)
        return self.offset[p] + hw[:, None] * np.einsum("mj,mjk->mk", T, self.coef[p])


def _dct2(vals: np.ndarray) -> np.ndarray:
    """``scipy.fft.dct(vals, type=2, axis=1)``, imported on the first integral (not for energies)."""
    from scipy.fft import dct

    return dct(vals, type=2, axis=1)


def cumulative(
    func: Callable[[np.ndarray], np.ndarray],
    segments: Sequence[float] | np.ndarray,
    rtol: float = 1e-14,
    n: int = N_NODES,
    what: str = "integrand",
    scale_floor: float = 0.0,
) -> PiecewiseChebyshev:
    """Adaptive cumulative integral of ``func`` over the sorted ``segments`` breakpoints.

    Parameters
    ----------
    func : callable
        ``func(x)`` for x of shape (m,) returns shape (m, k) (or (m,)).
        It is only evaluated strictly inside the segments.
    segments : sequence of float, length >= 2
        Breakpoints; panels never straddle one.
    rtol : float
        Tail tolerance relative to max |func|.  A panel whose tail exceeds it
        is still accepted when tail x width <= rtol x max |func| x length /
        MAX_PANELS, so the integral's error stays below rtol x max |func| x
        length where rounding floors the tail (square-root end points).
    n : int
        Chebyshev points per panel.
    scale_floor : float
        Lower bound of the magnitude ``rtol`` refers to (default 0: max |func|
        seen).  Give it when ``func`` is a small correction whose rounding
        floor does not shrink with it (theta's D at small h near a zero of w).

    Returns
    -------
    PiecewiseChebyshev
        F(x) = int_{segments[0]}^{x} func.

    Examples
    --------
    >>> F = cumulative(lambda x: np.cos(x), [0.0, 1.0, 3.0])
    >>> bool(abs(F(np.array([2.0]))[0, 0] - np.sin(2.0)) < 1e-14)
    True
    """
    br = np.asarray(segments, dtype=float)
    nodes = chebyshev_nodes(n)
    active = np.stack([br[:-1], br[1:]], axis=1)
    done_ab: list[np.ndarray] = []
    done_c: list[np.ndarray] = []
    scale = float(scale_floor)
    length = float(br[-1] - br[0])
    min_width = 1e-15 * max(length, np.max(np.abs(br)))
    total = 0
    while len(active):
        mid = 0.5 * (active[:, 0] + active[:, 1])
        hw = 0.5 * (active[:, 1] - active[:, 0])
        x = mid[:, None] + hw[:, None] * nodes[None, :]
        vals = np.asarray(func(x.reshape(-1)), dtype=float)
        vals = vals.reshape(len(active), n, -1)
        bad = ~np.isfinite(vals)
        if bad.any():
            i, j, _ = np.argwhere(bad)[0]
            raise NonFiniteError(
                f"{what}: expected finite values, got {vals[i, j].tolist()} at x={x[i, j]!r}. "
                "The integrand is singular there; check the domain (h <= h_max, U1^2+U2^2 > 0)."
            )
        scale = max(scale, float(np.max(np.abs(vals))))
        c = _dct2(vals) / n
        c[:, 0] *= 0.5
        tail = np.max(np.abs(c[:, -2:, :]), axis=(1, 2))
        # Accept a panel whose tail meets rtol, or whose integrated tail (<= tail * width) fits the
        # per-panel share of the total error budget rtol * scale * length: near a square-root end
        # point (z' at h = h_max) rounding puts a floor under the tail that bisection cannot lower.
        ok = (tail <= rtol * scale) | (tail * 2 * hw <= rtol * scale * length / MAX_PANELS) | (hw <= min_width)
        if ok.any():
            done_ab.append(active[ok])
            done_c.append(c[ok])
        rest = active[~ok]
        mids = 0.5 * (rest[:, 0] + rest[:, 1])
        active = np.concatenate([np.stack([rest[:, 0], mids], 1), np.stack([mids, rest[:, 1]], 1)])
        total += int(ok.sum())
        if total + len(active) > MAX_PANELS:
            raise NonFiniteError(
                f"{what}: expected convergence within {MAX_PANELS} panels, got more, unresolved in "
                f"[{float(active[:, 0].min())!r}, {float(active[:, 1].max())!r}]. The integrand is not resolvable "
                "there (singular?); check the inputs."
            )
    ab = np.concatenate(done_ab)
    cc = np.concatenate(done_c)
    order = np.argsort(ab[:, 0])
    ab, cc = ab[order], cc[order]
    ci = C.chebint(cc, m=1, lbnd=-1, axis=1)
    hw = 0.5 * (ab[:, 1] - ab[:, 0])
    panel_tot = hw[:, None] * ci.sum(axis=1)
    offset = np.zeros_like(panel_tot)
    offset[1:] = np.cumsum(panel_tot[:-1], axis=0)
    breaks = np.append(ab[:, 0], ab[-1, 1])
    return PiecewiseChebyshev(breaks=breaks, coef=ci, offset=offset)


# --------------------------------------------------------------------------
# Panels for the energies: grading and Gauss-Kronrod rules
# --------------------------------------------------------------------------


def graded_points(
    a: float,
    b: float,
    toward_a: float | None,
    toward_b: float | None,
    ratio: float = 0.3,
    n_base: int = 2,
    finer: tuple[float | None, float | None] = (None, None),
) -> list[float]:
    """The points of :func:`graded_breaks` as an unsorted list (with repeats), for callers that join several."""
    L = b - a
    pts = [a + k * L / n_base for k in range(n_base)] + [b]
    for end, target, fine, sign in ((a, toward_a, finer[0], 1.0), (b, toward_b, finer[1], -1.0)):
        if target is None or target >= L / n_base:
            continue
        # Floor: target <= 0 (rounding at h = h_max) looped forever, and below ~1e-12 |end| the Gauss-Kronrod
        # nodes of the last panel round onto the end itself (a zero of w, where densities are 0/0, at h ~ 1e-300).
        floor = 1e-12 * max(1.0, abs(end))
        d = L / n_base * ratio
        for stop in (max(target, floor), None if fine is None or fine >= target else max(fine, floor)):
            if stop is None:
                break
            while d > stop / math.sqrt(ratio):
                pts.append(end + sign * d)
                d *= ratio
            pts.append(end + sign * stop)
            d = stop * ratio
    return [min(max(x, a), b) for x in pts]


def graded_breaks(
    a: float,
    b: float,
    toward_a: float | None,
    toward_b: float | None,
    ratio: float = 0.3,
    n_base: int = 2,
    finer: tuple[float | None, float | None] = (None, None),
) -> np.ndarray:
    """Breakpoints of [a, b]: ``n_base`` equal panels, then geometric grading toward an end.

    ``toward_a`` (``toward_b``) is the smallest panel width wanted at that end
    (None: no grading); the panels shrink by ``ratio`` from the base width, and
    the last geometric point is kept at least ``1/sqrt(ratio)`` times the target
    from the end (no sliver panel next to the target one).  ``finer`` continues
    the grading at that end from the target down to a second, smaller width.
    """
    return np.unique(np.array(graded_points(a, b, toward_a, toward_b, ratio, n_base, finer)))


#: QUADPACK's 15-point Kronrod rule (``dqk15``: Piessens et al. 1983): the nodes x_k >= 0, descending, their
#: Kronrod weights, and the weights of the embedded 7-point Gauss rule on xgk[1], xgk[3], xgk[5], xgk[7].
#: The same rule as SciPy's ``GaussKronrodQuadrature(15)`` (checked to 1e-15 in tests/test_quadrature_rules.py).
XGK15 = (
    0.991455371120812639206854697526329,
    0.949107912342758524526189684047851,
    0.864864423359769072789712788640926,
    0.741531185599394439863864773280788,
    0.586087235467691130294144845693013,
    0.405845151377397166906606412076961,
    0.207784955007898467600689403773245,
    0.000000000000000000000000000000000,
)
WGK15 = (
    0.022935322010529224963732008058970,
    0.063092092629978553290700663189204,
    0.104790010322250183839876322541518,
    0.140653259715525918745189590510238,
    0.169004726639267902826583426598550,
    0.190350578064785409913256402421014,
    0.204432940075298892414161999234649,
    0.209482141084727828012999174891714,
)
WG7 = (
    0.129484966168869693270611432679082,
    0.279705391489276667901467771423780,
    0.381830050505118944950369775488975,
    0.417959183673469387755102040816327,
)


def _rule15() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    x = np.array([-t for t in XGK15[:7]] + list(XGK15[::-1]))
    wk = np.array(WGK15[:7] + WGK15[::-1])
    wg = np.zeros(15)
    wg[1::2] = WG7[:3] + WG7[3:] + WG7[:3][::-1]
    for a in (x, wk, wg):
        a.setflags(write=False)
    return x, wk, wg


_GK15 = _rule15()


def gauss_kronrod(n: int = 15) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Kronrod nodes x (15,) ascending, Kronrod weights wk (15,), embedded Gauss weights wg (15,; 0 off the
    Gauss nodes).

    The (7, 15) pair of QUADPACK (:data:`XGK15`, :data:`WGK15`, :data:`WG7`), read-only arrays; no SciPy
    import.  Only ``n = 15`` exists.
    """
    if n != 15:
        raise ValueError(f"gauss_kronrod: expected n = 15 (the (7, 15) rule), got {n!r}")
    return _GK15


def kronrod_panels(breaks: np.ndarray, n: int = 15) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Kronrod nodes (P, n) and Kronrod / Gauss weights (P, n) on every panel of ``breaks``."""
    x, wk, wg = gauss_kronrod(n)
    a, b = breaks[:-1, None], breaks[1:, None]
    hw = 0.5 * (b - a)
    return 0.5 * (a + b) + hw * x[None, :], hw * wk[None, :], hw * wg[None, :]
