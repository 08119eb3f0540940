"""The cell bookkeeping of a refinement pass of :mod:`.cubature`, compiled: two Numba functions.

A pass marks the largest directional estimates, halves the marked cells,
gives the children's u and v intervals ids, groups the u intervals that need
the same v intervals into blocks and stores each block's cells.  On the few
hundred cells of an energy each of these steps is a handful of NumPy calls
on small arrays, and together they cost as much as half the kernel; here
the pass is one call (:func:`refine`) and each block one more (:func:`put`).
:mod:`.cubature` uses them after a process's first ``HOT_PASSES`` passes.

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
    # Allocations are np.empty of four kinds only, and there is no min, max, zeros, arange or copy: Numba compiles
    # every distinct overload a function calls, and these dominate the time it takes to compile this one.
    n, m = box.shape[0], q.shape[1]
    # --- mark: the k largest estimates
    n2 = e.shape[0]
    k = n2
    c = 0.0
    for i in range(n2):
        x = e[order[n2 - 1 - i]]
        c = x if i == 0 else c + x
        nrest, ntarget = -(total - c), -target
        if not (nrest < ntarget or (ntarget != ntarget and nrest == nrest)):  # NumPy's float order: NaN last
            k = i + 1
            break
    if most >= 0:
        k = most if k > most else k
        k = 1 if k < 1 else k
    marked = np.empty(n2, dtype=np.bool_)
    for i in range(n2):
        marked[i] = False
    for i in range(k):
        marked[order[n2 - 1 - i]] = True
    # --- halve: two u and two v intervals per marked cell (the cell's own twice where it is not halved);
    # direction d's intervals are lo[d * cnt : (d + 1) * cnt], hi[...]
    nsel = 0
    for i in range(n):
        nsel += marked[i] or marked[n + i]
    cnt = 2 * nsel
    lo, hi = np.empty(2 * cnt), np.empty(2 * cnt)
    p = 0
    for i in range(n):
        if not (marked[i] or marked[n + i]):
            continue
        for d in range(2):
            lo_, hi_ = box[i, 2 * d], box[i, 2 * d + 1]
            mid = 0.5 * (lo_ + hi_)
            half = marked[d * n + i]
            lo[d * cnt + p], hi[d * cnt + p] = lo_, mid if half else hi_
            lo[d * cnt + nsel + p], hi[d * cnt + nsel + p] = mid if half else lo_, hi_
        p += 1
    # --- ids: distinct intervals per direction, sorted by (lo, hi) (a bottom-up merge sort); ends[(2 d + 0 / 1)
    # * cnt + id] = lo / hi of interval id of direction d
    inv = np.empty(2 * cnt, dtype=np.int64)
    ends = np.empty(4 * cnt)
    s0 = np.empty(cnt, dtype=np.int64)
    s1 = np.empty(cnt, dtype=np.int64)
    nu = nv = 0
    for d in range(2):
        o = d * cnt
        for i in range(cnt):
            s0[i] = i
        w = 1
        while w < cnt:
            for st in range(0, cnt, 2 * w):
                mid_ = st + w if st + w < cnt else cnt
                en = st + 2 * w if st + 2 * w < cnt else cnt
                i, j = st, mid_
                for t in range(st, en):
                    take_i = i < mid_
                    if take_i and j < en:
                        si, sj = o + s0[i], o + s0[j]
                        take_i = not (lo[sj] < lo[si] or (lo[sj] == lo[si] and hi[sj] < hi[si]))
                    if take_i:
                        s1[t] = s0[i]
                        i += 1
                    else:
                        s1[t] = s0[j]
                        j += 1
            s0, s1 = s1, s0
            w *= 2
        g = -1
        lo_at, hi_at = 2 * o, 2 * o + cnt
        for t in range(cnt):
            i = o + s0[t]
            if g < 0 or lo[i] != ends[lo_at + g] or hi[i] != ends[hi_at + g]:
                g += 1
                ends[lo_at + g], ends[hi_at + g] = lo[i], hi[i]
            inv[i] = g
        if d == 0:
            nu = g + 1
        else:
            nv = g + 1
    # --- blocks: the u intervals grouped by the set of v intervals they need; need[i * nv + j]
    need = np.empty(nu * nv, dtype=np.bool_)
    for i in range(nu * nv):
        need[i] = False
    for p in range(nsel):
        iu0, iu1, iv0, iv1 = inv[p], inv[nsel + p], inv[cnt + p], inv[cnt + nsel + p]
        need[iu0 * nv + iv0] = need[iu1 * nv + iv0] = need[iu0 * nv + iv1] = need[iu1 * nv + iv1] = True
    sig = np.empty(nu, dtype=np.int64)
    for i in range(nu):
        h = 0
        for j in range(nv):
            if need[i * nv + j]:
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
                if need[r * nv + j] != need[i * nv + j]:
                    same = False
                    break
            if same:
                group[i] = g
                break
        if group[i] < 0:
            group[i] = ng
            rep[ng] = i
            ng += 1
    ro = np.empty(ng + 1, dtype=np.int64)
    co = np.empty(ng + 1, dtype=np.int64)
    for g in range(ng + 1):
        ro[g] = co[g] = 0
    for i in range(nu):
        ro[group[i] + 1] += 1
    extra = 0
    for g in range(ng):
        ro[g + 1] += ro[g]
        w = 0
        for j in range(nv):
            w += need[rep[g] * nv + j]
        co[g + 1] = co[g] + w
        extra += (ro[g + 1] - ro[g]) * w
    ua, ub = np.empty(nu), np.empty(nu)
    fill = np.empty(ng, dtype=np.int64)
    for g in range(ng):
        fill[g] = ro[g]
    for i in range(nu):
        p = fill[group[i]]
        ua[p], ub[p] = ends[i], ends[cnt + i]
        fill[group[i]] += 1
    va, vb = np.empty(co[ng]), np.empty(co[ng])
    for g in range(ng):
        p = co[g]
        for j in range(nv):
            if need[rep[g] * nv + j]:
                va[p], vb[p] = ends[2 * cnt + j], ends[3 * cnt + j]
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
