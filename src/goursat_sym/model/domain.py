"""Sampled checks of a surface's domain (NumPy on lambdified expressions; no kernels).

On 2049 samples per piece and along v: real finite values, U1^2 + U2^2 > 0, a
regular profile, V2' > 0, V1 + U3 != 0, C0 junctions; the same samples give the
C1 breaks at junctions and the sign changes of w = U1 U2' - U2 U1'
(:mod:`.rest_shape`).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
import sympy as sp

from ..errors import DegenerateSurfaceError, ExpressionError, PieceError
from ..symbolic.symbols import u, v
from .piece import Piece
from .rest_shape import WSamples, sign_changes

__all__ = ["CHECK_SAMPLES", "DomainFacts", "check_domain"]

#: Samples per piece (and along v) for the numerical domain checks.
CHECK_SAMPLES = 2049


@dataclass(frozen=True)
class DomainFacts:
    """What the domain samples tell besides "valid": C1 breaks (u, angle) and the sign changes of w."""

    c1_breaks: tuple[tuple[float, float], ...]
    w_sign_changes: tuple[float, ...]
    w_sign0: int


@lru_cache(maxsize=256)
def _lambdify_piece(U1: sp.Expr, U2: sp.Expr, U3: sp.Expr, names: tuple[str, ...]) -> Any:
    """NumPy functions (U1, U2, U3, U1', U2') of (u, *params), cached per expression set (checks only)."""
    psyms = [sp.Symbol(n, real=True) for n in names]
    return sp.lambdify((u, *psyms), [U1, U2, U3, sp.diff(U1, u), sp.diff(U2, u)], modules="numpy")


@lru_cache(maxsize=256)
def _lambdify_v(V1: sp.Expr, V2: sp.Expr, names: tuple[str, ...]) -> Any:
    """NumPy functions (V1, V2', V2) of (v, *params), cached."""
    psyms = [sp.Symbol(n, real=True) for n in names]
    return sp.lambdify((v, *psyms), [V1, sp.diff(V2, v), V2], modules="numpy")


def check_domain(pieces: Sequence[Piece], V1: sp.Expr, V2: sp.Expr, v_range: tuple[float, float],
                 param_names: tuple[str, ...], param_values: Sequence[float]) -> DomainFacts:
    """Sampled checks: real and finite values, P > 0, |U'| > 0, V2' > 0, V1 + U3 != 0, C0 junctions.

    Also finds the sign changes of w (:attr:`w_sign_changes`) on the same samples.
    """
    pv = list(param_values)
    fns = [_lambdify_piece(p.U1, p.U2, p.U3, param_names) for p in pieces]
    U3_min, U3_max = math.inf, -math.inf
    ends: list[tuple[np.ndarray, np.ndarray]] = []
    w_samples: list[WSamples] = []
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        for k, (p, fn) in enumerate(zip(pieces, fns)):
            a, b = p.u_range
            uu = np.linspace(a, b, CHECK_SAMPLES)
            vals = [np.broadcast_to(np.asarray(x, dtype=complex), uu.shape) for x in fn(uu, *pv)]
            for name, x in zip(("U1", "U2", "U3", "U1'", "U2'"), vals):
                bad = ~np.isfinite(x) | (np.abs(x.imag) > 0)
                if bad.any():
                    raise ExpressionError(
                        f"piece {k} {name}: expected real finite values on u_range=({a!r}, {b!r}), got "
                        f"{x[bad][0]} at u={float(uu[bad][0])!r}. Restrict u_range or fix the expression."
                    )
            U1, U2, U3, d1, d2 = (x.real for x in vals)
            P = U1**2 + U2**2
            scale = max(1.0, float(np.max(P)))
            if np.min(P) <= 1e-24 * scale:
                i = int(np.argmin(P))
                raise DegenerateSurfaceError(
                    f"piece {k}: expected U1^2 + U2^2 > 0 on the domain, got {P[i]:.3g} at u={float(uu[i])!r}. "
                    "Move the profile off the z axis (the surface pinches there)."
                )
            c2 = d1**2 + d2**2
            if np.min(c2) <= 1e-24 * max(1.0, float(np.max(c2))):
                i = int(np.argmin(c2))
                raise DegenerateSurfaceError(
                    f"piece {k}: expected U1'^2 + U2'^2 > 0 (a regular profile), got {c2[i]:.3g} at u={float(uu[i])!r}. "
                    "Reparametrise the profile so that it never stops."
                )
            U3_min, U3_max = min(U3_min, float(U3.min())), max(U3_max, float(U3.max()))
            w_samples.append(WSamples.of(uu, U1, U2, d1, d2))
            ends.append((np.array([U1[0], U2[0], U3[0], d1[0], d2[0]]), np.array([U1[-1], U2[-1], U3[-1], d1[-1], d2[-1]])))
        c1_breaks = _check_junctions(pieces, ends)
        changes, sign0 = _w_sign_changes(fns, w_samples, pv)
        vv = np.linspace(*v_range, CHECK_SAMPLES)
        fv = _lambdify_v(V1, V2, param_names)
        V1, dV2, V2 = (np.broadcast_to(np.asarray(x, dtype=complex), vv.shape) for x in fv(vv, *pv))
        for name, x in (("V1", V1), ("V2'", dV2), ("V2", V2)):
            bad = ~np.isfinite(x) | (np.abs(x.imag) > 0)
            if bad.any():
                raise ExpressionError(
                    f"{name}: expected real finite values on v_range={v_range!r}, got {x[bad][0]} at "
                    f"v={vv[bad][0]!r}. Restrict v_range or fix the expression."
                )
        V1, dV2 = V1.real, dV2.real
    if np.min(dV2) <= 0:
        i = int(np.argmin(dV2))
        raise DegenerateSurfaceError(
            f"V2': expected V2' > 0 on v_range={v_range!r}, got {dV2[i]:.3g} at v={float(vv[i])!r}. "
            "Use -V2 if V2 decreases; where V2' = 0 the deformed surface is not real for any h > 0."
        )
    lo, hi = float(V1.min()), float(V1.max())
    if -U3_max <= hi and -U3_min >= lo:
        raise DegenerateSurfaceError(
            f"V1 + U3: expected no zero on the domain, got V1 in [{lo:.6g}, {hi:.6g}] and -U3 in "
            f"[{-U3_max:.6g}, {-U3_min:.6g}], which overlap. The surface degenerates where V1 = -U3: shift V1 or U3."
        )
    return DomainFacts(c1_breaks=c1_breaks, w_sign_changes=changes, w_sign0=sign0)


def _check_junctions(pieces: Sequence[Piece], ends: list[tuple[np.ndarray, np.ndarray]]) -> tuple[tuple[float, float], ...]:
    breaks = []
    for k in range(len(ends) - 1):
        left, right = ends[k][1], ends[k + 1][0]
        scale = max(1.0, float(np.max(np.abs(left[:3]))))
        jump = float(np.max(np.abs(left[:3] - right[:3])))
        if jump > 1e-9 * scale:
            raise PieceError(
                f"pieces {k} and {k + 1}: expected a continuous profile at u={pieces[k].u_range[1]!r}, "
                f"got a jump of {jump:.3g} in (U1, U2, U3). Make the pieces meet (C0)."
            )
        tl = left[3:] / np.hypot(*left[3:])
        tr = right[3:] / np.hypot(*right[3:])
        angle = float(np.arctan2(abs(tl[0] * tr[1] - tl[1] * tr[0]), float(tl @ tr)))
        if angle > 1e-9:
            breaks.append((pieces[k].u_range[1], angle))
    return tuple(breaks)


def _w_sign_changes(fns: list[Any], w_samples: list[WSamples], pv: list[float]) -> tuple[tuple[float, ...], int]:

    def w_of(k: int, x: float) -> float:
        U1, U2, _, d1, d2 = fns[k](x, *pv)
        return float(U1 * d2 - U2 * d1)

    return sign_changes(w_samples, w_of)
