"""Where the rest surface is not the entered profile: the sign changes of w.

At h = 0 the construction gives theta_u^eps(u, 0) = eps |w| / P, with
w = U1 U2' - U2 U1' and P = U1^2 + U2^2, while the polar angle phi of
(U1, U2) has phi' = w / P.  So theta_u^eps(u, 0) = tau phi' with
tau = eps sign(w): the rest angle follows the polar angle of the profile
where tau = +1 and mirrors it where tau = -1.  Past a sign change of w with
no fold there (eps constant, so tau flips) the rest surface is the entered
profile reflected in the vertical plane through the z axis and the profile
point there (where the radial line is tangent to the profile).
``folds="tangent"`` puts the folds exactly at these sign changes and takes
eps0 = sign(w) on the first panel, so tau = +1 everywhere.

Only sign changes count: a double zero (w touching 0 without crossing) does
not flip tau.  The samples are the domain-check samples of
:mod:`goursat_sym.model.surface`; no kernel is generated.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial

import numpy as np

from ..runtime.roots import brentq

__all__ = ["ZERO_W", "AT_FOLD", "WSamples", "sign_changes", "unfolded", "rest_shape_message"]

#: |w| <= ZERO_W |U| |U'| counts as w = 0 (as in ``runtime.profile.find_tangency_points``).
ZERO_W = 1e-12
#: A sign change within AT_FOLD max(|u|, u1 - u0) of a fold sits at that fold.
AT_FOLD = 1e-9


@dataclass(frozen=True)
class WSamples:
    """w on the check samples of one piece.

    Attributes
    ----------
    u, w : ndarray, shape (n,)
        Sample positions (from the piece's start to its end) and w there.
    zero : ndarray of bool, shape (n,)
        Where |w| <= ZERO_W |U| |U'| (treated as w = 0: no sign).
    """

    u: np.ndarray
    w: np.ndarray
    zero: np.ndarray

    @classmethod
    def of(cls, uu: np.ndarray, U1: np.ndarray, U2: np.ndarray, d1: np.ndarray, d2: np.ndarray) -> WSamples:
        """w = U1 U2' - U2 U1' and its zero mask from the profile values on ``uu``."""
        w = U1 * d2 - U2 * d1
        zero = np.abs(w) <= ZERO_W * np.sqrt((U1**2 + U2**2) * (d1**2 + d2**2))
        return cls(u=uu, w=w, zero=zero)


def sign_changes(samples: Sequence[WSamples], w_of: Callable[[int, float], float]) -> tuple[tuple[float, ...], int]:
    """The u positions where w changes sign, and the sign of w where it is first non-zero.

    Parameters
    ----------
    samples : sequence of WSamples
        One per piece, in u order.
    w_of : callable (piece index, u) -> float
        w on that piece, for Brent's method (:func:`goursat_sym.runtime.roots.brentq`; u to ~1e-15 relative).

    Returns
    -------
    (changes, sign0) : (tuple of float, int)
        Sorted positions: brentq roots inside a piece; the junction itself
        where the sign differs across it (w jumps at a C0 junction, or is 0
        at the junction).  ``sign0`` is +1 or -1 (+1 when w is 0 everywhere).
    """
    changes: list[float] = []
    prev: tuple[int, float] | None = None  # (piece, sign) of the last non-zero sample so far
    sign0 = 0
    for k, s in enumerate(samples):
        idx = np.flatnonzero(~s.zero)
        if idx.size == 0:
            continue
        sg = np.sign(s.w[idx])
        if sign0 == 0:
            sign0 = int(sg[0])
        if prev is not None and prev[1] != sg[0]:
            changes.append(float(samples[prev[0]].u[-1]))  # w is 0 at, or jumps across, the junction after prev
        for j in np.flatnonzero(sg[:-1] != sg[1:]):
            lo, hi = float(s.u[idx[j]]), float(s.u[idx[j + 1]])
            z = float(brentq(partial(w_of, k), lo, hi, xtol=1e-15, rtol=4 * np.finfo(float).eps))
            if not changes or z > changes[-1]:
                changes.append(z)
        prev = (k, float(sg[-1]))
    return tuple(changes), (sign0 or 1)


def unfolded(changes: Sequence[float], folds: Sequence[float], u_range: tuple[float, float]) -> tuple[float, ...]:
    """The sign changes with no fold at them (within AT_FOLD relative)."""
    L = u_range[1] - u_range[0]
    return tuple(z for z in changes if not any(abs(z - f) <= AT_FOLD * max(abs(z), L) for f in folds))


def rest_shape_message(points: Sequence[float]) -> str:
    """The :class:`~goursat_sym.errors.RestShapeWarning` text for the unfolded sign changes ``points``."""
    at = ", ".join(f"{z:.10g}" for z in points)
    return (
        f"GoursatSurface: w = U1 U2' - U2 U1' changes sign at u = {at} inside a panel with no fold there. "
        "At h = 0, theta_u = eps |w| / (U1^2 + U2^2) keeps turning where the polar angle of the profile turns "
        "back, so the rest surface is the entered profile reflected past that point (mirrored in the vertical "
        "plane through the z axis and the profile point there), not the entered profile. For the entered "
        'profile at rest give folds="tangent" (eps switches sign exactly where w does: the rest shape is the '
        "entered profile and there is no crease at rest), or add a fold at each of these u."
    )
