"""The meridian direction v: h_max and the anchor of the height z(v, h)."""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable

import numpy as np

from ..memo import PerOwner, bits
from .kernels import Kernels
from .roots import minimize_bounded

__all__ = ["h_max", "h_max_gradient", "flat_at", "anchor"]

_SAMPLES = 4097

#: h_max's minima by kernel module, then by the numbers (see :func:`_minimum`).
_MINIMA: PerOwner[tuple[float, float]] = PerOwner(256)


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
    return _minimum(kernels, params, v_range)[0]


def _minimum(kernels: Kernels, params: np.ndarray, v_range: tuple[float, float]) -> tuple[float, float]:
    """(min over v_range of V2'^2 / V1'^2, the v where it is reached): :func:`h_max`'s search.

    Kept per kernel module for the bits of ``params`` and ``v_range``, as the tangency points are.
    """
    return _MINIMA.of(kernels.module).get_or(bits(params, v_range), lambda: _search(kernels, params, v_range))


def _search(kernels: Kernels, params: np.ndarray, v_range: tuple[float, float]) -> tuple[float, float]:
    ratio = _ratio(kernels, params)
    a, b = v_range
    vv = np.linspace(a, b, _SAMPLES)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # numeric noise only: a KernelCacheWarning still shows
        r = ratio(vv)
    i = int(np.argmin(r))
    best, where = float(r[i]), float(vv[i])
    if not math.isfinite(best):
        return math.inf, where
    lo, hi = vv[max(i - 1, 0)], vv[min(i + 1, _SAMPLES - 1)]
    if 0 < i < _SAMPLES - 1:
        x, fun, ok = minimize_bounded(
            lambda x: float(ratio(np.array([x]))[0]), float(lo), float(hi), xatol=1e-14 * max(1.0, abs(b - a))
        )
        if ok and fun < best:
            best, where = float(fun), float(x)
    return best, where


def h_max_gradient(
    kernels: Kernels, params: np.ndarray, v_range: tuple[float, float]
) -> tuple[float, float, np.ndarray]:
    """(h_max, the v where it is reached, d h_max / d p over the module's parameters), exact.

    h_max(p) = min over the fixed v_range of r(v, p) = V2'^2 / V1'^2, so (envelope theorem) its
    derivative is the partial derivative of r at the minimiser v*, inner or an end:
    r_p = 2 (V2' V2'_p - r V1' V1'_p) / V1'^2.  V2'_p is a column of the ``meridian_dp`` kernel; V1' V1'_p
    comes from its ``dz_v`` column at h = h_max / 2, where g = V2'^2 - h V1'^2 = V2'^2 / 2 > 0 at v*:
    dz_v = sqrt(g) - V2' gives g_p = 2 sqrt(g) (dz_v_p + V2'_p), and g_p = 2 V2' V2'_p - 2 h V1' V1'_p.
    The slope is first order in the error of v* (r_pv (v - v*)), and Brent's search on values finds an inner v* to
    ~1e-8 only (the values are flat there): :func:`_refine` takes it to ~1e-12 first.
    Where r has two minimisers with different slopes (a tie between the ends, say) h_max has a kink and this is
    the slope at the one found first.  An infinite h_max (V1' = 0 throughout) has a zero gradient.

    >>> import goursat_sym as gs
    >>> s = gs.GoursatSurface(U1="2 + cos(u)", U2="sin(u)", V1="cos(v)", V2="a*sin(v)", u_range=(0, 1),
    ...                       v_range=(-1, 1), params={"a": 2.0})
    >>> c = s.compiled
    >>> hm, v, g = h_max_gradient(c.kernels, c.param_values, c.v_range)   # h_max = a^2 / tan(1)^2
    >>> (abs(v), round(hm, 12) == round(4 / math.tan(1) ** 2, 12),
    ...  round(float(g[0]), 12) == round(4 / math.tan(1) ** 2, 12))
    (1.0, True, True)
    """
    hm, where = _minimum(kernels, params, v_range)
    n = len(params)
    if n == 0 or not math.isfinite(hm) or hm == 0.0:
        return hm, where, np.zeros(n)
    where = _refine(_ratio(kernels, params), where, v_range)
    h = 0.5 * hm
    x, hh = np.array([where]), np.array([h])
    base = dict(zip(kernels.outputs("meridian"), kernels.rows("meridian", params, x, hh)[0][:, 0]))
    sens = dict(zip(kernels.outputs("meridian_dp"), kernels.rows("meridian_dp", params, x, hh)[0][:, 0]))
    d1, d2 = float(base["V1_1"]), float(base["V2_1"])
    root_g = d2 + float(base["dz_v"])  # sqrt(V2'^2 - h V1'^2), cancellation-free
    r = d2 * d2 / (d1 * d1)
    out = np.zeros(n)
    for j, name in enumerate(kernels.module.PARAMS):
        d2_p, dz_p = float(sens[f"V2_1__{name}"]), float(sens[f"dz_v__{name}"])
        g_p = 2.0 * root_g * (dz_p + d2_p)
        d1d1_p = (2.0 * d2 * d2_p - g_p) / (2.0 * h)
        out[j] = 2.0 * (d2 * d2_p - r * d1d1_p) / (d1 * d1)
    return hm, where, out


def _refine(ratio: Callable[[np.ndarray], np.ndarray], v: float, v_range: tuple[float, float], steps: int = 3) -> float:
    """An inner minimiser of ``ratio`` to ~1e-12: Newton steps on dr/dv = 0 (the kernels give V1', V2', not V1'', V2'').

    dr/dv comes from central differences at e and 2 e (Richardson: the e^2 term cancels, rounding leaves
    ~eps r / e), d2r/dv2 from the three points at e; e = 2.5e-4 of the v_range's width (on a test meridian
    v* is then off by 3e-14; at 1e-3 the e^4 term shifted it by 1e-11).  An end, or a minimiser within 2 e
    of one, is returned as it is.
    """
    a, b = v_range
    e = 2.5e-4 * (b - a)
    for _ in range(steps):
        if not a + 2 * e <= v <= b - 2 * e:
            break
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            rm2, rm1, r0, rp1, rp2 = (float(x) for x in ratio(v + e * np.array([-2.0, -1.0, 0.0, 1.0, 2.0])))
        slope = (4.0 * (rp1 - rm1) / (2 * e) - (rp2 - rm2) / (4 * e)) / 3.0
        curvature = (rp1 - 2.0 * r0 + rm1) / (e * e)
        if not (curvature > 0.0 and math.isfinite(slope)):
            break
        step = -slope / curvature
        if abs(step) > e:  # a Newton step, not a search: Brent's v* is within ~1e-8
            break
        v += step
        if abs(step) <= 1e-15 * max(1.0, abs(v)):
            break
    return v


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
