"""Mesh nodes in u and v: grid lines on every crease, the rest spread by arc length.

Every structured mesh of a surface (:meth:`ShapeEvaluator.mesh`, the app's
meshes and exports, :func:`~goursat_sym.runtime.mesh_isometry.isometry_report`)
takes its (u, v) nodes from :func:`mesh_nodes`, so vertices and point fields
always sit on the same grid.

u nodes
    The *required lines* -- every fold, every piece junction (C0 or C1 break
    of the profile) and every tangency point (a zero of w: a fold there, or a
    curvature jump of the rest shape) -- are grid lines, exactly (the float
    values of ``cs.folds``, ``cs.junctions``, ``cs.structure.tangency``;
    positions closer than 1e-12 of the range are one line, a fold's value
    first, then a junction's).  So no triangle cuts a crease.  The ``n_u - 1``
    cells are shared among the segments between required lines so that the
    longest cell, in profile arc length ``|U'| du``, is as short as possible;
    inside a segment the nodes are equally spaced in that arc length.
v nodes
    Equally spaced in the arc length of the rest meridian at a typical
    radius, ``sqrt(V1'^2 P_typ + V2'^2) dv`` with ``P_typ`` the mean of
    ``P = U1^2 + U2^2`` over the profile (weighted by its arc length):
    ``|S_v|^2 = V1'^2 P + V2'^2`` at rest, whatever U3.

Explicit nodes (``u_nodes=``, ``v_nodes=``) replace the counts: sorted 1-D
arrays from one end of the range to the other, which must contain every
required u line (within 1e-12 of the range; they are snapped to it).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import DomainError
from .budget import check
from .compiled import CompiledSurface

__all__ = ["DEFAULT_COUNT", "NODE_BYTES", "check_count", "mesh_nodes", "mesh_size", "required_u_lines"]

#: Grid points per direction when neither a count nor nodes are given.
DEFAULT_COUNT = 64
#: Positions closer than this (relative to the range) are one grid line.
MERGE_RTOL = 1e-12
#: Samples per segment for the cumulative arc length (trapezoid rule).
_SAMPLES = 257
#: Peak bytes per node of :func:`mesh_nodes` (the nodes, the arc-length targets and np.interp's output).
NODE_BYTES = 32


def check_count(name: str, n: Any) -> int:
    """A grid count: an integer >= 2, else DomainError."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2:
        raise DomainError(f"mesh {name}: expected an integer >= 2, got {n!r}. Pass e.g. {name}=64.")
    return int(n)


def required_u_lines(cs: CompiledSurface) -> np.ndarray:
    """Interior u positions that must be grid lines: folds, junctions, tangency points (sorted, merged)."""
    a, b = cs.u_range
    tol = MERGE_RTOL * (b - a)
    cands = sorted(
        [(float(x), 0) for x in cs.folds]
        + [(float(x), 1) for x in cs.junctions]
        + [(float(x), 2) for x in cs.structure.tangency]
    )
    lines: list[tuple[float, int]] = []
    for x, prio in cands:
        if x - a <= tol or b - x <= tol:
            continue
        if lines and x - lines[-1][0] <= tol:
            if prio < lines[-1][1]:
                lines[-1] = (x, prio)
            continue
        lines.append((x, prio))
    return np.array([x for x, _ in lines], dtype=np.float64)


def _cumulative(x: np.ndarray, speed: np.ndarray) -> np.ndarray:
    s = np.zeros_like(x)
    s[1:] = np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(x))
    return s


def _spread(lo: float, hi: float, x: np.ndarray, s: np.ndarray, cells: int) -> np.ndarray:
    """``cells + 1`` nodes from lo to hi (exact ends), equally spaced in the arc length s(x)."""
    out = np.interp(np.linspace(0.0, s[-1], cells + 1), s, x)
    out[0], out[-1] = lo, hi
    return out


