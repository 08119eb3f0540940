"""The meridian direction v: h_max and the height z(v, h)."""

from __future__ import annotations

import math
import warnings
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np
import sympy as sp
from scipy.optimize import minimize_scalar

from .symbols import v

if TYPE_CHECKING:
    from .surface import GoursatSurface

__all__ = ["h_max", "anchor"]

_SAMPLES = 4097


@lru_cache(maxsize=256)
def _lambdify_slopes(V1: sp.Expr, V2: sp.Expr, names: tuple[str, ...]):  # noqa: ANN202
    psyms = [sp.Symbol(n, real=True) for n in names]
    return sp.lambdify((v, *psyms), [sp.diff(V1, v), sp.diff(V2, v)], modules="numpy")


def h_max(surface: GoursatSurface) -> float:
    """sup of h with V2'^2 - h V1'^2 >= 0 on the whole v_range.

    That is min over v_range of V2'^2 / V1'^2 (``inf`` when V1' = 0
    throughout).  Sampled on 4097 points, then the smallest sample is
    refined with :func:`scipy.optimize.minimize_scalar` (bounded) between
    its neighbours; end points are exact samples.

    Examples
    --------
    >>> import goursat_sym as gs, math
    >>> s = gs.GoursatSurface(U1="1.5 + cos(u)", U2="sin(u)", V1="10*cos(v)", V2="10*sin(v)",
    ...                       u_range=(0, 1), v_range=(-0.94, 0.94))
    >>> abs(s.h_max - 1 / math.tan(0.94) ** 2) < 1e-14
    True
    """
    pv = list(surface.param_values)
    fn = _lambdify_slopes(surface.V1, surface.V2, surface.param_names)

    def ratio(x: np.ndarray | float) -> np.ndarray:
        d1, d2 = (np.broadcast_to(np.asarray(y, dtype=float), np.shape(x)) for y in fn(x, *pv))
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.where(d1 == 0, np.inf, d2**2 / np.where(d1 == 0, 1.0, d1**2))
        return r

    a, b = surface.v_range
    vv = np.linspace(a, b, _SAMPLES)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = ratio(vv)
    i = int(np.argmin(r))
    best = float(r[i])
    if not math.isfinite(best):
        return math.inf
    lo, hi = vv[max(i - 1, 0)], vv[min(i + 1, _SAMPLES - 1)]
    if 0 < i < _SAMPLES - 1:
        res = minimize_scalar(lambda x: float(ratio(np.array([x]))[0]), bounds=(lo, hi), method="bounded",
                              options={"xatol": 1e-14 * max(1.0, abs(b - a))})
        if res.success and res.fun < best:
            best = float(res.fun)
    return best


def anchor(surface: GoursatSurface) -> float:
    """v_a, where z(v_a, h) = V2(v_a) for every h: 0 clipped to v_range."""
    a, b = surface.v_range
    return float(min(max(0.0, a), b))
