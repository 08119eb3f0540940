"""Nearest surface points (foot points) of a cloud: a k-d tree on a mesh to start, Gauss-Newton on (u, v) to finish.

For a point y the foot point minimises |y - S(u, v)|^2 over u_range x v_range.  The seed is the nearest vertex
of a grid of the member (:class:`scipy.spatial.cKDTree`; grid lines on every fold, junction and tangency point)
or the previous foot point (the better of the two is kept).  Each Gauss-Newton step solves
[[E, F], [F, G]] (du, dv) = (S_u . d, S_v . d) (d = y - S), is clipped to the ranges and to the panel between
two folds (a crease: S_u jumps there, so a foot point may rest on a fold line) and halved while it does not
bring the point closer; a coordinate held at a bound leaves the other to a one-dimensional step.

A foot point is *free* when it lies inside the domain (then y - S is normal to the surface and the signed
distance is n . (y - S), n = S_u x S_v / |S_u x S_v|), else *held* at an end of u_range (``at_u`` -1 or +1), a
fold (``at_u`` 2) or an end of v_range (``at_v`` -1 or +1); there the distance is |y - S|, signed like
n . (y - S).  Either way d(distance)/d(variable) = -m . dS_foot/d(variable) with m the residual direction
(envelope theorem), dS_foot including the motion of the bound that holds it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ...runtime.shape import shape_of
from ...runtime.shape_gradient import Tangents, tangents

__all__ = ["Feet", "nearest", "project", "seeds"]

_MAX_ITER = 60
#: A point whose step is below this fraction of the ranges has converged (the error after it is smaller still).
STEP_TOL = 1e-12
_HALVINGS = 12
#: Grid of the k-d tree: this many nodes along u and v at least (more for large clouds), at most 256.
GRID_MIN, GRID_MAX = 48, 256


@dataclass(frozen=True)
class Feet:
    """Foot points (u, v), their tangents, distances and residual directions.

    Attributes
    ----------
    u, v : ndarray, shape (n,)
    T : Tangents
        S, S_u, S_v at the foot points.
    at_u, at_v : ndarray of int8
        0 free; -1 / +1 held at the lower / upper end; ``at_u`` 2 held on a fold (``fold`` its index).
    fold : ndarray of int64
        The fold index where ``at_u`` is 2 (else -1).
    direction : ndarray, shape (n, 3)
        m: the unit normal for a free foot point, the unit vector along y - S (signed like n . (y - S)) for a
        held one.
    distance : ndarray, shape (n,)
        The signed distance m . (y - S).
    """

    u: np.ndarray
    v: np.ndarray
    T: Tangents
    at_u: np.ndarray
    at_v: np.ndarray
    fold: np.ndarray
    direction: np.ndarray
    distance: np.ndarray


def seeds(surface: Any, h: float, y: np.ndarray, per_panel: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(u, v) of the grid vertex nearest to each point (a k-d tree on a grid of ``surface`` at h) and its distance,
    each shape (n, k): k = 1, or with ``per_panel`` one column per panel between folds (a tree on each)."""
    from scipy.spatial import cKDTree

    n = int(np.clip(2 * np.sqrt(len(y)), GRID_MIN, GRID_MAX))
    uu, vv = surface.mesh_nodes(n, n)
    verts = surface.points(uu[:, None], vv[None, :], h).reshape(len(uu), len(vv), 3)
    br = _panels(surface.compiled) if per_panel else np.array([uu[0], uu[-1]])
    cols = []
    for lo, hi in zip(br[:-1], br[1:]):
        rows = np.flatnonzero((uu >= lo) & (uu <= hi))
        dist, idx = cKDTree(verts[rows].reshape(-1, 3)).query(y)
        su = uu[rows][idx // vv.size]
        if per_panel:  # a seed on a fold starts inside its own panel (the tangents there are that panel's)
            su = np.clip(su, lo + 1e-9 * (hi - lo), hi - 1e-9 * (hi - lo))
        cols.append((su, vv[idx % vv.size], dist))
    su, sv, dist = (np.stack([c[i] for c in cols], axis=1) for i in range(3))
    return su, sv, dist


def _panels(compiled: Any) -> np.ndarray:
    a, b = compiled.u_range
    return np.array([a, *compiled.folds, b], dtype=float)


def project(compiled: Any, h: float, y: np.ndarray, u: np.ndarray, v: np.ndarray) -> Feet:
    """Foot points of the points y (n, 3) from the seeds (u, v) (module docstring).

    Each iteration works on the points still moving: a point leaves when its step is below :data:`STEP_TOL` of the
    ranges, or when no halving of it brings the point closer (it is at its minimum to rounding).
    """
    br = _panels(compiled)
    (ua, ub), (va, vb) = compiled.u_range, compiled.v_range
    Lu, Lv = ub - ua, vb - va
    u, v = np.clip(np.array(u, dtype=float), ua, ub), np.clip(np.array(v, dtype=float), va, vb)
    act = np.arange(len(u))
    for _ in range(_MAX_ITER):
        if not act.size:
            break
        T = tangents(compiled, u[act], v[act], h)
        ya, ua_, va_ = y[act], u[act], v[act]
        d = ya - T.S
        dist = np.einsum("ij,ij->i", d, d)
        E, F, G = (np.einsum("ij,ij->i", a, b) for a, b in ((T.S_u, T.S_u), (T.S_u, T.S_v), (T.S_v, T.S_v)))
        gu, gv = np.einsum("ij,ij->i", T.S_u, d), np.einsum("ij,ij->i", T.S_v, d)
        det = E * G - F * F
        du = np.clip((G * gu - F * gv) / det, -0.25 * Lu, 0.25 * Lu)
        dv = np.clip((E * gv - F * gu) / det, -0.25 * Lv, 0.25 * Lv)
        k = np.clip(np.searchsorted(br, ua_, side="right") - 1, 0, len(br) - 2)
        k = np.where((du < 0) & (ua_ == br[k]) & (k > 0), k - 1, k)  # leaving a fold backwards: the panel before
        lo, hi = br[k], br[k + 1]
        held_u = (ua_ + du < lo) | (ua_ + du > hi)
        dv = np.where(held_u, np.clip(gv / G, -0.25 * Lv, 0.25 * Lv), dv)
        held_v = (va_ + dv < va) | (va_ + dv > vb)
        du = np.where(held_v & ~held_u, np.clip(gu / E, -0.25 * Lu, 0.25 * Lu), du)
        un, vn = np.clip(ua_ + du, lo, hi), np.clip(va_ + dv, va, vb)
        moving = (np.abs(un - ua_) > STEP_TOL * Lu) | (np.abs(vn - va_) > STEP_TOL * Lv)
        step = np.ones_like(du)
        todo = moving.copy()
        better = np.zeros_like(moving)
        for _ in range(_HALVINGS):
            idx = np.flatnonzero(todo)
            if not idx.size:
                break
            un[idx] = np.clip(ua_[idx] + step[idx] * du[idx], lo[idx], hi[idx])
            vn[idx] = np.clip(va_[idx] + step[idx] * dv[idx], va, vb)
            dn = ya[idx] - compiled_points(compiled, un[idx], vn[idx], h)
            ok = np.einsum("ij,ij->i", dn, dn) <= dist[idx] * (1 + 1e-13) + 1e-300
            better[idx[ok]] = True
            todo[idx[ok]] = False
            step[idx[~ok]] *= 0.5
        u[act[better]], v[act[better]] = un[better], vn[better]
        act = act[better]
    return _feet(compiled, y, u, v, tangents(compiled, u, v, h), br)


def compiled_points(compiled: Any, u: np.ndarray, v: np.ndarray, h: float) -> np.ndarray:
    """S at the flat points (u, v)."""
    return np.asarray(shape_of(compiled).points(u, v, h)).reshape(-1, 3)


def _feet(compiled: Any, y: np.ndarray, u: np.ndarray, v: np.ndarray, T: Tangents, br: np.ndarray) -> Feet:
    (ua, ub), (va, vb) = compiled.u_range, compiled.v_range
    at_u = np.where(u <= ua, -1, np.where(u >= ub, 1, 0)).astype(np.int8)
    inner = br[1:-1]
    fold = np.full(u.shape, -1, dtype=np.int64)
    if inner.size:
        j = np.argmin(np.abs(u[:, None] - inner[None, :]), axis=1)
        on = u == inner[j]
        fold = np.where(on, j, -1)
        at_u = np.where(on, 2, at_u).astype(np.int8)
    at_v = np.where(v <= va, -1, np.where(v >= vb, 1, 0)).astype(np.int8)
    d = y - T.S
    n = np.cross(T.S_u, T.S_v)
    n /= np.linalg.norm(n, axis=1)[:, None]
    held = (at_u != 0) | (at_v != 0)
    sign = np.where(np.einsum("ij,ij->i", n, d) < 0, -1.0, 1.0)
    norm = np.linalg.norm(d, axis=1)
    along = np.where((norm > 0)[:, None], d / np.where(norm > 0, norm, 1.0)[:, None], n)
    m = np.where(held[:, None], sign[:, None] * along, n)
    return Feet(u, v, T, at_u, at_v, fold, m, np.einsum("ij,ij->i", m, d))


def nearest(surface: Any, h: float, y: np.ndarray, warm: Feet | None = None) -> Feet:
    """Foot points of y on ``surface`` (a GoursatSurface) at h.

    Projected from the nearest grid vertex of each panel between folds (the sheets of a folded shell may pass
    closer to each other than the grid's spacing, or than the start's mismatch, so the nearest vertex may lie on
    the wrong one) and from ``warm``'s foot points; the nearest result is kept.
    """
    compiled = surface.compiled
    su, sv, _ = seeds(surface, h, y, per_panel=True)
    if warm is not None and len(warm.u) == len(y):
        su, sv = np.column_stack([su, warm.u]), np.column_stack([sv, warm.v])
    n, k = su.shape
    if k == 1:
        return project(compiled, h, y, su[:, 0], sv[:, 0])
    feet = project(compiled, h, np.repeat(y, k, axis=0), su.ravel(), sv.ravel())
    return _take(feet, np.arange(n) * k + np.argmin(np.abs(feet.distance).reshape(n, k), axis=1))


def _take(f: Feet, idx: np.ndarray) -> Feet:
    T = Tangents(*(getattr(f.T, k)[idx] for k in ("S", "S_u", "S_v", "theta")))
    return Feet(f.u[idx], f.v[idx], T, *(getattr(f, k)[idx] for k in ("at_u", "at_v", "fold", "direction", "distance")))
