"""The cases every benchmark measures: the banana surface and point set, the folded banana, its reference energy.

The surface is ``banana_surface(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94)`` (three arcs;
:data:`SURFACE_ARGS`, shared with ``goursat-sym bench``); the kernels are timed on piece 0 at
h = 0.3, eps = +1; the energies on the same surface with one fold at its second tangency point.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from goursat_sym.app.quick_bench import SURFACE_ARGS
from goursat_sym.constants import SIGMA
from goursat_sym.errors import AccuracyWarning
from goursat_sym.model.families import banana_surface
from goursat_sym.model.surface import GoursatSurface
from goursat_sym.runtime.profile import piece_index

__all__ = [
    "SURFACE_ARGS",
    "PIECE",
    "H_VALUE",
    "EPS_VALUE",
    "AGREE_TOL",
    "NU",
    "SIGMA",
    "curvature_surface",
    "folded_surface",
    "density",
    "reference",
]

#: The piece, h and eps of the kernel timings.
PIECE = 0
H_VALUE = 0.3
EPS_VALUE = 1.0
#: max |a - b| / max |b| per output (K changes sign, so pointwise relative errors are meaningless near K = 0).
AGREE_TOL = 1e-11
#: Poisson's ratio of every bending energy measured.
NU = 0.3


def curvature_surface() -> GoursatSurface:
    """The unfolded banana of the kernel timings."""
    return banana_surface(*SURFACE_ARGS)


def folded_surface() -> GoursatSurface:
    """The banana with one tangent fold (at its second tangency point): the case of the energy timings."""
    s0 = banana_surface(*SURFACE_ARGS)
    return banana_surface(*SURFACE_ARGS, folds=(s0.tangency_points()[1],))


def density(s: GoursatSurface, uu: np.ndarray, vv: np.ndarray, h: float, nu: float = NU) -> np.ndarray:
    """The compiled bending density 2(1+nu) e0 + 2(1-nu) e1 on points (piece and eps looked up by u)."""
    pid = piece_index(s.junctions, uu)
    eps = s.structure.eps_at(uu)
    out = s.kernels("bending", s.param_values, uu, vv, np.full(uu.shape, h), eps, pid=pid)
    return 2 * (1 + nu) * out[:, 0] + 2 * (1 - nu) * out[:, 1]


def reference(s: GoursatSurface, h: float) -> tuple[float, float, float]:
    """Bending energy at the tightest rtol among 1e-14, 1e-13, 1e-12 that converges: value, estimate, rtol."""
    for rtol in (1e-14, 1e-13, 1e-12):
        with warnings.catch_warnings():
            warnings.simplefilter("error", AccuracyWarning)
            try:
                v, e = s.bending_energy(h, rtol=rtol, return_error=True)
                return v, e, rtol
            except AccuracyWarning:
                continue
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AccuracyWarning)
        v, e = s.bending_energy(h, rtol=1e-12, return_error=True)
    return v, e, 1e-12


def reference_total(s: GoursatSurface, h: float) -> tuple[float, float, float]:
    """:func:`reference` bending plus the fold energy at rtol 1e-14; value, estimate, bending rtol used."""
    vb, eb, r = reference(s, h)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AccuracyWarning)
        vf, ef = s.fold_energy(h, rtol=1e-14, return_error=True)
    return vb + vf, eb + ef, r


def param_symbols(s: GoursatSurface) -> dict[Any, Any]:
    """{parameter symbol: its value as a SymPy Float} (what a user substitutes before lambdify)."""
    import sympy as sp

    return {sp.Symbol(n, real=True): sp.Float(x) for n, x in zip(s.param_names, s.param_values)}
