"""Pointwise fields: fundamental forms, curvatures, normals and fold angles.

For h > 0 the ``*`` kernels take eps(u); at h = 0 the ``*_rest`` kernels
take tau(u) = eps sign(w) and contain no sqrt(w^2), so they stay finite on
tangency lines.  Every result is checked: a non-finite value raises
:class:`~goursat_sym.errors.NonFiniteError` with the (u, v, h) where it
happened.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from ..errors import FoldError, NonFiniteError
from .budget import check_points
from .chunks import map_points
from .compiled import CompiledSurface
from .edge import LIMIT_FAMILIES, at_edge, edge_limits, inside_h
from .locate import Points, points
from .shape import shape_of
from .validate import checked, operands

__all__ = ["Curvatures", "evaluate", "evaluate_flat", "normal", "fold_angle"]

#: Placeholders for the arguments a located driver call does not read (pid, eps / tau).
_ONE = np.ones(1)
_PID0 = np.zeros(1, dtype=np.int64)


class Curvatures(NamedTuple):
    """Gaussian K, mean H and principal k1 >= k2 curvatures (arrays of one shape).

    A named tuple: ``K, H, k1, k2 = s.curvatures(u, v, h)`` and ``c.K`` both work.
    """

    K: np.ndarray
    H: np.ndarray
    k1: np.ndarray
    k2: np.ndarray


def evaluate_flat(
    cs: CompiledSurface, family: str, uu: np.ndarray, vv: np.ndarray, hh: np.ndarray, side: int | None = None
) -> np.ndarray:
    """Run ``family`` (or its rest variant where h == 0) on flat arrays.

    ``side=None``: piece, eps and tau of the interval containing u (half open);
    ``side=-1``: those of the interval just before a breakpoint u.
    """
    st = cs.structure
    if side == -1:
        pid = cs.piece_index(uu, side="left")
        k = np.clip(st.interval(uu) - 1, 0, len(st.eps) - 1)
    else:
        pid = cs.piece_index(uu)
        k = st.interval(uu)
    out = np.empty((uu.size, len(cs.kernels.outputs(family))))
    rest = hh == 0.0
    if rest.any():
        out[rest] = cs.kernels(family + "_rest", cs.param_values, uu[rest], vv[rest], st.tau[k[rest]], pid=pid[rest])
    de = ~rest
    if de.any():
        out[de] = cs.kernels(family, cs.param_values, uu[de], vv[de], hh[de], st.eps[k[de]], pid=pid[de])
    bad = np.asarray(~np.isfinite(out).all(axis=1))  # a row mask (NumPy stubs also allow a scalar)
    if bad.any():
        _edge_or_raise(cs, family, out, bad, uu, vv, hh, pid, st.eps[k], st.tau[k])
    return out


def _edge_or_raise(
    cs: CompiledSurface,
    family: str,
    out: np.ndarray,
    bad: np.ndarray,
    uu: np.ndarray,
    vv: np.ndarray,
    hh: np.ndarray,
    pid: np.ndarray,
    eps: np.ndarray,
    tau: np.ndarray,
) -> None:
    """Replace non-finite rows on the edge V2'^2 = h V1'^2 by their limits (in place); raise for any other."""
    edge = np.zeros_like(bad)
    if family in LIMIT_FAMILIES:
        edge[bad] = at_edge(cs, vv[bad], hh[bad])
    other = bad & ~edge
    if other.any():
        i = int(np.argmax(other))
        raise NonFiniteError(
            f"{family}: expected finite values, got {out[i].tolist()} at (u, v, h)=({float(uu[i])!r}, "
            f"{float(vv[i])!r}, {float(hh[i])!r}). Check the surface's domain (degenerate points) or report it."
        )
    e = np.nonzero(edge)[0]
    rest = cs.kernels(family + "_rest", cs.param_values, uu[e], vv[e], tau[e], pid=pid[e])
    inside = cs.kernels(family, cs.param_values, uu[e], vv[e], inside_h(hh[e]), eps[e], pid=pid[e])
    out[e] = edge_limits(family, rest, inside)


def evaluate(cs: CompiledSurface, family: str, u: Any, v: Any, h: Any) -> np.ndarray:
    """Kernel ``family`` on broadcast (u, v, h); shape broadcast + (n_outputs,).

    The lean path (:func:`.locate.points`: one compiled pass checks and
    locates the points, scalars stay scalars, the driver writes the outputs
    in place and reports non-finite ones) serves every call it covers; the
    general path (:func:`evaluate_flat`) the rest.  The result is a view of
    the (n_outputs,) + shape array of the driver: each output is contiguous.
    Checked against the memory budget first (:mod:`goursat_sym.runtime.budget`).
    """
    _check_budget(cs, family, u, v, h)
    p = points(cs, u, v, h)
    if p is None:
        shape, (uu, vv, hh) = checked(cs, u=u, v=v, h=h)
        if uu.size == 0:
            return np.empty(shape + (len(cs.kernels.outputs(family)),))
        out = evaluate_flat(cs, family, uu, vv, hh)
        return out.reshape(shape + (out.shape[1],))
    if p.rest:
        rows, nonfinite = cs.kernels.rows(
            family + "_rest", cs.param_values, p.u, p.v, _ONE, pid=_PID0, locator=p.locator
        )
    else:
        rows, nonfinite = cs.kernels.rows(family, cs.param_values, p.u, p.v, p.h, _ONE, pid=_PID0, locator=p.locator)
    if nonfinite:
        _lean_edges(cs, family, rows, p)
    return np.moveaxis(rows.reshape((rows.shape[0],) + p.shape), 0, -1)


def _check_budget(cs: CompiledSurface, family: str, u: Any, v: Any, h: Any) -> None:
    """MemoryBudgetError when the outputs (and a general-path copy of the inputs) exceed the budget."""
    try:
        n = math.prod(np.broadcast_shapes(np.shape(u), np.shape(v), np.shape(h)))
    except ValueError:
        return  # the checks that follow name the mismatch
    cols = len(cs.kernels.outputs(family))
    check_points(family, n, cols, copies=3 + cols)  # the general path: gathered inputs, a kernel output copy


def _lean_edges(cs: CompiledSurface, family: str, rows: np.ndarray, p: Points) -> None:
    """The lean path's non-finite rows: edge limits in place, or the general path's error."""
    out = rows.T
    bad = ~np.isfinite(out).all(axis=1)
    n = p.n
    uu, vv, hh = (np.broadcast_to(x, (n,)) for x in (p.u, p.v, p.h))
    st = cs.structure
    k = st.interval(uu)
    _edge_or_raise(cs, family, out, bad, uu, vv, hh, cs.piece_index(uu), st.eps[k], st.tau[k])


def _frame_to_xyz(n: np.ndarray, th: np.ndarray) -> np.ndarray:
    c, si = np.cos(th), np.sin(th)
    return np.stack([n[:, 0] * c - n[:, 1] * si, n[:, 0] * si + n[:, 1] * c, n[:, 2]], axis=1)


def normal(cs: CompiledSurface, u: Any, v: Any, h: Any) -> np.ndarray:
    """Unit normal S_u x S_v / |S_u x S_v| in Cartesian coordinates, shape (..., 3), in chunks of points."""
    return map_points(
        lambda uu, vv, hh: _frame_to_xyz(evaluate_flat(cs, "normal", uu, vv, hh), shape_of(cs).theta(uu, hh)),
        operands(cs, u=u, v=v, h=h),
        (3,),
        what="normal",
    )


def fold_angle(cs: CompiledSurface, i: int, v: Any, h: Any) -> np.ndarray:
    """alpha_i(v, h) in [0, pi]: the angle between the normals on both sides of fold i.

    Both one-sided normals are taken at u = u_fold,i in the same moving frame
    (theta is continuous across the fold); the side before the fold uses the
    piece and eps before it, the side after uses those after it.
    alpha = atan2(|n- x n+|, n- . n+) is accurate for every angle.
    """
    if isinstance(i, (bool, np.bool_)) or not isinstance(i, (int, np.integer)) or not 0 <= i < len(cs.folds):
        raise FoldError(
            f"fold index: expected an integer in [0, {len(cs.folds)}), got {i!r}. Use 0 for the first fold."
        )
    uf = cs.folds[int(i)]
    return map_points(lambda vv, hh: _fold_angle_flat(cs, uf, vv, hh), operands(cs, v=v, h=h), what="fold_angle")


def _fold_angle_flat(cs: CompiledSurface, uf: float, vv: np.ndarray, hh: np.ndarray) -> np.ndarray:
    uu = np.full(vv.shape, uf)
    left = evaluate_flat(cs, "normal", uu, vv, hh, side=-1)
    right = evaluate_flat(cs, "normal", uu, vv, hh)
    cr = np.linalg.norm(np.cross(left, right), axis=1)
    dot = np.einsum("ij,ij->i", left, right)
    return np.arctan2(cr, dot)