def _allot(lengths: np.ndarray, cells: int) -> np.ndarray:
    """Cells per segment (>= 1 each, ``cells`` in all) minimising the longest cell length / count.

    The greedy rule (one cell at a time to the segment of the longest cell,
    the first on a tie) takes the ``cells - k`` largest of the values
    lengths[i] / c (c = 1, 2, ...) in order.  It starts from counts below its
    result (floor(cells' share) - 1, each value taken then is among those
    largest), so only a few steps per segment remain: the same counts as the
    greedy loop from 1, in O(k) steps instead of O(cells).
    """
    k = lengths.size
    share = np.floor(lengths * ((cells - k) / float(np.sum(lengths)))).astype(np.int64)
    c = 1 + np.maximum(share - 1, 0)
    for _ in range(cells - int(c.sum())):
        c[int(np.argmax(lengths / c))] += 1
    return c


def _profile_samples(cs: CompiledSurface, lines: np.ndarray) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Per segment between consecutive lines: (u samples, cumulative |U'| arc length, P)."""
    k = cs.kernels
    c1, c2 = k.column("profile", "U1_1"), k.column("profile", "U2_1")
    cp = k.column("profile", "P")
    out = []
    for lo, hi in zip(lines[:-1], lines[1:]):
        x = np.linspace(lo, hi, _SAMPLES)
        pid = np.full(x.shape, int(cs.piece_index(np.array([0.5 * (lo + hi)]))[0]))
        pr = cs.run("profile", x, pid=pid)
        out.append((x, _cumulative(x, np.hypot(pr[:, c1], pr[:, c2])), pr[:, cp]))
    return out


def _auto_u(cs: CompiledSurface, n_u: int, req: np.ndarray) -> tuple[np.ndarray, list]:
    a, b = cs.u_range
    if n_u < req.size + 2:
        raise DomainError(
            f"mesh n_u: expected at least {req.size + 2} grid points along u (both ends and the {req.size} fold, "
            f"junction and tangency lines at u = {[round(float(x), 12) for x in req]}), got {n_u}. "
            f"Pass n_u >= {req.size + 2}."
        )
    lines = np.concatenate([[a], req, [b]])
    samples = _profile_samples(cs, lines)
    counts = _allot(np.array([s[-1] for _, s, _ in samples]), n_u - 1)
    parts = [_spread(lo, hi, x, s, int(c))[:-1] for (x, s, _), lo, hi, c in zip(samples, lines[:-1], lines[1:], counts)]
    return np.concatenate(parts + [np.array([b])]), samples


def _typical_P(samples: list) -> float:
    num = sum(float(np.trapezoid(P, s)) for _, s, P in samples)
    den = sum(float(s[-1]) for _, s, _ in samples)
    return num / den


def _auto_v(cs: CompiledSurface, n_v: int, P_typ: float) -> np.ndarray:
    a, b = cs.v_range
    k = cs.kernels
    x = np.linspace(a, b, 4 * _SAMPLES + 1)
    m = cs.run("meridian", x, np.zeros_like(x))
    d1, d2 = m[:, k.column("meridian", "V1_1")], m[:, k.column("meridian", "V2_1")]
    return _spread(a, b, x, _cumulative(x, np.sqrt(d1 * d1 * P_typ + d2 * d2)), n_v - 1)


def _check_nodes(name: str, nodes: Any, rng: tuple[float, float], required: np.ndarray) -> np.ndarray:
    a, b = rng
    axis = name[0]
    try:
        x = np.array(nodes, dtype=np.float64)
    except (TypeError, ValueError):
        x = np.array([np.nan])
    if x.ndim != 1 or x.size < 2 or not np.all(np.isfinite(x)) or np.any(np.diff(x) <= 0):
        raise DomainError(
            f"mesh {name}: expected a strictly increasing 1-D array of at least 2 finite {axis} values, got "
            f"{nodes!r}. Pass e.g. {name}=np.linspace({a!r}, {b!r}, 64), or n_{axis}= for automatic nodes."
        )
    tol = MERGE_RTOL * (b - a)
    if abs(x[0] - a) > tol or abs(x[-1] - b) > tol:
        raise DomainError(
            f"mesh {name}: expected nodes from {axis}_range[0] = {a!r} to {axis}_range[1] = {b!r}, got "
            f"{float(x[0])!r} .. {float(x[-1])!r}. Start and end the nodes at the ends of the range."
        )
    x[0], x[-1] = a, b
    missing = []
    for r in required:
        i = int(np.argmin(np.abs(x - r)))
        if abs(x[i] - r) <= tol:
            x[i] = r
        else:
            missing.append(float(r))
    if missing:
        raise DomainError(
            f"mesh {name}: expected every fold, junction and tangency line among the nodes ({axis} = "
            f"{[float(r) for r in required]}), got none at {missing}. Add them (exact values: surface.folds, "
            f"surface.junctions, surface.tangency_points()), or pass n_{axis}= for automatic nodes."
        )
    if np.any(np.diff(x) <= 0):
        raise DomainError(
            f"mesh {name}: expected distinct nodes, got two within {tol:.3g} of one line. Remove the duplicate."
        )
    return x


def _resolve(name: str, n: Any, nodes: Any) -> int | None:
    """The count to build (None when nodes are given); n and nodes together must agree."""
    if nodes is None:
        return DEFAULT_COUNT if n is None else check_count(name, n)
    if n is not None:
        size = np.size(nodes)
        if check_count(name, n) != size:
            raise DomainError(
                f"mesh {name} and {name[2:]}_nodes: expected one of them (or a count equal to the number of "
                f"nodes), got {name}={n!r} and {size} nodes. Drop {name}."
            )
    return None


def mesh_size(
    n_u: int | None = None, n_v: int | None = None, u_nodes: Any = None, v_nodes: Any = None
) -> tuple[int, int]:
    """The grid points along u and v that :func:`mesh_nodes` will give, checked, without building the nodes.

    Counts are checked as there (integers >= 2, agreeing with the nodes when
    both are given); the nodes themselves are checked by :func:`mesh_nodes`.
    """
    cu, cv = _resolve("n_u", n_u, u_nodes), _resolve("n_v", n_v, v_nodes)
    return (int(np.size(u_nodes)) if cu is None else cu), (int(np.size(v_nodes)) if cv is None else cv)


def mesh_nodes(
    cs: CompiledSurface, n_u: int | None = None, n_v: int | None = None, u_nodes: Any = None, v_nodes: Any = None
) -> tuple[np.ndarray, np.ndarray]:
    """The u and v nodes of the structured mesh (see the module docstring).

    Parameters
    ----------
    cs : CompiledSurface
    n_u, n_v : int, optional
        Grid points along u and v (>= 2; default 64 each).  ``n_u`` must be
        at least the number of required u lines + 2.
    u_nodes, v_nodes : array_like, optional
        Explicit nodes (replace ``n_u`` / ``n_v``): strictly increasing,
        from one end of the range to the other; ``u_nodes`` must contain
        every required line.

    Returns
    -------
    u_nodes, v_nodes : ndarray
        Sorted, first and last equal to the range ends.

    Raises
    ------
    DomainError
        Bad counts or nodes, too few u points for the required lines.
    MemoryBudgetError
        More nodes than the memory budget holds (:mod:`goursat_sym.runtime.budget`), before any is made.
    """
    cu, cv = _resolve("n_u", n_u, u_nodes), _resolve("n_v", n_v, v_nodes)
    built = (cu or 0) + (cv or 0)
    check(
        "mesh nodes",
        built * NODE_BYTES,
        f"{built:,} nodes along u and v at {NODE_BYTES} B each",
        "Pass smaller n_u, n_v",
    )
    req = required_u_lines(cs)
    samples = None
    if cu is None:
        uu = _check_nodes("u_nodes", u_nodes, cs.u_range, req)
    else:
        uu, samples = _auto_u(cs, cu, req)
    if cv is None:
        vv = _check_nodes("v_nodes", v_nodes, cs.v_range, np.empty(0))
    else:
        if samples is None:
            samples = _profile_samples(cs, np.concatenate([[cs.u_range[0]], req, [cs.u_range[1]]]))
        vv = _auto_v(cs, cv, _typical_P(samples))
    return uu, vv
