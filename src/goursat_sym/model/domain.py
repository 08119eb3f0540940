"""Sampled checks of a surface's domain, on values from lambdified expressions or from the shape kernels.

On 2049 samples per piece and along v: real finite values, U1^2 + U2^2 > 0, a
regular profile, V2' > 0, V1 + U3 != 0, C0 junctions; the same samples give the
C1 breaks at junctions and the sign changes of w = U1 U2' - U2 U1'
(:mod:`.rest_shape`).

The values come from :func:`lambdified` (NumPy functions SymPy writes from the
expressions: a surface parsed in this process, before any kernel exists) or
from :func:`from_kernels` (the generated ``profile`` and ``meridian`` kernels: a
surface whose module was found from its text, no SymPy).  Both evaluate the
same functions; they may differ in the last bit, and so may the refined sign
changes of w (``folds="tangent"``: a process that parsed the surface first and
one that found its module agree to ~1e-15).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import DegenerateSurfaceError, ExpressionError, PieceError, join_field
from .rest_shape import WSamples, sign_changes

if TYPE_CHECKING:
    import sympy as sp

    from ..runtime.kernels import Kernels
    from .piece import Piece

__all__ = ["CHECK_SAMPLES", "DomainFacts", "check_domain", "lambdified", "from_kernels"]

#: (piece k, u) -> (U1, U2, U3, U1', U2'): arrays for an array u, numbers for a float.
PieceValues = Callable[[int, Any], Sequence[Any]]
#: v -> (V1, V2', V2).
MeridianValues = Callable[[np.ndarray], Sequence[Any]]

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
    import sympy as sp

    from ..symbolic.symbols import u

    psyms = [sp.Symbol(n, real=True) for n in names]
    return sp.lambdify((u, *psyms), [U1, U2, U3, sp.diff(U1, u), sp.diff(U2, u)], modules=_MODULES)


#: NumPy, and the derivative of sign (of Abs, Max, Min) as 0 off the kink, as the kernels print it.
_MODULES = [{"DiracDelta": lambda x, *k: np.zeros_like(x)}, "numpy"]


@lru_cache(maxsize=256)
def _lambdify_v(V1: sp.Expr, V2: sp.Expr, names: tuple[str, ...]) -> Any:
    """NumPy functions (V1, V2', V2) of (v, *params), cached."""
    import sympy as sp

    from ..symbolic.symbols import v

    psyms = [sp.Symbol(n, real=True) for n in names]
    return sp.lambdify((v, *psyms), [V1, sp.diff(V2, v), V2], modules=_MODULES)


def lambdified(
    pieces: Sequence[Piece],
    V1: sp.Expr,
    V2: sp.Expr,
    param_names: tuple[str, ...],
    param_values: Sequence[float] | np.ndarray,
) -> tuple[PieceValues, MeridianValues]:
    """The check values from the expressions (SymPy's ``lambdify``)."""
    pv = list(param_values)
    fns = [_lambdify_piece(p.U1, p.U2, p.U3, param_names) for p in pieces]
    fv = _lambdify_v(V1, V2, param_names)
    return (lambda k, x: fns[k](x, *pv)), (lambda x: fv(x, *pv))


def from_kernels(kernels: Kernels, params: np.ndarray) -> tuple[PieceValues, MeridianValues]:
    """The check values from the generated ``profile`` and ``meridian`` kernels (no SymPy)."""
    cols = [kernels.column("profile", c) for c in ("U1", "U2", "U3", "U1_1", "U2_1")]
    mcols = [kernels.column("meridian", c) for c in ("V1", "V2_1", "V2")]

    at_point: dict[int, Callable[[float], np.ndarray]] = {}  # piece -> its one-point profile (root finders)

    def piece_values(k: int, x: Any) -> Sequence[Any]:
        if np.ndim(x) == 0:
            if k not in at_point:
                at_point[k] = kernels.at_point("profile", params, pid=k)
            row = at_point[k](float(x))
            return [float(row[c]) for c in cols]
        xx = np.asarray(x, dtype=np.float64)
        out = kernels("profile", params, xx, pid=np.full(xx.shape, k, dtype=np.int64))
        return [out[:, c] for c in cols]

    def meridian_values(x: np.ndarray) -> Sequence[Any]:
        out = kernels("meridian", params, x, np.zeros_like(x))
        return [out[:, c] for c in mcols]

    return piece_values, meridian_values


def check_domain(
    piece_ranges: Sequence[tuple[float, float]],
    v_range: tuple[float, float],
    values: tuple[PieceValues, MeridianValues],
    paths: Sequence[str] | None = None,
) -> DomainFacts:
    """Sampled checks: real and finite values, P > 0, |U'| > 0, V2' > 0, V1 + U3 != 0, C0 junctions.

    ``values`` from :func:`lambdified` or :func:`from_kernels`.  Also finds the
    sign changes of w (:attr:`DomainFacts.w_sign_changes`) on the same samples.
    ``paths``: the ``field`` prefix of each piece in an error (default ``pieces[k]``; ``""`` for the one
    piece of the U1, U2, U3 form); a refusal of V1 + U3 together has no field.
    """
    paths = tuple(paths) if paths is not None else tuple(f"pieces[{k}]" for k in range(len(piece_ranges)))
    piece_values, meridian_values = values
    U3_min, U3_max = math.inf, -math.inf
    ends: list[tuple[np.ndarray, np.ndarray]] = []
    w_samples: list[WSamples] = []
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)  # numeric noise only: a KernelCacheWarning still shows
        for k, (a, b) in enumerate(piece_ranges):
            uu = np.linspace(a, b, CHECK_SAMPLES)
            vals = []
            for name, x in zip(("U1", "U2", "U3", "U1'", "U2'"), piece_values(k, uu)):
                real, bad = _real_samples(x, uu.shape)
                if bad is not None:
                    raise ExpressionError(
                        f"piece {k} {name}: expected real finite values on u_range=({a!r}, {b!r}), got "
                        f"{bad[1]} at u={float(uu[bad[0]])!r}. Restrict u_range or fix the expression.",
                        field=join_field(paths[k], name.rstrip("'")),
                    )
                vals.append(real)
            U1, U2, U3, d1, d2 = vals
            P = U1**2 + U2**2
            scale = max(1.0, float(np.max(P)))
            if np.min(P) <= 1e-24 * scale:
                i = int(np.argmin(P))
                raise DegenerateSurfaceError(
                    f"piece {k}: expected U1^2 + U2^2 > 0 on the domain, got {P[i]:.3g} at u={float(uu[i])!r}. "
                    "Move the profile off the z axis (the surface pinches there).",
                    field=paths[k] or None,
                )
            c2 = d1**2 + d2**2
            if np.min(c2) <= 1e-24 * max(1.0, float(np.max(c2))):
                i = int(np.argmin(c2))
                raise DegenerateSurfaceError(
                    f"piece {k}: expected U1'^2 + U2'^2 > 0 (a regular profile), got {c2[i]:.3g} "
                    f"at u={float(uu[i])!r}. "
                    "Reparametrise the profile so that it never stops.",
                    field=paths[k] or None,
                )
            U3_min, U3_max = min(U3_min, float(U3.min())), max(U3_max, float(U3.max()))
            w_samples.append(WSamples.of(uu, U1, U2, d1, d2))
            ends.append(
                (np.array([U1[0], U2[0], U3[0], d1[0], d2[0]]), np.array([U1[-1], U2[-1], U3[-1], d1[-1], d2[-1]]))
            )
        c1_breaks = _check_junctions(piece_ranges, ends, paths)
        changes, sign0 = _w_sign_changes(piece_values, w_samples)
        vv = np.linspace(*v_range, CHECK_SAMPLES)
        mvals = []
        for name, x in zip(("V1", "V2'", "V2"), meridian_values(vv)):
            real, bad = _real_samples(x, vv.shape)
            if bad is not None:
                raise ExpressionError(
                    f"{name}: expected real finite values on v_range={v_range!r}, got {bad[1]} at "
                    f"v={vv[bad[0]]!r}. Restrict v_range or fix the expression.",
                    field=name.rstrip("'"),
                )
            mvals.append(real)
        V1, dV2 = mvals[0], mvals[1]
    _check_meridian_slope(dV2, vv, v_range)
    lo, hi = float(V1.min()), float(V1.max())
    if -U3_max <= hi and -U3_min >= lo:
        raise DegenerateSurfaceError(
            f"V1 + U3: expected no zero on the domain, got V1 in [{lo:.6g}, {hi:.6g}] and -U3 in "
            f"[{-U3_max:.6g}, {-U3_min:.6g}], which overlap. The surface degenerates where V1 = -U3: shift V1 or U3."
        )  # V1 and U3 together: no one field
    return DomainFacts(c1_breaks=c1_breaks, w_sign_changes=changes, w_sign0=sign0)


