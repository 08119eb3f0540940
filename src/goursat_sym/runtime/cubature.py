"""Adaptive tensor Gauss-Kronrod (7, 15) cubature on the cells of a rectangle.

A cell is a rectangle [ua, ub] x [va, vb] with the tensor Kronrod value
K x K of the integrand on it and one error estimate per direction,
|G x K - K x K| (u) and |K x G - K x K| (v): QUADPACK's Kronrod-Gauss
difference, unscaled, of the integrand integrated over the other direction.
It estimates the error of the Gauss rule, so it overstates the error of the
Kronrod value returned, except at the float64 floor of the density (the
measurements and the sharper estimates rejected: ``docs/design-notes.md``).

Refinement, "greedy to target": the 2 n directional estimates of the n cells
are sorted and the largest are marked until the unmarked ones sum to at most
``GAMMA`` times the target; each cell is halved in every direction marked
(two or four children).  Cells are split on their own, not as whole rows or
columns of a tensor mesh, so a point feature (the conical kink of the density
at an umbilic) costs a few cells, and a line feature (the layer along a zero
of w, the v ends near h_max) is refined only along the stretch where its
error is.  One pass marks as much as the target needs, so few passes
suffice.

Only new cells are evaluated, with few calls of the integrand: their u and v
intervals get ids, the u intervals that need the same set of v intervals form
a block, and each block is one call on the tensor grid of its nodes (the
kernels' grid drivers do the u-only work once per u node).

The bookkeeping of a pass (marking, halving, ids, blocks, storing the
cells) runs in two tiers with the same results bit for bit: NumPy (the
functions here) for the first :data:`HOT_PASSES` passes of a process, then
:mod:`.cubature_cells`, compiled: a pass of a few hundred cells is one call
of ~10 us and a block one of ~2 us, where NumPy makes some fifty calls on
small arrays (the bending energy at rtol 1e-10: 12.6 -> 3.9 ns per node of
bookkeeping, next to a 23 ns kernel).  Numba compiles the two functions in
2-4 s of CPU, once per machine, and loads them from its cache in ~20-40 ms,
so a process that computes a few energies never waits for them
(``docs/design-notes.md``, "Two tiers of bookkeeping").
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from . import cubature_cells
from .quadrature import gauss_kronrod

__all__ = [
    "Cells",
    "Adaptive",
    "adapt",
    "adapt_many",
    "evaluate",
    "evaluate_tensor",
    "mark",
    "split",
    "GAMMA",
    "HOT_PASSES",
]

#: A pass marks estimates until the unmarked ones sum to at most GAMMA * target (smaller values cost more nodes).
GAMMA = 0.5
#: Integrand values per cell (15 x 15 Kronrod nodes).
NODES_PER_CELL = 225
#: Refinement passes a process runs with the NumPy bookkeeping before the compiled one (:mod:`.cubature_cells`)
#: takes over (for the rest of the process, tensor meshes included): enough that a process computing a few energies
#: never compiles it, few enough that a sweep or a benchmark runs compiled after its first energies.
HOT_PASSES = 64
_passes = [0]  # refinement passes run by this process

_X, _WK, _WG = gauss_kronrod()
#: Rows: the Kronrod weights and the Kronrod - Gauss weights (on [-1, 1]).
_W = np.stack([_WK, _WK - _WG])

#: ``fn(u, v)``: the integrand on the tensor grid u x v, len(u) * len(v) values in C order (index i * len(v) + j).
Integrand = Callable[[np.ndarray, np.ndarray], np.ndarray]


@dataclass
class Cells:
    """n cells: ``box`` (n, 4) = ua, ub, va, vb; Kronrod values ``q``; estimates ``eu``, ``ev`` (all (n,), or
    (n, m) for an integrand of m components, :func:`adapt_many`)."""

    box: np.ndarray
    q: np.ndarray
    eu: np.ndarray
    ev: np.ndarray

    def __len__(self) -> int:
        return len(self.q)

    def select(self, keep: np.ndarray) -> Cells:
        return Cells(self.box[keep], self.q[keep], self.eu[keep], self.ev[keep])

    def join(self, other: Cells) -> Cells:
        return Cells(
            *(
                np.concatenate([a, b])
                for a, b in ((self.box, other.box), (self.q, other.q), (self.eu, other.eu), (self.ev, other.ev))
            )
        )


def _nodes(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Kronrod nodes (len(a), 15) of the intervals [a, b]."""
    return (0.5 * (a + b))[:, None] + (0.5 * (b - a))[:, None] * _X[None, :]


