"""Adaptive Gauss-Kronrod integrals over u x v (a grid kernel family) and over v (any integrand).

The scheme of :mod:`goursat_sym.runtime.energy` (``_bending_once``, ``_fold_once``)
made generic in what is integrated, so that the actuation force
(:mod:`goursat_sym.runtime.force`) integrates its densities exactly as the energies
integrate theirs; the energies can adopt it unchanged.

* :func:`tensor_integral`: tensor Gauss-Kronrod (7, 15) cells on the panels of
  :func:`.panels.u_breaks` / :func:`.panels.v_breaks` (broken at junctions, folds
  and zeros of w, graded toward each zero of w down to its ~sqrt(h) layer and
  toward the v ends as h -> h_max).  Per cell the Kronrod-Gauss differences in u
  and in v are the error estimates; the u (v) panels whose summed error is within
  a factor 4 of the largest are halved until the total is below rtol |Q|.  Cells
  untouched by a refinement are not re-evaluated.
* :func:`line_integral`: the same in one variable, for the fold lines.

A budget that runs out (:data:`MAX_NODES`, :data:`MAX_ITER`) returns the best value
with an :class:`~goursat_sym.errors.AccuracyWarning`; a non-finite integrand raises
:class:`~goursat_sym.errors.NonFiniteError` naming the point.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import AccuracyWarning, NonFiniteError
from .compiled import CompiledSurface
from .panels import panel_list, refine, u_breaks, v_breaks
from .quadrature import gauss_kronrod, kronrod_panels

__all__ = ["Integral", "GridIntegrand", "tensor_integral", "line_integral"]

MAX_ITER = 40
MAX_NODES = 4_000_000


@dataclass(frozen=True)
class Integral:
    """An integral value, its error estimate and the number of integrand evaluations."""

    value: float
    error: float
    nodes: int


@dataclass(frozen=True)
class GridIntegrand:
    """A density on u x v: a grid kernel family and how its output columns combine.

    Attributes
    ----------
    family : str
        A family of :data:`goursat_sym.kernelspec.GRID_FAMILIES` (its ``<family>_grid`` driver).
    density : callable
        ``density(out)`` for the driver's (n, n_outputs) output returns the (n,) density.
    what : str
        The quantity's name, for messages (e.g. ``"bending force density"``).
    """

    family: str
    density: Callable[[np.ndarray], np.ndarray]
    what: str


def _nodes(p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Kronrod nodes and Kronrod / Gauss weights (P, 15) of the panels p (P, 2); panels need not be contiguous."""
    x, wk, wg = gauss_kronrod()
    hw = 0.5 * (p[:, 1:2] - p[:, 0:1])
    return 0.5 * (p[:, 0:1] + p[:, 1:2]) + hw * x[None, :], hw * wk[None, :], hw * wg[None, :]


def _cells(s: CompiledSurface, h: float, up: np.ndarray, vp: np.ndarray, f: GridIntegrand):
    """Kronrod value and u / v error estimates of the cells up x vp, and the number of nodes."""
    if len(up) == 0 or len(vp) == 0:
        z = np.zeros((len(up), len(vp)))
        return z, z, z, 0
    un, uk, ug = _nodes(up)
    vn, vk, vg = _nodes(vp)
    uf, vf = un.ravel(), vn.ravel()
    out = s.kernels.grid(f.family, s.param_values, s.piece_index(uf), uf, vf, h, s.structure.eps_at(uf))
    dens = f.density(out)
    bad = ~np.isfinite(dens)
    if bad.any():
        i = int(np.argmax(bad))
        raise NonFiniteError(
            f"{f.what}: expected finite values, got {float(dens[i])!r} at (u, v, h)=({float(uf[i // vf.size])!r}, "
            f"{float(vf[i % vf.size])!r}, {float(h)!r}). Keep h below h_max and the domain away from degenerate points."
        )
    F = dens.reshape(un.shape[0], un.shape[1], vn.shape[0], vn.shape[1])
    QKK = np.einsum("pa,pavb,vb->pv", uk, F, vk)
    eu = np.abs(QKK - np.einsum("pa,pavb,vb->pv", ug, F, vk))
    ev = np.abs(QKK - np.einsum("pa,pavb,vb->pv", uk, F, vg))
    return QKK, eu, ev, F.size