def _real_samples(x: Any, shape: tuple[int, ...]) -> tuple[np.ndarray, tuple[int, Any] | None]:
    """The samples as real floats of ``shape``, and ``(index, value)`` of the first that is not real and finite.

    Real arrays (the kernels' columns, most lambdified functions) are checked as they are; complex
    or object ones (an expression with ``I`` in it) for a zero imaginary part as well.
    """
    a = np.asarray(x)
    if a.dtype.kind in "fiub":
        vals = np.broadcast_to(a.astype(np.float64, copy=False), shape)
        bad = ~np.isfinite(vals)
    else:
        vals = np.broadcast_to(np.asarray(a, dtype=complex), shape)
        bad = ~np.isfinite(vals) | (np.abs(vals.imag) > 0)
    if bad.any():
        i = int(np.argmax(bad))
        return vals.real, (i, vals[i])
    return vals.real, None


#: V2' at most this fraction of its largest value counts as zero (rounding: cos(pi/2) = 6e-17).
V2_SLOPE_RTOL = 1e-12


def _check_meridian_slope(dV2: np.ndarray, vv: np.ndarray, v_range: tuple[float, float]) -> None:
    """V2' > 0 on the samples, and not zero to rounding anywhere (an end included): DegenerateSurfaceError.

    Where V2' = 0, V2'^2 - h V1'^2 < 0 for every h > 0 unless V1' = 0 too, so h_max
    would be 0 (or a rounding residue such as 1.5e-32).
    """
    i = int(np.argmin(dV2))
    if dV2[i] <= 0:
        raise DegenerateSurfaceError(
            f"V2': expected V2' > 0 on v_range={v_range!r}, got {dV2[i]:.3g} at v={float(vv[i])!r}. "
            "Use -V2 if V2 decreases; where V2' = 0 the deformed surface is not real for any h > 0.",
            field="V2",
        )
    top = float(np.max(dV2))
    if dV2[i] <= V2_SLOPE_RTOL * top:
        where = (
            f"the v end v={float(vv[i])!r} (v_range[{0 if i == 0 else 1}])"
            if i in (0, vv.size - 1)
            else f"v={float(vv[i])!r}"
        )
        raise DegenerateSurfaceError(
            f"V2': expected V2' > 0 on v_range={v_range!r}, got V2' = {dV2[i]:.3g} (zero to rounding, "
            f"<= {V2_SLOPE_RTOL:g} max V2' = {top:.3g}) at {where}. Where V2' = 0 the deformed surface is not real "
            "for any h > 0 (h_max would be 0): narrow v_range to stop short of that point.",
            field="V2",
        )