def _ids(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Distinct intervals [lo, hi], sorted: their ends, and the index of each input interval among them."""
    key = lo + 1j * hi
    order = np.argsort(key)
    sk = key[order]
    first = np.empty(sk.size, dtype=bool)
    first[0] = True
    np.not_equal(sk[1:], sk[:-1], out=first[1:])
    inv = np.empty(sk.size, dtype=np.int64)
    inv[order] = np.cumsum(first) - 1
    return sk.real[first], sk.imag[first], inv


def _blocks(need: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """Rows of the boolean matrix ``need`` grouped by equal pattern: (row ids, column ids) per group."""
    out = []
    left = np.ones(len(need), dtype=bool)
    while left.any():
        pattern = need[int(np.argmax(left))]
        rows = left & (need == pattern).all(axis=1)
        out.append((np.nonzero(rows)[0], np.nonzero(pattern)[0]))
        left &= ~rows
    return out


def _block(fn: Integrand, ua: np.ndarray, ub: np.ndarray, va: np.ndarray, vb: np.ndarray) -> Cells:
    """The tensor block of cells [ua, ub] x [va, vb] (u-major), from one call of ``fn`` on its nodes."""
    nu, nv = len(ua), len(va)
    f = np.asarray(fn(_nodes(ua, ub).reshape(-1), _nodes(va, vb).reshape(-1)), dtype=np.float64)
    s = np.multiply.outer(0.5 * (ub - ua), 0.5 * (vb - va))
    box = np.empty((nu, nv, 4))
    box[:, :, 0], box[:, :, 1] = ua[:, None], ub[:, None]
    box[:, :, 2], box[:, :, 3] = va[None, :], vb[None, :]
    cols = [f] if f.ndim == 1 else [np.ascontiguousarray(f[:, k]) for k in range(f.shape[1])]
    parts = []
    for g in cols:
        # Contract the v nodes of each cell (the last axis), then its u nodes: t[i, k, j, l] = (W[k] x W[l]) . f.
        t = np.matmul(_W, (g.reshape(-1, 15) @ _W.T).reshape(nu, 15, 2 * nv)).reshape(nu, 2, nv, 2)
        parts.append(
            (
                (s * t[:, 0, :, 0]).reshape(-1),
                np.abs(s * t[:, 1, :, 0]).reshape(-1),
                np.abs(s * t[:, 0, :, 1]).reshape(-1),
            )
        )
    if f.ndim == 1:
        return Cells(box.reshape(-1, 4), *parts[0])
    return Cells(box.reshape(-1, 4), *(np.stack([p[j] for p in parts], axis=1) for j in range(3)))


def evaluate_tensor(fn: Integrand, ub: np.ndarray, vb: np.ndarray) -> tuple[Cells, int]:
    """The cells of the tensor mesh with breakpoints ``ub`` x ``vb`` (one call), and the integrand values used."""
    if _hot():
        ua, ub, va, vb = (np.ascontiguousarray(x, dtype=np.float64) for x in (ub[:-1], ub[1:], vb[:-1], vb[1:]))
        plan = (np.array([0, len(ua)]), np.array([0, len(va)]), ua, ub, va, vb, _nodes(ua, ub).reshape(-1))
        arrays, flat = _store(fn, (*plan, _nodes(va, vb).reshape(-1)), 0, None)
        cells = _cells(arrays, flat)
    else:
        cells = _block(fn, ub[:-1], ub[1:], vb[:-1], vb[1:])
    return cells, NODES_PER_CELL * len(cells)


def evaluate(fn: Integrand, box: np.ndarray) -> tuple[Cells, int]:
    """The cells ``box`` (n, 4), evaluated in blocks (returned in block order), and the integrand values used."""
    ua, ub, iu = _ids(box[:, 0], box[:, 1])
    va, vb, iv = _ids(box[:, 2], box[:, 3])
    need = np.zeros((len(ua), len(va)), dtype=bool)
    need[iu, iv] = True
    parts = [_block(fn, ua[ui], ub[ui], va[vi], vb[vi]) for ui, vi in _blocks(need)]
    cells = parts[0]
    for p in parts[1:]:
        cells = cells.join(p)
    return cells, NODES_PER_CELL * len(cells)


def mark(cells: Cells, target: float, most: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Directions to halve (u mask, v mask): the largest estimates until the rest sums to <= ``target``.

    At most ``most`` estimates are marked (each adds at most two cells).
    """
    e = np.concatenate([cells.eu, cells.ev])
    order = np.argsort(e)[::-1]
    rest = e.sum() - np.cumsum(e[order])
    k = min(int(np.searchsorted(-rest, -target)) + 1, e.size)
    if most is not None:
        k = max(1, min(k, most))
    marked = np.zeros(e.size, dtype=bool)
    marked[order[:k]] = True
    return marked[: len(cells)], marked[len(cells) :]


def split(box: np.ndarray, mu: np.ndarray, mv: np.ndarray) -> np.ndarray:
    """Children (m, 4) of the cells ``box``: halved in u where ``mu``, in v where ``mv`` (four where both)."""
    b = box[mu | mv]
    su, sv = mu[mu | mv], mv[mu | mv]
    um, vm = 0.5 * (b[:, 0] + b[:, 1]), 0.5 * (b[:, 2] + b[:, 3])
    lo_u, hi_u = np.where(su, um, b[:, 1]), np.where(su, um, b[:, 0])
    lo_v, hi_v = np.where(sv, vm, b[:, 3]), np.where(sv, vm, b[:, 2])
    kids = [
        np.stack([b[:, 0], lo_u, b[:, 2], lo_v], 1),
        np.stack([hi_u, b[:, 1], b[:, 2], lo_v], 1)[su],
        np.stack([b[:, 0], lo_u, hi_v, b[:, 3]], 1)[sv],
        np.stack([hi_u, b[:, 1], hi_v, b[:, 3]], 1)[su & sv],
    ]
    return np.concatenate(kids)


def _hot() -> bool:
    """Whether this process runs the compiled bookkeeping (after :data:`HOT_PASSES` passes)."""
    return _passes[0] >= HOT_PASSES


def _refined(
    fn: Integrand, cells: Cells, eu: np.ndarray, ev: np.ndarray, target: float, most: int
) -> tuple[Cells, int]:
    """One pass: ``cells`` with the cells marked by the estimates ``eu``, ``ev`` (:func:`mark`) replaced by their
    children (:func:`split`, :func:`evaluate`), after the unmarked ones; and the integrand values used."""
    hot = _hot()
    _passes[0] += 1
    if not hot:
        mu, mv = mark(Cells(cells.box, cells.q, eu, ev), target, most=most)
        kids, n = evaluate(fn, split(cells.box, mu, mv))
        return cells.select(~(mu | mv)).join(kids), n
    n = len(cells)
    arrays = [np.ascontiguousarray(cells.box, dtype=np.float64)]
    arrays += [np.ascontiguousarray(a, dtype=np.float64).reshape(n, -1) for a in (cells.q, cells.eu, cells.ev)]
    e = np.concatenate([eu, ev])
    *new, kept, ro, co, ua, ub, va, vb, un, vn = cubature_cells.refine(
        *arrays, e, np.argsort(e), float(e.sum()), float(target), int(most)
    )
    out, _ = _store(fn, (ro, co, ua, ub, va, vb, un, vn), kept, tuple(new))
    return _cells(out, cells.q.ndim == 1), NODES_PER_CELL * (len(out[0]) - kept)


def _store(
    fn: Integrand, plan: tuple[np.ndarray, ...], start: int, arrays: tuple[np.ndarray, ...] | None
) -> tuple[tuple[np.ndarray, ...], bool]:
    """The compiled tier's :func:`_block`: the blocks of ``plan`` (:func:`.cubature_cells.refine`), one call of
    ``fn`` each, stored into ``arrays`` (box, q, eu, ev; (n, m)) from row ``start``.

    ``arrays=None``: arrays for exactly these cells, made after the first call
    (m from its shape).  Returns the arrays and whether ``fn`` returned 1-D
    values.
    """
    ro, co, ua, ub, va, vb, un, vn = plan
    r, c = ro.tolist(), co.tolist()
    at, flat = start, True
    for b in range(len(r) - 1):
        u0, u1, v0, v1 = r[b], r[b + 1], c[b], c[b + 1]
        f = np.asarray(fn(un[15 * u0 : 15 * u1], vn[15 * v0 : 15 * v1]), dtype=np.float64)
        if arrays is None:
            n = sum((r[i + 1] - r[i]) * (c[i + 1] - c[i]) for i in range(len(r) - 1))
            m = 1 if f.ndim == 1 else f.shape[1]
            arrays = (np.empty((n, 4)), np.empty((n, m)), np.empty((n, m)), np.empty((n, m)))
        nu, nv, flat = u1 - u0, v1 - v0, f.ndim == 1
        for k, g in enumerate([f] if flat else [np.ascontiguousarray(f[:, k]) for k in range(f.shape[1])]):
            t = np.matmul(_W, (g.reshape(-1, 15) @ _W.T).reshape(nu, 15, 2 * nv))  # as in _block
            cubature_cells.put(t, ua[u0:u1], ub[u0:u1], va[v0:v1], vb[v0:v1], at, k, *arrays)
        at += nu * nv
    assert arrays is not None  # a plan has at least one block
    return arrays, flat


def _cells(arrays: tuple[np.ndarray, ...], flat: bool) -> Cells:
    """:class:`Cells` of the arrays box, q, eu, ev ((n, m); ``flat``: their only column, shape (n,))."""
    box, q, eu, ev = arrays
    return Cells(box, q[:, 0], eu[:, 0], ev[:, 0]) if flat else Cells(box, q, eu, ev)


@dataclass
class Adaptive:
    """Result of :func:`adapt`: the cells, the integrand values used, the value, the estimate, and the outcome.

    ``status`` is ``"ok"`` (estimate <= rtol |value|, or value 0), ``"budget"``
    (``max_nodes`` reached first) or ``"passes"`` (``max_passes`` reached).
    """

    cells: Cells
    nodes: int
    value: float
    error: float
    status: str


def adapt(
    fn: Integrand, ub: np.ndarray, vb: np.ndarray, rtol: float, max_nodes: int, max_passes: int, atol: float = 0.0
) -> Adaptive:
    """Integrate ``fn`` over [ub[0], ub[-1]] x [vb[0], vb[-1]] from the tensor mesh ``ub`` x ``vb`` to ``rtol``.

    Each pass marks (:func:`mark`, target ``GAMMA max(rtol |Q|, atol)``), splits and
    evaluates the new cells; a pass never takes the count of integrand
    values past ``max_nodes``.  ``atol`` serves integrals that may be ~0 (one
    component of a gradient: the tolerance is then relative to the largest).

    Examples
    --------
    >>> f = lambda u, v: np.multiply.outer(np.sqrt(u), np.cos(v)).reshape(-1)
    >>> r = adapt(f, np.array([0.0, 1.0]), np.array([0.0, 1.0]), 1e-12, 10**6, 40)
    >>> r.status, bool(abs(r.value - 2 / 3 * np.sin(1.0)) < 1e-12)
    ('ok', True)
    """
    cells, nodes = evaluate_tensor(fn, ub, vb)
    for _ in range(max_passes):
        value, error = float(cells.q.sum()), float(cells.eu.sum() + cells.ev.sum())
        if error <= max(rtol * abs(value), atol) or value == 0.0:
            return Adaptive(cells, nodes, value, error, "ok")
        room = (max_nodes - nodes) // (2 * NODES_PER_CELL)
        if room < 1:
            return Adaptive(cells, nodes, value, error, "budget")
        cells, n = _refined(fn, cells, cells.eu, cells.ev, GAMMA * max(rtol * abs(value), atol), room)
        nodes += n
    value, error = float(cells.q.sum()), float(cells.eu.sum() + cells.ev.sum())
    ok = error <= max(rtol * abs(value), atol) or value == 0.0
    return Adaptive(cells, nodes, value, error, "ok" if ok else "passes")


#: In :func:`adapt_many` every component is held to rtol times the larger of its own size and FLOOR times the
#: largest component's (the components of a gradient: a ~0 derivative must not exhaust the budget).
FLOOR = 0.5


def adapt_many(
    fn: Integrand, ub: np.ndarray, vb: np.ndarray, rtol: float, max_nodes: int, max_passes: int
) -> tuple[Adaptive, np.ndarray, np.ndarray]:
    """:func:`adapt` for an integrand of m components (``fn`` returns shape (n_nodes, m)) on one shared mesh.

    Component k is held to tol_k = rtol max(|Q_k|, FLOOR max_j |Q_j|).  A cell's
    estimate per direction is the sum over components of e_k / tol_k, so
    marking until the rest of those sums is below ``GAMMA`` brings every
    component below its tolerance at once; each node is evaluated once for all
    components.  Returns the result (``value``, ``error`` of the normalised
    sum: done when <= 1) and the values and error estimates per component
    (shape (m,)).

    >>> f = lambda u, v: np.stack([np.multiply.outer(np.sqrt(u), np.cos(v)).reshape(-1),
    ...                            np.multiply.outer(u, v * v).reshape(-1)], axis=1)
    >>> r, q, e = adapt_many(f, np.array([0.0, 1.0]), np.array([0.0, 1.0]), 1e-12, 10**6, 40)
    >>> r.status, bool(abs(q[0] - 2 / 3 * np.sin(1.0)) < 1e-12), bool(abs(q[1] - 1 / 6) < 1e-15)
    ('ok', True, True)
    """
    cells, nodes = evaluate_tensor(fn, ub, vb)

    def totals(c: Cells) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        q = c.q.sum(axis=0)
        tol = rtol * np.maximum(np.abs(q), FLOOR * np.abs(q).max())
        return q, c.eu.sum(axis=0) + c.ev.sum(axis=0), np.where(tol > 0, tol, np.inf)

    status = "passes"
    for _ in range(max_passes):
        q, err, tol = totals(cells)
        if np.all(err <= tol) or not np.any(q):
            status = "ok"
            break
        room = (max_nodes - nodes) // (2 * NODES_PER_CELL)
        if room < 1:
            status = "budget"
            break
        cells, n = _refined(fn, cells, (cells.eu / tol).sum(axis=1), (cells.ev / tol).sum(axis=1), GAMMA, room)
        nodes += n
    else:
        q, err, tol = totals(cells)
        status = "ok" if np.all(err <= tol) else "passes"
    worst = float(np.max(err / tol)) if np.any(q) else 0.0
    return Adaptive(cells, nodes, worst, worst, status), q, err
