"""The cell bookkeeping of a refinement pass of :mod:`.cubature`, compiled: two Numba functions.

A pass marks the largest directional estimates, halves the marked cells,
gives the children's u and v intervals ids, groups the u intervals that need
the same v intervals into blocks and stores each block's cells.  On the few
hundred cells of an energy each of these steps is a handful of NumPy calls
on small arrays, and together they cost as much as a third of the kernel;
here the pass is one call (:func:`refine`) and each block one more
(:func:`put`).

The results are those of the NumPy functions of :mod:`.cubature` bit for
bit: the elementwise arithmetic (midpoints, nodes ``m + r x``, cell scales)
is done in the same order (Numba emits no fused multiply-add without
``fastmath``), orders and selections are exact, and the floating-point
reductions whose rounding is NumPy's or BLAS's (the sums and the sort of
the estimates, the Kronrod contraction of the values) stay in NumPy.
"""

from __future__ import annotations

import numpy as np

from .jitcache import njit
from .quadrature import gauss_kronrod

__all__ = ["NODES", "refine", "put"]

#: Kronrod nodes per interval.
NODES = 15
_X = np.ascontiguousarray(gauss_kronrod()[0])

_OPTS = {"cache": True, "nogil": True, "error_model": "numpy"}


@njit(**_OPTS)
def refine(box, q, eu, ev, e, order, total, target, most):
    """One pass on the cells ``box`` (n, 4) with values ``q``, ``eu``, ``ev`` (n, m) by the estimates ``e``.

    ``e`` = (eu, ev) estimates (2 n), ``order`` = NumPy's ``argsort(e)``,
    ``total`` = NumPy's ``e.sum()``.  As :func:`.cubature.mark`: the
    estimates from the largest are marked while the rest ``total - cumsum``
    is above ``target`` (NumPy's ``searchsorted`` on the sorted ``-rest``,
    NaN last), at most ``most`` (at least 1).  As :func:`.cubature.split`
    and :func:`.cubature.evaluate`: the children's distinct u and v
    intervals, sorted; the u intervals that need the same v intervals form a
    block, in the order of their first u interval, u and v intervals
    ascending within it.

    Returns the new arrays box, q, eu, ev (the unmarked cells in order, then
    room for the children), the count of unmarked cells, and the layout of
    the blocks: ``ro``, ``co`` (block b has the u intervals ``ro[b]:ro[b+1]``
    and the v intervals ``co[b]:co[b+1]`` of the flat lists), the lists'
    ends ``ua``, ``ub``, ``va``, ``vb`` and their Kronrod nodes ``un``,
    ``vn`` (NODES per interval, formed as NumPy forms them).
    """
    n, m = box.shape[0], q.shape[1]
    # --- mark: the k largest estimates
    n2 = e.shape[0]
    k = n2
    c = 0.0
    for i in range(n2):
        x = e[order[n2 - 1 - i]]
        c = x if i == 0 else c + x
        a, b = -(total - c), -target
        if not (a < b or (b != b and a == a)):  # NumPy's float order: NaN sorts last
            k = i + 1
            break
    if most >= 0:
        k = max(1, min(k, most))
    marked = np.zeros(n2, dtype=np.bool_)
    for i in range(k):
        marked[order[n2 - 1 - i]] = True
    # --- halve: two u and two v intervals per marked cell (the cell's own twice where it is not halved)
    nsel = 0
    for i in range(n):
        nsel += marked[i] or marked[n + i]
    lo = np.empty((2, 2 * nsel))  # rows: u, v
    hi = np.empty((2, 2 * nsel))
    p = 0
    for i in range(n):
        if not (marked[i] or marked[n + i]):
            continue
        for d in range(2):
            a, b = box[i, 2 * d], box[i, 2 * d + 1]
            mid = 0.5 * (a + b)
            half = marked[d * n + i]
            lo[d, p], hi[d, p] = a, mid if half else b
            lo[d, nsel + p], hi[d, nsel + p] = mid if half else a, b
        p += 1
    # --- ids: distinct intervals per direction, sorted by (lo, hi) (a bottom-up merge sort)
    cnt = 2 * nsel
    inv = np.empty((2, cnt), dtype=np.int64)
    ends = np.empty((2, 2, cnt))  # direction, lo / hi, id
    nids = np.zeros(2, dtype=np.int64)
    for d in range(2):
        s0 = np.arange(cnt)
        s1 = np.empty(cnt, dtype=np.int64)
        w = 1
        while w < cnt:
            for st in range(0, cnt, 2 * w):
                mid_, en = min(st + w, cnt), min(st + 2 * w, cnt)
                i, j = st, mid_
                for t in range(st, en):
                    take_i = i < mid_
                    if take_i and j < en:
                        x, y = s0[i], s0[j]
                        take_i = not (lo[d, y] < lo[d, x] or (lo[d, y] == lo[d, x] and hi[d, y] < hi[d, x]))
                    if take_i:
                        s1[t] = s0[i]
                        i += 1
                    else:
                        s1[t] = s0[j]
                        j += 1
            s0, s1 = s1, s0
            w *= 2
        g = -1
        for t in range(cnt):
            i = s0[t]
            if g < 0 or lo[d, i] != ends[d, 0, g] or hi[d, i] != ends[d, 1, g]:
                g += 1
                ends[d, 0, g], ends[d, 1, g] = lo[d, i], hi[d, i]
            inv[d, i] = g
        nids[d] = g + 1
    nu, nv = nids[0], nids[1]
    # --- blocks: the u intervals grouped by the set of v intervals they need
    need = np.zeros((nu, nv), dtype=np.bool_)
    for p in range(nsel):
        for a in (p, nsel + p):
            for b in (p, nsel + p):
                need[inv[0, a], inv[1, b]] = True
    sig = np.empty(nu, dtype=np.int64)
    for i in range(nu):
        h = 0
        for j in range(nv):
            if need[i, j]:
                h = h * 1000003 + j + 1  # wraps: only a filter before the exact comparison
        sig[i] = h
    group = np.empty(nu, dtype=np.int64)
    rep = np.empty(nu, dtype=np.int64)
    ng = 0
    for i in range(nu):
        group[i] = -1
        for g in range(ng):
            r = rep[g]
            if sig[r] != sig[i]:
                continue
            same = True
            for j in range(nv):
                if need[r, j] != need[i, j]:
                    same = False
                    break
            if same:
                group[i] = g
                break
        if group[i] < 0:
            group[i] = ng
            rep[ng] = i
            ng += 1
    ro = np.zeros(ng + 1, dtype=np.int64)
    co = np.zeros(ng + 1, dtype=np.int64)
    for i in range(nu):
        ro[group[i] + 1] += 1
    extra = 0
    for g in range(ng):
        ro[g + 1] += ro[g]
        w = 0
        for j in range(nv):
            w += need[rep[g], j]
        co[g + 1] = co[g] + w
        extra += (ro[g + 1] - ro[g]) * w
    ua, ub = np.empty(nu), np.empty(nu)
    fill = ro[:-1].copy()
    for i in range(nu):
        p = fill[group[i]]
        ua[p], ub[p] = ends[0, 0, i], ends[0, 1, i]
        fill[group[i]] += 1
    va, vb = np.empty(co[ng]), np.empty(co[ng])
    for g in range(ng):
        p = co[g]
        for j in range(nv):
            if need[rep[g], j]:
                va[p], vb[p] = ends[1, 0, j], ends[1, 1, j]
                p += 1
    un, vn = np.empty(NODES * nu), np.empty(NODES * co[ng])
    for i in range(nu):
        mid, rad = 0.5 * (ua[i] + ub[i]), 0.5 * (ub[i] - ua[i])
        for j in range(NODES):
            un[NODES * i + j] = mid + rad * _X[j]
    for i in range(co[ng]):
        mid, rad = 0.5 * (va[i] + vb[i]), 0.5 * (vb[i] - va[i])
        for j in range(NODES):
            vn[NODES * i + j] = mid + rad * _X[j]
    # --- the unmarked cells, in order, then room for the children
    kept = n - nsel
    nbox = np.empty((kept + extra, 4))
    nq, neu, nev = np.empty((kept + extra, m)), np.empty((kept + extra, m)), np.empty((kept + extra, m))
    p = 0
    for i in range(n):
        if marked[i] or marked[n + i]:
            continue
        for t in range(4):
            nbox[p, t] = box[i, t]
        for t in range(m):
            nq[p, t], neu[p, t], nev[p, t] = q[i, t], eu[i, t], ev[i, t]
        p += 1
    return nbox, nq, neu, nev, kept, ro, co, ua, ub, va, vb, un, vn


@njit(**_OPTS)
def put(t, ua, ub, va, vb, start, k, box, q, eu, ev):
    """Store component k of the block ua, ub x va, vb (u-major) from row ``start``.

    ``t`` (nu, 2, 2 nv) is the contraction (Kronrod, Kronrod - Gauss) x
    (Kronrod, Kronrod - Gauss) of the block's values: q = s t[i, 0, 2j],
    eu = |s t[i, 1, 2j]|, ev = |s t[i, 0, 2j + 1]| with the cell's scale
    s = (ub - ua) / 2 (vb - va) / 2; the box is written with component 0.
    """
    nu, nv = ua.shape[0], va.shape[0]
    for i in range(nu):
        su = 0.5 * (ub[i] - ua[i])
        for j in range(nv):
            s = su * (0.5 * (vb[j] - va[j]))
            c = start + i * nv + j
            q[c, k] = s * t[i, 0, 2 * j]
            eu[c, k] = abs(s * t[i, 1, 2 * j])
            ev[c, k] = abs(s * t[i, 0, 2 * j + 1])
            if k == 0:
                box[c, 0], box[c, 1], box[c, 2], box[c, 3] = ua[i], ub[i], va[j], vb[j]
