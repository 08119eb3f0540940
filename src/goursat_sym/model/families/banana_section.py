"""The banana shell's section quantities (volume, opening area, lambda) and their exact gradients.

The plain values are the paper's formulas (``scipy.integrate.quad`` for the
meridian integrals, Gauss-Kronrod panels for the rest area); ``grad=True``
adds the derivatives from :mod:`goursat_sym.runtime.section_gradient`, with
the domain's motion of :func:`.banana_motion.banana_motion` (junctions, u_cl,0,
folds, v0) over :data:`.banana_motion.VARIABLES`:

* ``volume(sh, grad=True)``: ``(Vol, dVol_dp)`` (h-free: no d/dh entry);
* ``opening_area(sh, h, grad=True)``: ``(Delta S, dS_dh, dS_dp)``; at h = 0 ``dS_dh`` is +-inf (Delta S ~
  h log(1/h), a :class:`~goursat_sym.errors.DivergenceWarning`);
* ``vertical_deformation(sh, h, grad=True)``: ``(lambda, dlambda_dh, dlambda_dp)``; lambda reads the
  meridian only (c, d, v0), so the R1, alpha1, alpha2, b entries are 0 and alpha1 = alpha2 is allowed.

``sh`` is a :class:`.banana.Banana` (not imported: the shell module imports this one).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ...runtime.motion import Motion
from ...runtime.quadrature import kronrod_panels
from ...runtime.section_gradient import lambda_gradient, normalised_opening_gradient, opening_gradient, volume_gradient
from ...runtime.validate import check_below_max, check_h
from ..gradients import per_h
from .banana_motion import VARIABLES, banana_motion

__all__ = ["lambda_of", "volume", "opening_area", "vertical_deformation"]


def lambda_of(v0: float, c: float, d: float, h: float) -> float:
    """lambda = z(v0, h) / z(v0, 0) = int_0^v0 sqrt(d^2 cos^2 - h c^2 sin^2) / (d sin v0) (ERRATA 5).

    Integrated with ``scipy.integrate.quad`` (the closed form is the
    incomplete elliptic integral d E(v0 | 1 + h c^2/d^2), whose parameter
    exceeds 1, outside ``scipy.special.ellipeinc``; the tests check against
    ``mpmath.ellipe``).
    """
    from scipy.integrate import quad

    k = h * (c / d) * (c / d)  # scale-free: lambda depends on h c^2 / d^2 only (no overflow of d^2, c^2)
    val, _ = quad(
        lambda t: math.sqrt(max(math.cos(t) ** 2 - k * math.sin(t) ** 2, 0.0)),
        0.0,
        v0,
        epsabs=0.0,
        epsrel=1e-13,
        limit=200,
    )
    return val / math.sin(v0)


def _volume(sh: Any) -> float:
    """Inner volume of the closed rest shell (see :meth:`.banana.Banana.volume`)."""
    s = sh.surface
    u0, u1 = s.u_range
    breaks = np.unique(np.concatenate([s.structure.breaks, np.linspace(u0, u1, 65)]))
    xn, wk, _ = kronrod_panels(breaks)
    uu = xn.ravel()
    w = s.kernels("profile", s.param_values, uu, pid=s.compiled.piece_index(uu))[:, 4]
    # x y' - y x' = r^2 dtheta/du = tau w at rest (tau = eps sign(w)).
    A0 = abs(float(np.sum(wk.ravel() * s.structure.tau_at(uu) * w)))
    cubic = 2 * math.sin(sh.v0) - (2.0 / 3.0) * math.sin(sh.v0) ** 3
    return A0 * sh.c**2 * sh.d * cubic


def _opening(sh: Any, h: float) -> float:
    """Delta S(h) = y(u_cl0, 0, h) / c int c cos v sqrt(d^2 cos^2 v - h c^2 sin^2 v) dv (``quad``)."""
    from scipy.integrate import quad

    y0 = float(sh.surface.points(sh.u_cl0, 0.0, h)[1])
    c, d = sh.c, sh.d
    val, _ = quad(
        lambda t: c * math.cos(t) * math.sqrt(max(d * d * math.cos(t) ** 2 - h * c * c * math.sin(t) ** 2, 0.0)),
        -sh.v0,
        sh.v0,
        epsabs=0.0,
        epsrel=1e-13,
        limit=200,
    )
    return y0 / c * val


#: Why the section gradients refuse h = h_max.
_WHY = (
    "z'(+-v0, h) = 0: the shell's ends turn vertical, the bending energy is infinite and no h lies beyond, so "
    "the derivatives are one-sided there"
)


def _below_max(s: Any, h: Any, what: str) -> np.ndarray:
    return check_below_max(s, h, what, _WHY)


def _by_h(
    h: Any, value: Callable[[float], float], grad: Callable[[float], tuple[float, float, np.ndarray]], hh: np.ndarray
) -> tuple:
    """(value, d_dh, d_dp dict) at each h of ``hh`` (checked): the plain ``value``, the gradient's derivatives."""
    return per_h(h, hh, VARIABLES, lambda x: (value(x), *grad(x)[1:]))


