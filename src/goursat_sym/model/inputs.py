"""Normalising the user's inputs of a GoursatSurface: parameters, pieces, folds (typed errors)."""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import sympy as sp

from ..errors import (
    ExpressionError,
    FoldError,
    MissingParameterError,
    ParameterValueError,
    PieceError,
    RangeError,
    UnknownSymbolError,
    UnusedParameterWarning,
)
from ..symbolic.symbols import check_param_name, u
from .piece import Piece

__all__ = ["normalise_params", "normalise_pieces", "normalise_folds", "warn_unused_params"]


def normalise_params(params: Any) -> dict[str, float]:
    """Parameter names (checked) -> finite float values, in sorted order."""
    if not isinstance(params, Mapping):
        raise MissingParameterError(
            f"params: expected a mapping name -> float, got {type(params).__name__}. Give params={{'a': 1.0}}."
        )
    out: dict[str, float] = {}
    for k in sorted(params):
        check_param_name(k)
        raw = params[k]
        try:
            val = float(raw)
        except (TypeError, ValueError):
            raise ParameterValueError(
                f"params[{k!r}]: expected a real number, got {raw!r}. Give a float."
            ) from None
        if not math.isfinite(val):
            raise ParameterValueError(f"params[{k!r}]: expected a finite number, got {val!r}. Give a finite value.")
        out[k] = val
    return out


def normalise_pieces(pieces_in: Sequence[Piece] | None, U1: Any, U2: Any, U3: Any, u_range: Any,
                     psyms: list[sp.Symbol]) -> tuple[Piece, ...]:
    """The contiguous pieces, from ``pieces`` or from a single (U1, U2, U3, u_range); symbols rebound to the parameters."""
    if pieces_in is not None:
        if U1 is not None or U2 is not None or u_range is not None:
            raise PieceError(
                "pieces: expected either pieces=[...] or U1, U2, U3, u_range, got both. Give only one of them."
            )
        pieces = tuple(pieces_in)
        if not pieces or not all(isinstance(p, Piece) for p in pieces):
            raise PieceError(
                f"pieces: expected a non-empty list of gs.Piece, got {pieces_in!r}. Build pieces with gs.Piece(...)."
            )
    else:
        if U1 is None or U2 is None:
            raise ExpressionError("U1, U2: expected expressions of u, got None. Give U1=..., U2=... or pieces=[...].")
        if u_range is None:
            raise RangeError("u_range: expected a pair (a, b), got None. Give u_range=(a, b).")
        pieces = (Piece(U1=U1, U2=U2, U3=U3, u_range=u_range),)
    allowed = {u, *psyms}
    names = {s.name for s in psyms}
    for k, p in enumerate(pieces):
        for n in ("U1", "U2", "U3"):
            expr = getattr(p, n)
            unknown = sorted(s.name for s in expr.free_symbols if s.name not in names and s != u)
            if unknown:
                raise UnknownSymbolError(
                    f"piece {k} {n}: expected only u and the parameters {sorted(names)}, got {unknown} in {expr}. "
                    "Add them to params=... with values, or fix the expression."
                )
            rebind = {s: sp.Symbol(s.name, real=True) for s in expr.free_symbols if s not in allowed}
            if rebind:
                rebound = dict(U1=p.U1, U2=p.U2, U3=p.U3)
                rebound[n] = expr.xreplace(rebind)
                p = Piece(**rebound, u_range=p.u_range)
                pieces = pieces[:k] + (p,) + pieces[k + 1 :]
    for k in range(len(pieces) - 1):
        b, a = pieces[k].u_range[1], pieces[k + 1].u_range[0]
        scale = max(1.0, abs(a), abs(b))
        if abs(a - b) > 1e-12 * scale:
            kind = "a gap" if a > b else "an overlap"
            raise PieceError(
                f"pieces {k} and {k + 1}: expected contiguous u ranges, got {kind} "
                f"(piece {k} ends at {b!r}, piece {k + 1} starts at {a!r}). Make each piece start where the last ends."
            )
    return pieces


def normalise_folds(folds: Any, u_range: tuple[float, float]) -> tuple[float, ...]:
    """Fold positions: finite, strictly increasing, strictly inside ``u_range``."""
    try:
        if isinstance(folds, (str, bytes)):
            raise TypeError(folds)
        fl = tuple(float(x) for x in folds)
    except (TypeError, ValueError):
        raise FoldError(
            f'folds: expected a sequence of numbers or "tangent", got {folds!r}. '
            'Give folds=(u1, u2, ...), or folds="tangent" for folds where w changes sign.'
        ) from None
    a, b = u_range
    for x in fl:
        if not (math.isfinite(x) and a < x < b):
            raise FoldError(
                f"folds: expected positions strictly inside u_range=({a!r}, {b!r}), got {x!r}. "
                "Move the fold inside the range or drop it."
            )
    if any(y <= x for x, y in zip(fl, fl[1:])):
        raise FoldError(
            f"folds: expected strictly increasing positions, got {fl!r}. Sort them and remove duplicates."
        )
    return fl


def warn_unused_params(params: Mapping[str, float], pieces: Sequence[Piece], V1: sp.Expr, V2: sp.Expr) -> None:
    """A value for a parameter that no expression uses is almost always a typo: say so."""
    used = {x.name for p in pieces for e in (p.U1, p.U2, p.U3) for x in e.free_symbols}
    used |= {x.name for e in (V1, V2) for x in e.free_symbols}
    unused = sorted(set(params) - used)
    if unused:
        warnings.warn(
            f"GoursatSurface: params {unused} are given values but no expression uses them (U1..V2 use "
            f"{sorted(used - {'u', 'v'})}). Check the spelling, or drop them from params.",
            UnusedParameterWarning, stacklevel=5)