def tensor_integral(s: CompiledSurface, h: float, f: GridIntegrand, rtol: float) -> Integral:
    """int int density du dv over u_range x v_range at deformation h > 0, to rtol (see the module docstring)."""
    ub, vb = u_breaks(s, h), v_breaks(s, h)
    cache: dict[tuple[tuple[float, float], tuple[float, float]], tuple[float, float, float]] = {}
    seen_u: set[tuple[float, float]] = set()
    seen_v: set[tuple[float, float]] = set()
    nodes, Q, err = 0, 0.0, math.inf
    for _ in range(MAX_ITER):
        up, vp = panel_list(ub), panel_list(vb)
        new_u = [p for p in up if p not in seen_u]
        new_v = [q for q in vp if q not in seen_v]
        old_u = [p for p in up if p in seen_u]
        for us, vs in ((new_u, vp), (old_u, new_v)):
            q, eu, ev, n = _cells(s, h, np.array(us).reshape(-1, 2), np.array(vs).reshape(-1, 2), f)
            nodes += n
            for i, pu in enumerate(us):
                for j, pv in enumerate(vs):
                    cache[(pu, pv)] = (q[i, j], eu[i, j], ev[i, j])
        seen_u.update(new_u)
        seen_v.update(new_v)
        cells = np.array([[cache[(pu, pv)] for pv in vp] for pu in up])  # (Pu, Pv, 3)
        Q = float(cells[..., 0].sum())
        err = float(cells[..., 1].sum() + cells[..., 2].sum())
        if err <= rtol * abs(Q) or Q == 0.0:
            return Integral(Q, err, nodes)
        if nodes > MAX_NODES:
            break
        ind_u, ind_v = cells[..., 1].sum(axis=1), cells[..., 2].sum(axis=0)
        thr = 0.25 * max(ind_u.max(), ind_v.max())
        ub, vb = refine(ub, ind_u >= thr), refine(vb, ind_v >= thr)
    _not_reached(f.what, h, rtol, Q, err, nodes)
    return Integral(Q, err, nodes)


def line_integral(func: Callable[[np.ndarray], np.ndarray], breaks: np.ndarray, rtol: float, what: str,
                  h: float) -> Integral:
    """int func over the panels ``breaks`` (1-D adaptive Gauss-Kronrod (7, 15)); ``what``, ``h`` for messages."""
    nodes, Q, err = 0, 0.0, math.inf
    for _ in range(MAX_ITER):
        xn, wk, wg = kronrod_panels(breaks)
        y = func(xn.ravel()).reshape(xn.shape)
        bad = ~np.isfinite(y)
        if bad.any():
            i = np.unravel_index(int(np.argmax(bad)), y.shape)
            raise NonFiniteError(f"{what}: expected finite values, got {float(y[i])!r} at v={float(xn[i])!r}, "
                                 f"h={h!r}. Keep h below h_max.")
        nodes += y.size
        qk = np.sum(wk * y, axis=1)
        e = np.abs(qk - np.sum(wg * y, axis=1))
        Q, err = float(qk.sum()), float(e.sum())
        if err <= rtol * abs(Q) or Q == 0.0:
            return Integral(Q, err, nodes)
        breaks = refine(breaks, e >= 0.25 * e.max())
    _not_reached(what, h, rtol, Q, err, nodes)
    return Integral(Q, err, nodes)


def _not_reached(what: str, h: float, rtol: float, Q: float, err: float, nodes: int) -> None:
    rel = err / abs(Q) if Q else math.inf
    warnings.warn(
        f"{what} at h={h!r}: rtol={rtol!r} not reached within {nodes} integrand evaluations (error estimate "
        f"{err:.3g} for value {Q:.6g}, {rel:.1e} relative): the estimate stops decreasing at the rounding floor "
        f"of the integrand. Loosen rtol to {min(max(2 * rel, 1e-14), 1e-1):.0e} or more.",
        AccuracyWarning,
        stacklevel=4,
    )

