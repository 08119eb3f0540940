"""``grad=True`` of the energies: (E, dE/dh, dE/dp) with dE/dp a dict over the free parameters.

The free parameters of a :class:`~goursat_sym.model.surface.GoursatSurface`
are its ``params`` (the kernels' runtime parameters): its ranges and numeric
folds are numbers and stay put, its tangent folds (``folds="tangent"``)
follow the zeros of w.  A family such as the banana has its own variables
(v0, and junctions that move with R1, alpha1, alpha2) and builds its own
:class:`~goursat_sym.runtime.motion.Motion`.  The numbers come from
:func:`goursat_sym.runtime.energy_gradient.energy_and_gradient`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ..errors import GradientError
from ..runtime.compiled import CompiledSurface
from ..runtime.energy_gradient import energy_and_gradient
from ..runtime.motion import Motion, check_topology, fixed_motion
from ..runtime.validate import check_below_max, check_material

__all__ = ["surface_motion", "select_variables", "energy_gradient", "surface_gradient", "per_h"]


def surface_motion(compiled: CompiledSurface, fold_rule: str | None) -> Motion:
    """The motion of a user surface: its params are the variables; tangent folds follow the zeros of w."""
    return fixed_motion(compiled, fold_rule == "tangent")


def select_variables(motion: Motion, wrt: Sequence[str] | str | None, what: str) -> Motion:
    """The rows of ``wrt`` (all for None), or a :class:`~goursat_sym.errors.GradientError` naming the free ones."""
    if wrt is None:
        return motion
    names: tuple[Any, ...]  # checked below: anything but names is refused
    try:
        names = (wrt,) if isinstance(wrt, str) else tuple(wrt)
    except TypeError:  # not a name nor a sequence of names
        names = (wrt,)
    bad = [n for n in names if not isinstance(n, str) or n not in motion.names]
    if bad or not names or len(set(names)) != len(names):
        raise GradientError(
            f"{what} wrt: expected distinct names among the free parameters {list(motion.names)}, got {list(names)!r}"
            f"{' (not free: ' + ', '.join(map(repr, bad)) + ')' if bad else ''}. Ranges, numeric folds and "
            "built-in constants are not parameters: put what should vary into params."
        )
    return motion.select(names)


def energy_gradient(
    compiled: CompiledSurface,
    motion: Motion,
    kind: str,
    h: Any,
    *,
    nu: float = 0.3,
    sigma: float = 1.0,
    B: float = 1.0,
    rtol: float = 1e-8,
    model: str = "paper",
) -> tuple:
    """(E, dE_dh, dE_dp) of ``kind`` ("bending", "fold", "total") at h (float or array), dE_dp a dict."""
    check_material(nu, B, rtol, sigma)
    hh = check_below_max(compiled, h, f"{kind} energy gradient")
    check_topology(compiled, motion, f"{kind} energy gradient")
    return per_h(
        h,
        hh,
        motion.names,
        lambda x: energy_and_gradient(compiled, motion, x, kind, nu=nu, sigma=sigma, B=B, rtol=rtol, model=model),
    )


def per_h(
    h: Any, hh: np.ndarray, names: Sequence[str], at: Callable[[float], tuple[float, float, np.ndarray]]
) -> tuple:
    """(value, d_dh, d_dp dict over ``names``) from ``at(h) = (value, d_dh, d_dx)`` at each h of the checked ``hh``;
    floats for a scalar h, arrays of its shape otherwise."""
    val, dh = np.zeros(hh.shape), np.zeros(hh.shape)
    grad = np.zeros(hh.shape + (len(names),))
    for idx, hv in np.ndenumerate(hh):
        val[idx], dh[idx], grad[idx] = at(float(hv))
    if np.ndim(h) == 0:
        return float(val), float(dh), {n: float(grad[..., j]) for j, n in enumerate(names)}
    return val, dh, {n: grad[..., j] for j, n in enumerate(names)}


def surface_gradient(
    compiled: CompiledSurface, fold_rule: str | None, kind: str, h: Any, wrt: Any, return_error: bool, **options: Any
) -> tuple:
    """``GoursatSurface.<kind>_energy(h, grad=True, wrt=...)``."""
    if return_error:  # or per_fold for the fold energy
        raise GradientError(
            f"{kind}_energy: expected return_error=False (and per_fold=False) with grad=True, got "
            "True. Call once without grad=True for the error estimate or the folds one by one."
        )
    motion = select_variables(surface_motion(compiled, fold_rule), wrt, f"{kind}_energy")
    return energy_gradient(compiled, motion, kind, h, **options)
