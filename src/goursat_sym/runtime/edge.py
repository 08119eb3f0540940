"""Where the meridian's slope vanishes: V2'^2 - h V1'^2 = 0 (h = h_max at the v where the minimum is).

There z'(v, h) = sqrt(V2'^2 - h V1'^2) = 0 and the deformed surface has a vertical
tangent along a u line.  The kernels then divide by z' and return inf or NaN
(0 * inf).  The true limits as h -> h_max are known:

* K is h-invariant (isometry): its rest value;
* E, F, G and sqrt(EG - F^2) are h-free: their rest values;
* L = (V1 + U3)^2 z' delta / W -> 0 and M = 0, while N ~ 1/z' -> +-inf;
* H -> +-inf, and of k1 = H + sqrt(H^2 - K), k2 = H - sqrt(H^2 - K) one diverges with H
  while the other -> K / (2 H) -> 0 (their product stays K);
* the unit normal -> +-e_z (S_v becomes horizontal, f V1' e_r, so n = S_u x S_v / |.| is vertical).

The sign of each divergence is that of the value at h (1 - 1e-9), just inside.
Any other non-finite value is a real error and raises
:class:`~goursat_sym.errors.NonFiniteError`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .compiled import CompiledSurface

__all__ = ["EDGE_RTOL", "at_edge", "edge_limits", "z_slope", "LIMIT_FAMILIES"]

#: V2'^2 - h V1'^2 <= EDGE_RTOL * V2'^2 counts as zero (rounding of h_max itself).
EDGE_RTOL = 1e-12

#: Families whose edge limits are known (see the module docstring).
LIMIT_FAMILIES = ("forms", "curvature", "normal")

_INSIDE = 1e-9


def at_edge(cs: CompiledSurface, vv: np.ndarray, hh: np.ndarray) -> np.ndarray:
    """True where V2'^2 - h V1'^2 vanishes to rounding (flat arrays of one length)."""
    m = cs.kernels("meridian", cs.param_values, vv, np.zeros_like(vv))
    d1 = m[:, cs.kernels.column("meridian", "V1_1")]
    d2 = m[:, cs.kernels.column("meridian", "V2_1")]
    return (hh > 0) & (d2 * d2 - hh * d1 * d1 <= EDGE_RTOL * d2 * d2)


def z_slope(V1_1: np.ndarray, V2_1: np.ndarray, dz_v: np.ndarray, hh: Any) -> np.ndarray:
    """z'(v, h) = V2' + dz_v from the ``meridian`` kernel's outputs, with its limit 0 on the edge.

    At h = h_max on the v where the minimum is, V2'^2 - h V1'^2 rounds to a tiny
    negative number as often as to zero, and the kernel's sqrt returns NaN; the
    true value is sqrt(0) = 0.  Only such rows are replaced: any other NaN stays.
    """
    dz = V2_1 + dz_v
    bad = ~np.isfinite(dz)
    if bad.any():
        hh = np.broadcast_to(hh, dz.shape)
        edge = (hh > 0) & (V2_1 * V2_1 - hh * V1_1 * V1_1 <= EDGE_RTOL * V2_1 * V2_1)
        dz = np.where(bad & edge, 0.0, dz)
    return dz


def edge_limits(family: str, rest: np.ndarray, inside: np.ndarray) -> np.ndarray:
    """The limits of ``family``'s outputs at the edge, from its rest values and its values just inside.

    ``rest`` and ``inside`` have shape (n, n_outputs) in the column order of
    :data:`goursat_sym.kernelspec.FAMILIES` (forms: E, F, G, L, M, N, W; curvature: K, H, k1, k2;
    normal: n_r, n_t, n_z in the moving frame).
    """
    out = np.array(rest, dtype=np.float64, copy=True)
    if family == "forms":
        out[:, 3] = 0.0
        out[:, 4] = 0.0
        out[:, 5] = np.copysign(np.inf, inside[:, 5])
    elif family == "curvature":
        up = inside[:, 1] >= 0
        out[:, 1] = np.where(up, np.inf, -np.inf)
        out[:, 2] = np.where(up, np.inf, 0.0)
        out[:, 3] = np.where(up, 0.0, -np.inf)
    elif family == "normal":
        out[:, 0] = 0.0
        out[:, 1] = 0.0
        out[:, 2] = np.copysign(1.0, inside[:, 2])
    else:  # pragma: no cover - guarded by LIMIT_FAMILIES
        raise ValueError(family)
    return out


def inside_h(hh: np.ndarray) -> np.ndarray:
    """h moved just inside the domain, where the kernels are finite and have the sign of the limit."""
    return hh * (1.0 - _INSIDE)
