"""Blocks of points for the generated drivers: the piece of a block, gathering, scattering.

A generated driver walks the points lo..hi-1 in blocks of at most
:data:`BLOCK` points, in input order.  A block whose points all lie on one
piece (sorted input, a mesh row, a single-piece surface: the common case)
is passed to that piece's branch-free loop (which LLVM vectorises) as
slices of the caller's arrays; a block that mixes pieces is split: each
piece's points are gathered into small buffers (:func:`select`,
:func:`take`), run through its loop and scattered back (:func:`scatter`).
Everything stays in L1 and no array of the size of the input is made.  An
input of length 1 is a scalar broadcast to every point (one h for all
points costs no array).

These are the only hand-written loops of the drivers: the gather / scatter
have to run inside the compiled driver to avoid a Python call per block.
The point-by-point libm drivers locate their points one at a time instead
(:func:`locate_point`, the same rule): the vectorised passes of
:func:`locate_block` would be optimised and assembled again in every driver
that links them, which was most of a cold process's compilation.

>>> import numpy as np
>>> idx = np.empty(4, dtype=np.int64)
>>> block_piece(np.array([1, 0, 1, 0]), 0, 4, 2), select(np.array([1, 0, 1, 0]), 0, 4, 1, idx), idx[:2].tolist()
(-1, 2, [0, 2])
"""

from __future__ import annotations

import numpy as np

from .jitcache import njit

__all__ = ["BLOCK", "PAD", "block_piece", "select", "take", "scatter", "locate_block", "locate_point"]

#: Points per block: the buffers of a block stay in L2 (10 arrays x 1024 x 8 bytes = 80 kB) and the
#: per-block overhead (a few branches, a call per piece) is below 1 % of the loop.
BLOCK = 1024

#: Junction and breakpoint tables of :func:`locate_block` are padded with +inf to this length.
PAD = 16

_OPTS = {"cache": True, "nogil": True, "error_model": "numpy"}

#: The message of the IndexError of :func:`block_piece` (a piece id outside [0, npieces)).
BAD_PIECE = "piece id out of range"


@njit(**_OPTS)
def block_piece(pid, c, m, npieces):
    """The piece of the m points pid[c:c+m] if they share one, else -1 (a ``pid`` of length 1: its value).

    A piece id outside [0, npieces) raises IndexError.
    """
    if pid.shape[0] == 1:
        k = pid[0]
        if k < 0 or k >= npieces:
            raise IndexError(BAD_PIECE)
        return k
    k = pid[c]
    same = True
    bad = False
    for t in range(c, c + m):
        x = pid[t]
        same &= x == k
        bad |= (x < 0) | (x >= npieces)
    if bad:
        raise IndexError(BAD_PIECE)
    return k if same else -1


@njit(**_OPTS)
def select(pid, c, m, k, idx):
    """Write the offsets t (from c) of the block's points of piece k into idx; return their count."""
    n = 0
    for t in range(m):  # branch-free: random piece ids would mispredict every other branch
        idx[n] = t
        n += pid[c + t] == k
    return n


@njit(**_OPTS)
def take(src, c, m, idx, cnt, run, buf):
    """The values of ``src`` for the call: ``src[c:c+m]`` when ``run``, else ``src[c + idx[:cnt]]`` gathered
    into ``buf``.

    A ``src`` of length 1 is broadcast (``buf`` filled with its value).
    """
    if src.shape[0] == 1:
        x = src[0]
        for t in range(cnt):
            buf[t] = x
        return buf[:cnt]
    if run:
        return src[c : c + m]
    for t in range(cnt):
        buf[t] = src[c + idx[t]]
    return buf[:cnt]


@njit(**_OPTS)
def scatter(buf, out, c, idx, cnt):
    """Write the results ``buf[:, :cnt]`` to the columns ``c + idx[:cnt]`` of ``out``."""
    for q in range(buf.shape[0]):
        for t in range(cnt):
            out[q, c + idx[t]] = buf[q, t]


@njit(**_OPTS)
def _counts(x, loc_f, loc_i):
    """The junctions at or below x (its piece id) and the sign flips at or below x (see :func:`locate_block`)."""
    p = 0
    for j in range(PAD):
        if loc_f[j] == np.inf:
            break
        p += x >= loc_f[j]
    f = 0
    for j in range(PAD):
        if loc_f[PAD + j] == np.inf:
            break
        f += (loc_i[j] != 0) and x >= loc_f[PAD + j]
    return p, f


