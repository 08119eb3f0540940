"""The actuation force dE/dh: the generalised force that holds the shell at deformation h.

Nothing in the domain moves with h (the zeros of w, the junctions, the folds and
the v ends are fixed), so the derivative goes under the integral sign::

    dE_b/dh = int int B (2 (1 + nu) d(DH^2 W)/dh + 2 (1 - nu) d(Ds^2 W)/dh) du dv      (model="paper")
    dE_b/dh = int int B ((1 - nu) d(tr(AA) W)/dh + nu d((tr A)^2 W)/dh) du dv         (model="koiter")
    dE_fo,i/dh = int B sigma (c - c0) dc/dh sqrt(G) dv,   c = |m| / 2,  m = n- + n+,
                 dc/dh = (m . dm/dh) / (2 |m|),  dm/dh = dn-/dh + dn+/dh,

with the exact h-derivatives of the generated ``bending_dh`` and ``normal_dh``
kernel families (SymPy's, no finite differences; derived and compiled on the first
call) and c - c0 in the cancellation-free form of the fold energy.  The integrals
run on the adaptive Gauss-Kronrod scheme of the energies (:mod:`.integrals`).

Limits:

* h = h_max: E_b diverges like log(1/(h_max - h)) and dE_b/dh like 1/(h_max - h);
  every force raises :class:`~goursat_sym.errors.DeformationError` there (there is
  no finite force that holds the shell at h_max, and no h beyond it).
* h = 0: every term of the densities is quadratic in the h-differences, so the force
  is 0, unless w = U1 U2' - U2 U1' vanishes somewhere on u_range: then the bending
  energy grows like sqrt(h) (the ~sqrt(h) layer of theta_u at the zero) and
  dE_b/dh = +inf at h = 0, returned with a
  :class:`~goursat_sym.errors.DivergenceWarning` (the one-sided limit; the energy
  itself is finite there, unlike at h_max).  The fold force is 0 at h = 0 for every
  fold: away from a zero of w dc/dh is finite and c - c0 = 0; on a zero of w the
  rest fold angle is 0, so c - c0 = O(h) and dc/dh = O(1).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..constants import SIGMA
from ..errors import DivergenceWarning
from ..warn import warn
from .compiled import CompiledSurface
from .energy import density_weights
from .fold_line import fold_integrals, fold_parts, fold_sides
from .integrals import Integral, grid_density, line_integral, surface_integral
from .panels import u_breaks, v_breaks
from .results import fold_out, shape_out
from .validate import check_below_max, check_material

__all__ = ["bending_force", "fold_force", "total_force"]


def bending_force(
    cs: CompiledSurface,
    h: Any,
    nu: float = 0.3,
    B: float = 1.0,
    rtol: float = 1e-8,
    model: str = "paper",
    return_error: bool = False,
):
    """dE_b/dh, the h-derivative of :func:`goursat_sym.runtime.energy.bending_energy`.

    Parameters
    ----------
    cs : CompiledSurface
    h : float or array_like
        Deformation(s), 0 <= h < h_max.
    nu, B, rtol, model
        As for the bending energy (rtol: relative accuracy of the force).
    return_error : bool
        Also return the error estimate(s).

    Returns
    -------
    float or ndarray (shape of h), and the error estimate(s) if asked.
        At h = 0: 0, or +inf with a :class:`~goursat_sym.errors.DivergenceWarning`
        where w has a zero on u_range (E_b ~ sqrt(h)).

    Raises
    ------
    DeformationError
        h < 0, h > h_max, h not finite, or h = h_max (the force diverges there).
    """
    check_material(nu, B, rtol)
    weights = density_weights(model, nu, prefix="d_")
    hh = check_below_max(cs, h, "bending force")
    vals, errs = np.zeros(hh.shape), np.zeros(hh.shape)
    for idx, hv in np.ndenumerate(hh):
        if hv == 0.0:
            vals[idx] = math.inf if cs.structure.tangency else 0.0
            continue
        fn = grid_density(cs, float(hv), "bending_dh", weights, "bending force density")
        r = surface_integral(
            cs, float(hv), fn, u_breaks(cs, float(hv), rtol), v_breaks(cs, float(hv)), rtol, "bending force"
        )
        vals[idx], errs[idx] = B * r.value, B * r.error
    if np.isinf(vals).any():
        warn(
            f"bending force at h = 0: +inf. w = U1 U2' - U2 U1' vanishes at u = "
            f"{', '.join(f'{z:.6g}' for z in cs.structure.tangency)}, where theta_u changes across a layer of "
            "width ~sqrt(h): E_b grows like sqrt(h) and dE_b/dh like h^(-1/2). The other entries are unaffected; "
            "evaluate at h > 0 for finite values.",
            DivergenceWarning,
        )
    return shape_out(vals, errs, np.ndim(h), return_error)


def _fold_dh_integrand(cs: CompiledSurface, i: int, v: np.ndarray, h: float) -> np.ndarray:
    """2 (c - c0) dc/dh sqrt(G) at fold i on v nodes (c = cos(alpha/2) = |n- + n+| / 2)."""
    dc, m, sqrt_g = fold_parts(cs, i, v, h)
    left, right = fold_sides(cs, i, v, h, "normal_dh")
    mh = left + right
    nm = np.sqrt((m * m).sum(axis=0))
    ch = np.where(nm > 0, (m * mh).sum(axis=0) / np.where(nm > 0, 2 * nm, 1.0), 0.0)
    return 2 * dc * ch * sqrt_g


def _fold_once(cs: CompiledSurface, i: int, h: float, rtol: float) -> Integral:
    return line_integral(
        lambda v: _fold_dh_integrand(cs, i, v, h), v_breaks(cs, h), rtol, f"fold force density of fold {i}", h
    )


def fold_force(
    cs: CompiledSurface,
    h: Any,
    sigma: float = SIGMA,
    B: float = 1.0,
    rtol: float = 1e-8,
    per_fold: bool = False,
    return_error: bool = False,
):
    """dE_fold/dh, the h-derivative of :func:`goursat_sym.runtime.energy.fold_energy` (0 at h = 0).

    Returns a float (array for array h; last axis over folds if ``per_fold``), and
    the error estimate(s) with ``return_error``.  Raises
    :class:`~goursat_sym.errors.DeformationError` at h = h_max, as :func:`bending_force`.
    """
    check_material(0.3, B, rtol, sigma)
    hh = check_below_max(cs, h, "fold force")
    vals, errs = fold_integrals(hh, len(cs.folds), lambda i, hv: _fold_once(cs, i, hv, rtol), 0.5 * B * sigma)
    return fold_out(vals, errs, np.ndim(h), per_fold, return_error)


def total_force(
    cs: CompiledSurface,
    h: Any,
    nu: float = 0.3,
    sigma: float = SIGMA,
    B: float = 1.0,
    rtol: float = 1e-8,
    model: str = "paper",
    return_error: bool = False,
):
    """dE_total/dh = bending force + fold force: the actuation force (see the module docstring)."""
    check_below_max(cs, h, "actuation force")
    b, eb = bending_force(cs, h, nu=nu, B=B, rtol=rtol, model=model, return_error=True)
    f, ef = fold_force(cs, h, sigma=sigma, B=B, rtol=rtol, return_error=True)
    return (b + f, eb + ef) if return_error else b + f
