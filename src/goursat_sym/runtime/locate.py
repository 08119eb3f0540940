"""The lean path of pointwise evaluation: check and locate every point in one compiled pass.

:func:`points` turns the user's (u, v, h) into what a driver takes: flat
arrays, or length-1 arrays for scalars (never broadcast copies), the tables
from which the driver finds each point's piece and panel sign (eps for
h > 0, tau at h = 0) block by block or point by point (no array of them is made: at 10^6
points two fresh 8 MB arrays cost ~5-8 ns per point in page faults and
memory traffic, more than the rest of the call), and whether the rest
kernels apply.  One read-only loop (:func:`_scan`) checks finiteness, the
ranges and 0 <= h <= h_max; only when it
reports a problem do the NumPy checks of :mod:`.validate` run again to name
the offending value (so the messages are those of the general path).
Inputs it does not cover (broadcasting that needs copies, values within
rounding outside a range, arrays of h mixing 0 and h > 0) return None:
the caller takes the general path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import interpreted
from .blocks import PAD
from .compiled import CompiledSurface
from .jitcache import njit
from .validate import check_h, check_u, check_v, real_dtype

__all__ = ["Points", "points", "locator"]

_BAD, _CLIP, _REST, _DEFORMED = 1, 2, 4, 8


@njit(cache=True, nogil=True, error_model="numpy")
def _scan(u, v, h, u_lo, u_hi, v_lo, v_hi, u_tol, v_tol, h_max):
    """The status bits of the inputs (reads only, branch-free: the loops vectorise).

    Bits: 1 a value outside its range by more than the tolerance, not finite,
    or h < 0 or h > h_max; 2 a u or v outside its range within the
    tolerance; 4 some h == 0; 8 some h > 0.
    """
    far = False
    near = False
    for i in range(u.shape[0]):
        x = u[i]
        far |= not ((x >= u_lo - u_tol) & (x <= u_hi + u_tol))
        near |= (x < u_lo) | (x > u_hi)
    for i in range(v.shape[0]):
        y = v[i]
        far |= not ((y >= v_lo - v_tol) & (y <= v_hi + v_tol))
        near |= (y < v_lo) | (y > v_hi)
    zero = False
    pos = False
    for i in range(h.shape[0]):
        z = h[i]
        far |= not ((z >= 0.0) & (z <= h_max))
        zero |= z == 0.0
        pos |= z != 0.0
    return far * _BAD | near * _CLIP | zero * _REST | pos * _DEFORMED


def _padded(x: Any) -> np.ndarray | None:
    a = np.asarray(x, dtype=np.float64).reshape(-1)
    if a.size > PAD:
        return None
    return np.concatenate([a, np.full(PAD - a.size, np.inf)])


def locator(junctions: Any, breaks: Any, signs: Any) -> tuple[np.ndarray, np.ndarray] | None:
    """The tables of :func:`goursat_sym.runtime.blocks.locate_block`; None if a table is too long or a sign not +-1."""
    J, B = _padded(junctions), _padded(breaks)
    sg = np.asarray(signs, dtype=np.float64).reshape(-1)
    if J is None or B is None or sg.size == 0 or sg.size > PAD or not np.all(np.abs(sg) == 1.0):
        return None
    flips = np.zeros(PAD, dtype=np.int64)
    flips[1 : sg.size] = sg[1:] != sg[:-1]
    return np.concatenate([J, B, sg[:1]]), flips


@dataclass(frozen=True)
class Points:
    """Flat inputs of a driver call (arrays of length n or 1), the location tables, rest or deformed."""

    shape: tuple[int, ...]
    u: np.ndarray
    v: np.ndarray
    h: np.ndarray
    locator: tuple[np.ndarray, np.ndarray]
    rest: bool

    @property
    def n(self) -> int:
        return math.prod(self.shape)


def _flat(x: np.ndarray, shape: tuple[int, ...]) -> np.ndarray | None:
    """x as a flat contiguous array of the full shape or of length 1; None if that needs a copy."""
    if x.size == 1:
        return x.reshape(1)
    if x.shape != shape:
        return None
    return x.reshape(-1) if x.flags.c_contiguous else None


def _tol(a: float, b: float) -> float:
    return 1e-12 * max(1.0, abs(a), abs(b))


def points(cs: CompiledSurface, u: Any, v: Any, h: Any) -> Points | None:
    """The driver inputs for (u, v, h) on ``s``, or None for the general path; typed errors for bad input."""
    reals = [r for x in (u, v, h) if (r := real_dtype(x)) is not None]
    if len(reals) < 3:
        return None  # not real numbers (complex, str, None, bool, ...): the general path raises the typed error
    arrs = [r.astype(np.float64, copy=False) for r in reals]
    if min(a.size for a in arrs) == 0:
        return None  # empty: the general path returns an empty result
    try:
        shape = np.broadcast_shapes(*(a.shape for a in arrs))
    except ValueError:
        return None
    flat = [f for a in arrs if (f := _flat(a, shape)) is not None]
    if len(flat) < 3:
        return None
    fu, fv, fh = flat
    st_ = cs.structure
    rest_first = fh.shape[0] == 1 and fh[0] == 0.0
    loc = locator(cs.junctions, st_.breaks, st_.tau if rest_first else st_.eps)
    if loc is None:
        return None
    (ua, ub), (va, vb) = cs.u_range, cs.v_range
    hm = cs.h_max if math.isfinite(cs.h_max) else np.inf
    work = 4 * (fu.shape[0] + fv.shape[0] + fh.shape[0])  # a few comparisons per value
    status = interpreted.call(_scan, work, fu, fv, fh, ua, ub, va, vb, _tol(ua, ub), _tol(va, vb), hm)
    if status & _BAD:
        check_u(cs, u), check_v(cs, v), check_h(cs, h)  # raise with the general path's message
        return None
    if status & _CLIP or (status & _REST and status & _DEFORMED):
        return None
    rest = bool(status & _REST)
    if rest and not rest_first:
        return None
    return Points(shape, fu, fv, fh, loc, rest)