def volume(sh: Any, grad: bool = False) -> Any:
    """Vol, or ``(Vol, dVol_dp)`` with ``grad`` (dict over VARIABLES; no h entry: the rest shell is h-free)."""
    if not grad:
        return _volume(sh)
    _, dV = volume_gradient(sh.surface.compiled, banana_motion(sh))
    return _volume(sh), dict(zip(VARIABLES, map(float, dV)))


def _each_h(h: Any, hh: np.ndarray, value: Callable[[float], float]) -> Any:
    """``value`` at each h of the checked ``hh``: a float for a scalar h, an array of h's shape otherwise."""
    if np.ndim(h) == 0:
        return value(float(hh))
    out = np.empty(hh.shape)
    for idx, hv in np.ndenumerate(hh):
        out[idx] = value(float(hv))
    return out


def opening_area(sh: Any, h: Any, normalised: bool = False, grad: bool = False) -> Any:
    """Delta S(h) (over Vol^(2/3) if ``normalised``), or ``(value, d_dh, d_dp)`` with ``grad``; arrays of h
    give arrays.
    """
    if not grad:
        hh = check_h(sh.surface.compiled, h)
        scale = _volume(sh) ** (2.0 / 3.0) if normalised else 1.0
        return _each_h(h, hh, lambda x: _opening(sh, x) / scale)
    s = sh.surface.compiled
    hh = _below_max(s, h, "banana opening_area gradient")
    motion = banana_motion(sh)
    if normalised:
        vol = _volume(sh)
        return _by_h(
            h, lambda x: _opening(sh, x) / vol ** (2.0 / 3.0), lambda x: normalised_opening_gradient(s, motion, x), hh
        )
    return _by_h(h, lambda x: _opening(sh, x), lambda x: opening_gradient(s, motion, x), hh)


def _meridian_motion(sh: Any) -> Motion:
    """The motion of lambda's variables: c, d as kernel parameters, v0 as the v ends; nothing else moves it."""
    s = sh.surface.compiled
    n = len(VARIABLES)
    params = np.zeros((n, len(s.param_names)))
    for k, p in enumerate(s.param_names):
        if p in VARIABLES:
            params[VARIABLES.index(p), k] = 1.0
    v_ends = np.zeros((n, 2))
    v_ends[VARIABLES.index("v0")] = (-1.0, 1.0)
    return Motion(
        VARIABLES, params, np.zeros((n, len(s.junctions))), np.zeros((n, 2)), v_ends, np.zeros((n, len(s.folds)))
    )


def vertical_deformation(sh: Any, h: Any, grad: bool = False) -> Any:
    """lambda(h) = z(v0, h) / z(v0, 0), or ``(lambda, dlambda_dh, dlambda_dp)`` with ``grad``; arrays of h
    give arrays.
    """
    s = sh.surface.compiled
    if not grad:
        return _each_h(h, check_h(s, h), lambda x: lambda_of(sh.v0, sh.c, sh.d, x))
    hh = _below_max(s, h, "banana vertical_deformation gradient")
    motion = _meridian_motion(sh)
    return _by_h(h, lambda x: lambda_of(sh.v0, sh.c, sh.d, x), lambda x: lambda_gradient(s, motion, x), hh)
