"""Bending, fold and total energies with an accuracy knob (``rtol``).

Bending (paper eq. 1.3.10, ``model="paper"``)::

    E_b = int int B ((Dk1)^2 + 2 nu Dk1 Dk2 + (Dk2)^2) sqrt(EG - F^2) du dv
        = int int B (2 (1 + nu) DH^2 + 2 (1 - nu) Ds^2) W du dv,

Dk_i = k_i(h) - k_i(0), s = sqrt(H^2 - K); or ``model="koiter"``:
B [(1 - nu) tr((g^-1 DII)^2) + nu (tr g^-1 DII)^2] W with DII = II(h) - II(0).
The kernels compute DL, DN in cancellation-free form
(:mod:`goursat_sym.symbolic.difference`), and DH, Ds from them (K is h-invariant), so
E_b/h^2 stays accurate down to h ~ 1e-12.  Rest-state values are formed
inside the same kernel pass (never in a separate subtraction).

Fold i (eq. 1.4.1)::

    E_fo,i = int B sigma/2 (cos(alpha/2) - cos(alpha_0/2))^2 sqrt(G(u_fo,i, v)) dv

with cos(alpha/2) = |n- + n+| / 2 (accurate near alpha = pi) and the
difference written as (Dm . (m + m0)) / (2 (|m| + |m0|)), m = n- + n+,
Dm from the cancellation-free normal differences.

Quadrature: adaptive tensor Gauss-Kronrod (7, 15) on cells (QUADPACK's rule,
as SciPy's; :mod:`.cubature`).  The initial tensor mesh (:mod:`.panels`): u
panels broken at junctions, folds and zeros of w and graded geometrically
toward each zero of w down to the layer width (~ sqrt(h)) and, for tight rtol
or small h, its sub-layer (~ h), at a ratio set by rtol; v panels graded toward
the ends as h -> h_max.  Per cell the Kronrod-Gauss differences in u and in v
estimate the error; the cells with the largest estimates are halved, each on
its own, until the summed estimate is below rtol |Q|.  ``scipy.integrate.cubature``, bisecting in
both directions, is far slower on the sqrt(h) layer and serves as a test reference (docs/design-notes.md).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..constants import SIGMA
from ..errors import DivergenceWarning, EnergyError
from ..warn import warn
from .compiled import CompiledSurface
from .fold_line import fold_integrals, fold_parts
from .integrals import Integral, grid_density, line_integral, surface_integral
from .meridian import flat_at
from .panels import u_breaks, v_breaks
from .results import fold_out, shape_out
from .validate import check_h, check_material, diverges_at

__all__ = [
    "bending_energy",
    "fold_energy",
    "total_energy",
    "Integral",
    "density_weights",
]


# ------------------------------------------------------------- bending
#: The bending density's weights per output column of the ``bending`` family.
def density_weights(model: str, nu: float, prefix: str = "") -> dict[str, float]:
    """Weights of the output columns (``prefix`` + name) whose sum is the density of ``model``."""
    if model == "paper":
        return {prefix + "dH_sq_W": 2 * (1 + nu), prefix + "ds_sq_W": 2 * (1 - nu)}
    if model == "koiter":
        return {prefix + "tr_AA_W": 1 - nu, prefix + "trA_sq_W": nu}
    raise EnergyError(f"model: expected 'paper' or 'koiter', got {model!r}. Pass model='paper'.")


def _bending_once(cs: CompiledSurface, h: float, rtol: float, model: str, nu: float, threads: int = 1) -> Integral:
    """Adaptive tensor Gauss-Kronrod (7, 15) on cells (:func:`.cubature.adapt`), from graded panels.

    The grading, not a sharper error estimate, places the nodes (why and the measurements:
    docs/design-notes.md, "The error estimate").
    """
    fn = grid_density(cs, h, "bending", density_weights(model, nu), "bending density", threads)
    return surface_integral(cs, h, fn, u_breaks(cs, h, rtol), v_breaks(cs, h), rtol, "bending energy")


def bending_energy(
    cs: CompiledSurface,
    h: Any,
    nu: float = 0.3,
    B: float = 1.0,
    rtol: float = 1e-8,
    model: str = "paper",
    return_error: bool = False,
    threads: int = 1,
):
    """Bending energy E_b(h) of the surface over u_range x v_range.

    Parameters
    ----------
    cs : CompiledSurface
    h : float or array_like
        Deformation(s), 0 <= h <= h_max.
    nu : float
        Poisson's ratio in (-1, 0.5].
    B : float
        Bending modulus > 0.
    rtol : float
        Relative accuracy, 1e-14 <= rtol <= 1e-1.
    model : {"paper", "koiter"}
        Density in principal curvatures (eq. 1.3.10) or the Koiter form.
    return_error : bool
        Also return the error estimate(s).
    threads : int
        Threads for the density grids (each grid's u rows split among them; the
        result is bit-identical to ``threads=1``).

    Returns
    -------
    float or ndarray (shape of h), and the error estimate(s) if asked.
        At h = h_max the value is ``+inf`` (error 0) with a
        :class:`~goursat_sym.errors.DivergenceWarning`: the energy diverges
        like log(1/delta) at h = h_max (1 - delta).  Every other entry is what
        it would be alone.

    Examples
    --------
    >>> import goursat_sym as gs
    >>> s = gs.GoursatSurface(U1="2 + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)",
    ...                       u_range=(0, 2), v_range=(-1, 1))
    >>> float(s.bending_energy(0.0))
    0.0
    """
    check_material(nu, B, rtol)
    if model not in ("paper", "koiter"):
        raise EnergyError(f"model: expected 'paper' or 'koiter', got {model!r}. Pass model='paper'.")
    hh = check_h(cs, h)
    vals = np.zeros(hh.shape)
    errs = np.zeros(hh.shape)
    for idx, hv in np.ndenumerate(hh):
        if hv == 0.0:
            continue
        if diverges_at(cs, float(hv)):
            vals[idx] = math.inf
            continue
        r = _bending_once(cs, float(hv), rtol, model, nu, threads)
        vals[idx], errs[idx] = B * r.value, B * r.error
    if np.isinf(vals).any():
        warn(
            f"bending energy at h = h_max = {cs.h_max!r}: +inf. {_flat_lines(cs)} The other entries are unaffected; "
            "evaluate at h < h_max (e.g. 0.999 * h_max) for finite values.",
            DivergenceWarning,
        )
    return shape_out(vals, errs, np.ndim(h), return_error)


def _flat_lines(cs: CompiledSurface) -> str:
    """Where z' = sqrt(V2'^2 - h V1'^2) vanishes at h_max and how the energy diverges, in the surface's own v."""
    at = flat_at(cs.kernels, cs.param_values, cs.v_range, cs.h_max)
    where = " and ".join(f"v = {v:.6g}" for v in at)
    if all(v in cs.v_range for v in at):
        ends = "the ends " if len(at) > 1 else "the end "
        return (
            f"At h = h_max, V2'^2 - h V1'^2 vanishes at {ends}{where} of v_range={cs.v_range!r}: the longitudinal "
            "curvature diverges like 1/sqrt(|v - v_end|) toward them, and E_b like log(1/delta) at "
            "h = h_max (1 - delta)."
        )
    return (
        f"At h = h_max, V2'^2 - h V1'^2 vanishes at {where}, inside v_range={cs.v_range!r}, where the longitudinal "
        "curvature diverges."
    )


# ----------------------------------------------------------------- folds
def _fold_integrand(cs: CompiledSurface, i: int, v: np.ndarray, h: float) -> np.ndarray:
    """(cos(alpha/2) - cos(alpha0/2))^2 sqrt(G) at fold i, on v nodes."""
    dc, _, sqrt_g = fold_parts(cs, i, v, h)
    return dc**2 * sqrt_g


def _fold_once(cs: CompiledSurface, i: int, h: float, rtol: float) -> Integral:
    """Adaptive Gauss-Kronrod (7, 15) in v: the panels within 1/4 of the largest Kronrod-Gauss difference halved."""
    return line_integral(lambda v: _fold_integrand(cs, i, v, h), v_breaks(cs, h), rtol, f"fold energy of fold {i}", h)


def fold_energy(
    cs: CompiledSurface,
    h: Any,
    sigma: float = SIGMA,
    B: float = 1.0,
    rtol: float = 1e-8,
    per_fold: bool = False,
    return_error: bool = False,
):
    """Fold energy sum_i E_fo,i(h) (eq. 1.4.1), or per fold with ``per_fold=True``.

    Returns a float (array for array h; last axis over folds if ``per_fold``).

    Examples
    --------
    >>> import goursat_sym as gs
    >>> s = gs.GoursatSurface(U1="2 + cos(u)", U2="sin(u)", V1="cos(v)", V2="2*sin(v)",
    ...                       u_range=(0, 2), v_range=(-1, 1), folds=(1.0,))
    >>> float(s.fold_energy(0.0))
    0.0
    """
    check_material(0.3, B, rtol, sigma)
    hh = check_h(cs, h)
    vals, errs = fold_integrals(hh, len(cs.folds), lambda i, hv: _fold_once(cs, i, hv, rtol), 0.5 * B * sigma)
    return fold_out(vals, errs, np.ndim(h), per_fold, return_error)


def total_energy(
    cs: CompiledSurface,
    h: Any,
    nu: float = 0.3,
    sigma: float = SIGMA,
    B: float = 1.0,
    rtol: float = 1e-8,
    model: str = "paper",
    return_error: bool = False,
    threads: int = 1,
):
    """Bending plus the sum of fold energies (``threads``: see :func:`bending_energy`)."""
    b, eb = bending_energy(cs, h, nu=nu, B=B, rtol=rtol, model=model, return_error=True, threads=threads)
    f, ef = fold_energy(cs, h, sigma=sigma, B=B, rtol=rtol, return_error=True)
    return (b + f, eb + ef) if return_error else b + f