def _check_junctions(
    piece_ranges: Sequence[tuple[float, float]], ends: list[tuple[np.ndarray, np.ndarray]], paths: Sequence[str]
) -> tuple[tuple[float, float], ...]:
    breaks = []
    for k in range(len(ends) - 1):
        left, right = ends[k][1], ends[k + 1][0]
        scale = max(1.0, float(np.max(np.abs(left[:3]))))
        jump = float(np.max(np.abs(left[:3] - right[:3])))
        if jump > 1e-9 * scale:
            raise PieceError(
                f"pieces {k} and {k + 1}: expected a continuous profile at u={piece_ranges[k][1]!r}, "
                f"got a jump of {jump:.3g} in (U1, U2, U3). Make the pieces meet (C0).",
                field=paths[k + 1],
            )
        tl = left[3:] / np.hypot(*left[3:])
        tr = right[3:] / np.hypot(*right[3:])
        angle = float(np.arctan2(abs(tl[0] * tr[1] - tl[1] * tr[0]), float(tl @ tr)))
        if angle > 1e-9:
            breaks.append((piece_ranges[k][1], angle))
    return tuple(breaks)


def _w_sign_changes(piece_values: PieceValues, w_samples: list[WSamples]) -> tuple[tuple[float, ...], int]:

    def w_of(k: int, x: float) -> float:
        U1, U2, _, d1, d2 = piece_values(k, x)
        return float(U1 * d2 - U2 * d1)

    return sign_changes(w_samples, w_of)