@njit(**_OPTS)
def _sign(loc_f, f):
    """The panel sign after f flips: the first panel's sign, times -1 per flip."""
    return loc_f[2 * PAD] * (1.0 - 2.0 * (f % 2))


@njit(**_OPTS)
def locate_block(u, c, m, loc_f, loc_i, pid, sign):
    """Piece ids and panel signs of the points u[c:c+m] into ``pid[:m]``, ``sign[:m]`` (u of length 1: broadcast).

    ``loc_f`` = junctions (PAD, +inf padded), breakpoints (PAD, +inf padded),
    the first panel's sign; ``loc_i`` = flips (PAD): panel j's sign is the
    previous one's times -1 where flips[j] = 1.  The same rule as
    ``searchsorted(junctions, u, "right")`` and the panel containing u (the
    last one closed).  One pass over the block per junction and per
    breakpoint that is not padding (the inner loops over the block
    vectorise; the tables are short).  A broadcast u is settled before any
    loop: a loop-invariant choice inside the loops would be unswitched by
    LLVM into a second copy of every vectorised loop (a third more IR for
    every vectorised driver that links this function).
    """
    s0 = loc_f[2 * PAD]
    if u.shape[0] == 1:
        p, f = _counts(u[0], loc_f, loc_i)
        _fill(p, _sign(loc_f, f), m, pid, sign)
        return
    x = u[c : c + m]
    lo = hi = x[0] if m > 0 else 0.0
    for t in range(m):  # the block's range (a vectorised pass)
        lo = min(lo, x[t])
        hi = max(hi, x[t])
    p_lo, f_lo = _counts(lo, loc_f, loc_i)
    p_hi, f_hi = _counts(hi, loc_f, loc_i)
    if p_lo == p_hi and f_lo == f_hi:  # no junction nor flip inside: one piece and one sign for the block
        _fill(p_lo, _sign(loc_f, f_lo), m, pid, sign)
        return
    for t in range(m):
        pid[t] = 0
        sign[t] = 0.0  # the number of sign flips so far, as a float (no int/float aliasing in the loops)
    for j in range(PAD):
        b = loc_f[j]
        if b == np.inf:
            break
        for t in range(m):
            pid[t] += x[t] >= b
    for j in range(PAD):
        b = loc_f[PAD + j]
        if b == np.inf:
            break
        if loc_i[j] != 0:
            for t in range(m):
                sign[t] += x[t] >= b
    for t in range(m):
        sign[t] = s0 * (1.0 - 2.0 * (sign[t] - 2.0 * np.floor(0.5 * sign[t])))


@njit(**_OPTS)
def _fill(p, s, m, pid, sign):
    """``pid[:m] = p``, ``sign[:m] = s``."""
    for t in range(m):
        pid[t] = p
        sign[t] = s


@njit(**_OPTS)
def locate_point(x, loc_f, loc_i):
    """``(pid, sign, lo, hi)`` of the one point x: :func:`locate_block`'s rule, and the interval [lo, hi) around x.

    ``pid`` and ``sign`` are what :func:`locate_block` gives x; every x' in
    [lo, hi) has the same pair (no junction nor breakpoint lies in it; for x
    not a number the interval is empty), so a point-by-point driver calls
    this only when its point leaves the interval of the last one: once per
    piece and panel for sorted input.  Its own scans stop at the first table
    entry above x (``_counts``'s full passes cost twice as much per lookup on
    random points: 45 against 24 ns), and there is nothing for LLVM to
    vectorise, so the ~100 lines of
    LLVM IR it adds to every libm driver that inlines it stay ~100 lines
    (:func:`locate_block`'s vectorised passes are ~10^4 lines at -O3, which
    every driver linking it optimises and assembles again: ~0.8 s of
    compilation per driver).
    """
    p = 0
    while p < PAD and loc_f[p] != np.inf and x >= loc_f[p]:
        p += 1
    lo = loc_f[p - 1] if p > 0 else -np.inf
    hi = loc_f[p] if p < PAD else np.inf
    j = 0
    f = 0
    while j < PAD and loc_f[PAD + j] != np.inf and x >= loc_f[PAD + j]:
        f += loc_i[j] != 0
        j += 1
    if j > 0:
        lo = max(lo, loc_f[PAD + j - 1])
    if j < PAD:
        hi = min(hi, loc_f[PAD + j])
    if not (x >= lo and x < hi):  # x not a number: an empty interval, so the next point locates again
        lo, hi = np.inf, -np.inf
    return p, _sign(loc_f, f), lo, hi
