"""The u direction: pieces, folds, tangency points, eps and tau, the rest angle.

Breakpoints in u are the ends of u_range, the piece junctions, the folds and
the zeros of w = U1 U2' - U2 U1' (tangency points: the radial line touches
the profile there).  Between two consecutive breakpoints eps and
tau = eps sign(w) are constant.  Intervals are half open, [b_i, b_{i+1}),
the last one closed: a point on a fold belongs to the panel after it.

At h = 0, theta_u^eps = eps |w| / P = tau (d phi / du) with phi the polar
angle of (U1, U2), so theta^eps(u, 0) is a sum of signed polar-angle
increments, computed exactly with ``atan2`` of cross and dot products between
knots less than pi/2 apart.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..memo import PerOwner, bits
from .kernels import Kernels
from .roots import brentq

__all__ = ["ProfileStructure", "find_tangency_points", "piece_index", "junctions_of"]

_SCAN = 1025
#: Knot intervals of each break interval before any is split further (:meth:`ProfileStructure.build`).
_FIRST_KNOTS = 16

#: Tangency points by kernel module, then by the numbers: a family's member whose helper surface has
#: the same functions and values (a :class:`~goursat_sym.model.families.banana.Banana`) finds them once.
_TANGENCY: PerOwner[tuple[float, ...]] = PerOwner(256)
#: The rest angle's knot samples by kernel module, then by the numbers and the breaks: a shell whose
#: folds are tangency points (breaks of its helper already) takes its helper's.
_KNOTS: PerOwner[_KnotSamples] = PerOwner(256)

PieceRanges = tuple[tuple[float, float], ...]


def junctions_of(piece_ranges: PieceRanges) -> tuple[float, ...]:
    """u positions where one piece ends and the next begins."""
    return tuple(r[1] for r in piece_ranges[:-1])


def piece_index(junctions: tuple[float, ...], uu: np.ndarray, side: str = "right") -> np.ndarray:
    """Index of the piece containing each u (junctions go to the piece on ``side``)."""
    j = np.asarray(junctions, dtype=float)
    return np.searchsorted(j, uu, side=side).astype(np.int64)  # type: ignore[call-overload]  # side: "left"/"right"


def _profile_values(kernels: Kernels, params: np.ndarray, uu: np.ndarray, pid: np.ndarray) -> np.ndarray:
    return kernels("profile", params, uu, pid=pid)


def find_tangency_points(kernels: Kernels, params: np.ndarray, piece_ranges: PieceRanges) -> tuple[float, ...]:
    """Zeros of w on u_range: sign changes refined by Brent's method (:func:`.roots.brentq`).

    Each piece is scanned on 1025 points; a zero at a piece end is taken when
    |w| there is below 1e-12 |U||U'| or when w changes sign across a junction.
    Such a zero may be double (the banana's u_jun,1: w touches 0 from above on
    both sides): a fold there still has rest angle 0, because the mirror
    plane is tangent to the surface.  Interior double zeros (w touching 0
    inside a piece without crossing) are not detected.

    Kept per kernel module for the bits of ``params`` and ``piece_ranges`` (the answer is a function
    of those alone), the 256 most recent.
    """
    return _TANGENCY.of(kernels.module).get_or(
        bits(params, piece_ranges), lambda: _tangency_points(kernels, params, piece_ranges)
    )


def _tangency_points(kernels: Kernels, params: np.ndarray, piece_ranges: PieceRanges) -> tuple[float, ...]:
    zeros: list[float] = []
    prev_end: tuple[float, float] | None = None
    for k, (a, b) in enumerate(piece_ranges):
        uu = np.linspace(a, b, _SCAN)
        vals = _profile_values(kernels, params, uu, np.full(_SCAN, k))
        w = vals[:, 4]
        scale = np.sqrt(vals[:, 5] * vals[:, 6])
        tiny = np.abs(w) <= 1e-12 * scale
        if tiny[0]:
            zeros.append(a)
        if tiny[-1]:
            zeros.append(b)
        if prev_end is not None and not tiny[0] and prev_end[1] * w[0] < 0:
            zeros.append(a)

        at = kernels.at_point("profile", params, pid=k)

        def wfun(x: float, at: Callable[[float], np.ndarray] = at) -> float:
            return float(at(x)[4])

        s = np.where(tiny, 0.0, np.sign(w))
        for i in np.flatnonzero(s[:-1] * s[1:] < 0):
            zeros.append(brentq(wfun, uu[i], uu[i + 1], xtol=1e-300, rtol=4 * np.finfo(float).eps))
        prev_end = (b, float(w[-1]) if not tiny[-1] else 0.0)
    zeros.sort()
    out: list[float] = []
    L = piece_ranges[-1][1] - piece_ranges[0][0]
    for z in zeros:
        if not out or z - out[-1] > 1e-12 * L:
            out.append(float(z))
    return tuple(out)


@dataclass(frozen=True)
class _KnotSamples:
    """What the rest angle's knots need of the profile between given breaks (read-only arrays).

    ``w_mid``: w at each interval's midpoint, shape (m,); ``knots``, ``U``: the knots and U there,
    shape (k,) and (k, 2); ``counts``: knots per interval (the last interval's end is one more);
    ``increments``: the polar-angle increments between consecutive knots, shape (k - 1,).
    """

    w_mid: np.ndarray
    knots: np.ndarray
    U: np.ndarray
    counts: np.ndarray
    increments: np.ndarray


def _knot_samples(values: Callable[[np.ndarray], np.ndarray], breaks: np.ndarray) -> _KnotSamples:
    """Knots splitting each interval of ``breaks`` until the polar angle moves < pi/4 between two knots.

    One call of ``values`` (the profile) for the midpoints and every interval's first 17 knots, one per
    refinement: ``profile`` is computed point by point, so its values do not depend on what else is in
    the call.  U at the knots is what those calls returned, each from the piece of its own interval
    (C0 makes the side irrelevant).
    """
    m = len(breaks) - 1
    mids = 0.5 * (breaks[:-1] + breaks[1:])
    grids = [np.linspace(breaks[i], breaks[i + 1], _FIRST_KNOTS + 1) for i in range(m)]
    first = values(np.concatenate([mids, *grids]))
    knots: list[np.ndarray] = []
    knot_U: list[np.ndarray] = []
    counts = np.empty(m, dtype=np.int64)
    for i in range(m):
        n, x = _FIRST_KNOTS, grids[i]
        U = first[m + i * (n + 1) : m + (i + 1) * (n + 1), :2]
        while True:
            # consecutive angle increments, exact atan2
            d = np.arctan2(U[:-1, 0] * U[1:, 1] - U[:-1, 1] * U[1:, 0], np.einsum("ij,ij->i", U[:-1], U[1:]))
            if np.max(np.abs(d)) < math.pi / 4 or n > 2**16:
                break
            n *= 4
            x = np.linspace(breaks[i], breaks[i + 1], n + 1)
            U = values(x)[:, :2]
        knots.append(x[:-1])
        knot_U.append(U[:-1] if i < m - 1 else U)
        counts[i] = n
    knots.append(breaks[-1:])
    K = np.concatenate(knots)
    KU = np.concatenate(knot_U)
    inc = np.arctan2(KU[:-1, 0] * KU[1:, 1] - KU[:-1, 1] * KU[1:, 0], np.einsum("ij,ij->i", KU[:-1], KU[1:]))
    out = _KnotSamples(w_mid=np.ascontiguousarray(first[:m, 4]), knots=K, U=KU, counts=counts, increments=inc)
    for a in (out.w_mid, out.knots, out.U, out.counts, out.increments):
        a.setflags(write=False)  # kept (:data:`_KNOTS`) and shared by the structures built on them
    return out


@dataclass(frozen=True)
class ProfileStructure:
    """Breakpoints and signs along u, and the exact rest angle theta^eps(u, 0).

    Attributes
    ----------
    breaks : ndarray, shape (m + 1,)
        Sorted breakpoints, from u_range[0] to u_range[1].
    eps, tau : ndarray, shape (m,)
        eps and tau = eps sign(w) on each interval.
    tangency : tuple of float
        Zeros of w (tangency points).
    knots, knot_theta, knot_U, knot_tau : ndarray
        Knots for the rest angle: theta(knot, 0), U at the knot, tau after it.
    """

    breaks: np.ndarray
    eps: np.ndarray
    tau: np.ndarray
    tangency: tuple[float, ...]
    knots: np.ndarray
    knot_theta: np.ndarray
    knot_U: np.ndarray
    knot_tau: np.ndarray
    theta0: float

    @classmethod
    def build(
        cls, kernels: Kernels, params: np.ndarray, piece_ranges: PieceRanges, folds: tuple[float, ...], eps0: int
    ) -> ProfileStructure:
        """Breakpoints, signs and rest-angle knots of the profile given by ``kernels`` at ``params``."""
        a, b = piece_ranges[0][0], piece_ranges[-1][1]
        junctions = junctions_of(piece_ranges)
        tang = find_tangency_points(kernels, params, piece_ranges)

        def values(x: np.ndarray) -> np.ndarray:
            return _profile_values(kernels, params, x, piece_index(junctions, x))

        pts = {a, b, *junctions, *folds, *tang}
        L = b - a
        br: list[float] = []
        for point in sorted(pts):
            if not br or point - br[-1] > 1e-12 * L:
                br.append(float(point))
        br[-1] = b
        breaks = np.array(br)
        mids = 0.5 * (breaks[:-1] + breaks[1:])
        nfold = np.searchsorted(np.asarray(folds, dtype=float), mids)
        eps = eps0 * np.where(nfold % 2 == 0, 1.0, -1.0)
        key = bits(params, piece_ranges, breaks)
        s = _KNOTS.of(kernels.module).get_or(key, lambda: _knot_samples(values, breaks))
        tau = eps * np.where(s.w_mid < 0, -1.0, 1.0)
        KT = np.append(np.repeat(tau, s.counts), tau[-1])
        theta0 = float(math.atan2(s.U[0, 1], s.U[0, 0]))
        kt = np.empty_like(s.knots)
        kt[0] = theta0
        kt[1:] = theta0 + np.cumsum(KT[:-1] * s.increments)
        return cls(
            breaks=breaks,
            eps=eps,
            tau=tau,
            tangency=tang,
            knots=s.knots,
            knot_theta=kt,
            knot_U=s.U,
            knot_tau=KT,
            theta0=theta0,
        )

    def interval(self, uu: np.ndarray) -> np.ndarray:
        """Index of the interval [b_i, b_{i+1}) containing each u (last one closed)."""
        i = np.searchsorted(self.breaks, uu, side="right") - 1
        return np.minimum(np.maximum(i, 0), len(self.eps) - 1)  # np.clip's dispatch costs ~5 us a call

    def eps_at(self, uu: np.ndarray) -> np.ndarray:
        return self.eps[self.interval(uu)]

    def tau_at(self, uu: np.ndarray) -> np.ndarray:
        return self.tau[self.interval(uu)]

    def rest_theta(self, uu: np.ndarray, U: np.ndarray) -> np.ndarray:
        """theta^eps(u, 0) given U(u) (shape (n, 2)): exact polar-angle increments."""
        k = np.clip(np.searchsorted(self.knots, uu, side="right") - 1, 0, len(self.knots) - 1)
        K = self.knot_U[k]
        d = np.arctan2(K[:, 0] * U[:, 1] - K[:, 1] * U[:, 0], np.einsum("ij,ij->i", K, U))
        return self.knot_theta[k] + self.knot_tau[k] * d
