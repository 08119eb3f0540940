"""Pointwise evaluation in chunks: temporaries of a few chunks of points, results as from one call.

A pointwise public call (``points``, ``theta``, ``z``, ``normal``) on n points
makes temporaries of a few hundred bytes per point (kernel outputs, the
Chebyshev basis of the theta and z integrals, cos and sin): at 10^7 points
several GB for a 240 MB result.  :func:`map_points` evaluates the broadcast
inputs chunk by chunk into the preallocated output, so the temporaries are
those of one chunk (:data:`CHUNK` points, ~20-40 MB) whatever n is, and an
input that is broadcast (a mesh's node rows and columns, a scalar) is never
expanded to n points: each chunk gathers its own values.

Chunks are spans of at least :data:`CHUNK` points (the last one takes the
remainder), so every kernel call of a chunk has as many points as the
kernels' vectorised drivers need (``runtime.kernels._VECTOR_MIN``) whenever
the whole call has: the result is bit for bit that of one call on every
point.  With ``group`` (the shape functions, whose integrals are per h) the
points are first sorted into groups of equal h, as one call groups them,
and each group is chunked.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .budget import check_points

__all__ = ["CHUNK", "spans", "gather", "map_points"]

#: Points per chunk: 2^14 (>= the kernels' 4096-point vector minimum; ~6-12 MB of temporaries).
CHUNK = 2**14


def spans(n: int, size: int | None = None) -> list[tuple[int, int]]:
    """Ranges [lo, hi) covering 0..n-1, each of ``size`` (default :data:`CHUNK`) points, the last of size..2 size - 1.

    >>> spans(10, 4), spans(3, 4), spans(0, 4)
    ([(0, 4), (4, 10)], [(0, 3)], [])
    """
    size = CHUNK if size is None else int(size)
    if n <= 0:
        return []
    k = max(1, n // size)
    edges = [i * size for i in range(k)] + [n]
    return list(zip(edges[:-1], edges[1:]))


def gather(x: np.ndarray, shape: tuple[int, ...], sel: slice | np.ndarray) -> np.ndarray:
    """The values of ``x`` broadcast to ``shape`` at the flat (C order) positions ``sel``, as a 1-D array.

    ``sel`` is a slice or an array of flat indices.  A single value is
    repeated; an array of the full shape is sliced (a view when contiguous);
    any other broadcast input is indexed without being expanded.
    """
    m = len(range(*sel.indices(math.prod(shape)))) if isinstance(sel, slice) else sel.size
    if x.size == 1:
        return np.full(m, x.reshape(-1)[0], dtype=np.float64)
    if x.shape == shape and x.flags.c_contiguous:
        return x.reshape(-1)[sel]
    flat = np.arange(sel.start, sel.stop) if isinstance(sel, slice) else sel
    return np.broadcast_to(x, shape)[np.unravel_index(flat, shape)]


def map_points(
    fn: Callable[..., np.ndarray],
    operands: Sequence[np.ndarray],
    cols: tuple[int, ...] = (),
    group: int | None = None,
    what: str = "points",
    size: int | None = None,
) -> np.ndarray:
    """``fn`` over the broadcast ``operands`` in chunks; shape broadcast + ``cols``.

    Parameters
    ----------
    fn : callable
        ``fn(*flat_operands)`` for a chunk of m points returns shape (m,) + cols;
        with ``group``, ``fn(value, *other_flat_operands)`` for the points
        whose operand ``group`` equals ``value`` (a float).
    operands : sequence of ndarray
        Checked float arrays, broadcast together.
    group : int, optional
        Index of the operand whose equal values are evaluated together (h).
    what : str
        The request, for the memory budget's message.
    size : int, optional
        Points per chunk (default :data:`CHUNK`).

    Raises
    ------
    MemoryBudgetError
        The output, the checked inputs and the grouping's arrays would exceed the budget (checked before
        the output and the grouping's arrays are allocated).
    """
    shape = tuple(np.broadcast_shapes(*(a.shape for a in operands)))
    n = math.prod(shape)
    key = None if group is None else operands[group]
    grouped = key is not None and key.size > 1
    # the checked inputs (copies of the caller's arrays, made just before) and the grouping's key, order, sort
    held = sum(a.size for a in operands if a.size > 1) + (3 * n if grouped else 0)
    check_points(what, n, math.prod(cols), copies=held / max(n, 1))
    out = np.empty((n,) + tuple(cols), dtype=np.float64)
    rest = [a for i, a in enumerate(operands) if i != group]
    if not grouped:
        head: tuple[Any, ...] = () if key is None or key.size == 0 else (float(key.reshape(-1)[0]),)
        for lo, hi in spans(n, size):
            out[lo:hi] = fn(*head, *(gather(a, shape, slice(lo, hi)) for a in rest))
        return out.reshape(shape + tuple(cols))
    assert key is not None
    flat = np.broadcast_to(key, shape).reshape(-1)
    order = np.argsort(flat, kind="stable")  # equal values keep their index order, as a boolean mask gives them
    ks = flat[order]
    starts = np.flatnonzero(np.concatenate([[True], ks[1:] != ks[:-1]]))
    for a, b in zip(starts, np.append(starts[1:], n)):
        idx = order[a:b]
        for lo, hi in spans(int(b - a), size):
            sel = idx[lo:hi]
            out[sel] = fn(float(ks[a]), *(gather(x, shape, sel) for x in rest))
    return out.reshape(shape + tuple(cols))
