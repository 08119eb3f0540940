"""The meridian direction v: h_max and the anchor of the height z(v, h)."""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable

import numpy as np

from .kernels import Kernels
from .roots import minimize_bounded

__all__ = ["h_max", "flat_at", "anchor"]

_SAMPLES = 4097


def h_max(kernels: Kernels, params: np.ndarray, v_range: tuple[float, float]) -> float:
    """sup of h with V2'^2 - h V1'^2 >= 0 on the whole v_range.

    That is min over v_range of V2'^2 / V1'^2 (``inf`` when V1' = 0
    throughout), with V1', V2' from the generated ``meridian`` kernel.
    Sampled on 4097 points, then the smallest sample is refined with
    Brent's bounded minimisation (:func:`.roots.minimize_bounded`, SciPy's
    ``minimize_scalar(method="bounded")``) between its neighbours;
    end points are exact samples.

    Examples
    --------
    >>> import goursat_sym as gs, math
    >>> s = gs.GoursatSurface(U1="1.5 + cos(u)", U2="sin(u)", V1="10*cos(v)", V2="10*sin(v)",
    ...                       u_range=(0, 1), v_range=(-0.94, 0.94))
    >>> abs(s.h_max - 1 / math.tan(0.94) ** 2) < 1e-14
    True
    """
    ratio = _ratio(kernels, params)
    a, b = v_range
    vv = np.linspace(a, b, _SAMPLES)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # numeric noise only: a KernelCacheWarning still shows
        r = ratio(vv)
    i = int(np.argmin(r))
    best = float(r[i])
    if not math.isfinite(best):
        return math.inf
    lo, hi = vv[max(i - 1, 0)], vv[min(i + 1, _SAMPLES - 1)]
    if 0 < i < _SAMPLES - 1:
        _, fun, ok = minimize_bounded(lambda x: float(ratio(np.array([x]))[0]), float(lo), float(hi),
                                      xatol=1e-14 * max(1.0, abs(b - a)))
        if ok and fun < best:
            best = float(fun)
    return best


def flat_at(kernels: Kernels, params: np.ndarray, v_range: tuple[float, float], hm: float) -> tuple[float, ...]:
    """Where V2'^2 - h_max V1'^2 vanishes: the ends of v_range that reach ``hm`` (to 1e-9), else the inner minimum.

    For the messages at h = h_max (z' = 0 on these v lines).

    >>> import goursat_sym as gs
    >>> s = gs.GoursatSurface(U1="2 + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)",
    ...                       u_range=(0, 1), v_range=(-1, 0.5))
    >>> c = s.compiled
    >>> flat_at(c.kernels, c.param_values, c.v_range, c.h_max)
    (-1.0,)
    """
    a, b = v_range
    vv = np.linspace(a, b, _SAMPLES)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = _ratio(kernels, params)(vv)
    ends = tuple(float(v) for v, x in ((a, r[0]), (b, r[-1])) if x <= hm * (1 + 1e-9))
    return ends or (float(vv[int(np.argmin(r))]),)


def _ratio(kernels: Kernels, params: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    """V2'^2 / V1'^2 on an array of v (inf where V1' = 0)."""
    i1, i2 = kernels.column("meridian", "V1_1"), kernels.column("meridian", "V2_1")

    def ratio(x: np.ndarray) -> np.ndarray:
        m = kernels("meridian", params, x, np.zeros_like(x))
        d1, d2 = m[:, i1], m[:, i2]
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(d1 == 0, np.inf, d2**2 / np.where(d1 == 0, 1.0, d1**2))

    return ratio


def anchor(v_range: tuple[float, float]) -> float:
    """v_a, where z(v_a, h) = V2(v_a) for every h: 0 clipped to v_range."""
    a, b = v_range
    return float(min(max(0.0, a), b))
