"""Normalising the user's inputs of a GoursatSurface: parameters, pieces, folds (typed errors).

Pieces are normalised on one of two routes: ``lazy`` (the text key found the
module, so the text parsed and passed these checks in an earlier process:
nothing is parsed) or eager (parsed now, SymPy, with the same errors as
always).  Both give pieces whose fields carry their text (:mod:`.lazyexpr`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from ..errors import (
    ExpressionError,
    FoldError,
    MissingParameterError,
    ParameterValueError,
    PieceError,
    RangeError,
    UnknownSymbolError,
    UnusedParameterWarning,
    in_field,
    join_field,
)
from ..symbolic.names import check_param_name
from ..warn import warn
from .lazyexpr import LazyExpr, raw_field
from .parsing import parse_bound_piece_field, parse_meridian_field, parse_piece_field
from .piece import Piece
from .textkey import text_of

__all__ = [
    "normalise_params",
    "piece_paths",
    "given_pieces",
    "normalise_pieces",
    "normalise_meridian",
    "normalise_folds",
    "used_params",
    "warn_unused_params",
]

#: A piece as given: (U1, U2, U3, u_range), the expressions as stored (LazyExpr, SymPy, str or number).
RawPiece = tuple[Any, Any, Any, Any]


def normalise_params(params: Any) -> dict[str, float]:
    """Parameter names (checked) -> finite float values, in sorted order."""
    if not isinstance(params, Mapping):
        raise MissingParameterError(
            f"params: expected a mapping name -> float, got {type(params).__name__}. Give params={{'a': 1.0}}.",
            field="params",
        )
    out: dict[str, float] = {}
    for k in sorted(params):
        with in_field(f"params.{k}"):
            check_param_name(k)
        raw = params[k]
        try:
            val = float(raw)
        except (TypeError, ValueError):
            raise ParameterValueError(
                f"params[{k!r}]: expected a real number, got {raw!r}. Give a float.", field=f"params.{k}"
            ) from None
        if not math.isfinite(val):
            raise ParameterValueError(
                f"params[{k!r}]: expected a finite number, got {val!r}. Give a finite value.", field=f"params.{k}"
            )
        out[k] = val
    return out


def piece_paths(n: int, single: bool) -> tuple[str, ...]:
    """The ``field`` prefix of each piece: ``pieces[k]``, or ``""`` for the one piece of the U1, U2, U3 form."""
    return ("",) if single else tuple(f"pieces[{k}]" for k in range(n))


def given_pieces(pieces_in: Sequence[Piece] | None, U1: Any, U2: Any, U3: Any, u_range: Any) -> list[RawPiece]:
    """The pieces as given, from ``pieces`` or from a single (U1, U2, U3, u_range): their shape checked only."""
    if pieces_in is not None:
        if U1 is not None or U2 is not None or u_range is not None:
            raise PieceError(
                "pieces: expected either pieces=[...] or U1, U2, U3, u_range, got both. Give only one of them.",
                field="pieces",
            )
        pieces = tuple(pieces_in)
        if not pieces or not all(isinstance(p, Piece) for p in pieces):
            raise PieceError(
                f"pieces: expected a non-empty list of gs.Piece, got {pieces_in!r}. Build pieces with gs.Piece(...).",
                field="pieces",
            )
        return [(raw_field(p, "U1"), raw_field(p, "U2"), raw_field(p, "U3"), p.u_range) for p in pieces]
    if U1 is None or U2 is None:
        raise ExpressionError(
            "U1, U2: expected expressions of u, got None. Give U1=..., U2=... or pieces=[...].",
            field="U1" if U1 is None else "U2",
        )
    if u_range is None:
        raise RangeError("u_range: expected a pair (a, b), got None. Give u_range=(a, b).", field="u_range")
    return [(U1, U2, U3, u_range)]


def _bound(raw: Any, what: str, names: tuple[str, ...], lazy: bool) -> Any:
    """A surface's piece field: its symbols bound to the real parameters (parsed now unless ``lazy``)."""
    if isinstance(raw, LazyExpr) and raw.make is parse_bound_piece_field and raw.args[1:] == (what, names):
        return raw  # a field of a surface with these parameters already (with_params, flipped)
    text = text_of(raw)
    if text is None:  # a SymPy expression: no text to keep
        return parse_bound_piece_field(raw, what, names)
    expr = LazyExpr(text, parse_bound_piece_field, raw, what, names)
    if not lazy:
        _ = expr.value
    return expr


def normalise_pieces(
    raws: Sequence[RawPiece], names: tuple[str, ...], lazy: bool, paths: Sequence[str] | None = None
) -> tuple[Piece, ...]:
    """The contiguous pieces, their symbols bound to the parameters ``names``.

    Eager (``lazy=False``): each piece is parsed (as :class:`Piece` does) and
    its symbols checked against the parameters.  Lazy: only the ranges.
    ``paths`` prefix the ``field`` of an error in piece k (:func:`piece_paths`; default ``pieces[k]``).
    """
    paths = tuple(paths) if paths is not None else piece_paths(len(raws), single=False)

    def given_field(raw: Any, what: str) -> Any:
        if lazy and not isinstance(raw, LazyExpr) and (text := text_of(raw)) is not None:
            return LazyExpr(text, parse_piece_field, raw, what)
        return raw

    given = []
    for r, path in zip(raws, paths):
        with in_field(path):
            given.append(
                Piece(U1=given_field(r[0], "U1"), U2=given_field(r[1], "U2"), U3=given_field(r[2], "U3"), u_range=r[3])
            )
    if not lazy:
        allowed = set(names) | {"u"}
        for k, p in enumerate(given):
            for n in ("U1", "U2", "U3"):
                expr = getattr(p, n)
                unknown = sorted(s.name for s in expr.free_symbols if s.name not in allowed)
                if unknown:
                    raise UnknownSymbolError(
                        f"piece {k} {n}: expected only u and the parameters {sorted(names)}, got {unknown} in {expr}. "
                        "Add them to params=... with values, or fix the expression.",
                        field=join_field(paths[k], n),
                    )
    pieces = []
    for p, path in zip(given, paths):
        bound = {}
        for n in ("U1", "U2", "U3"):
            with in_field(join_field(path, n)):
                bound[n] = _bound(raw_field(p, n), n, names, lazy)
        pieces.append(Piece(**bound, u_range=p.u_range))
    for k in range(len(pieces) - 1):
        b, a = pieces[k].u_range[1], pieces[k + 1].u_range[0]
        scale = max(1.0, abs(a), abs(b))
        if abs(a - b) > 1e-12 * scale:
            kind = "a gap" if a > b else "an overlap"
            raise PieceError(
                f"pieces {k} and {k + 1}: expected contiguous u ranges, got {kind} "
                f"(piece {k} ends at {b!r}, piece {k + 1} starts at {a!r}). Make each piece start where the last ends.",
                field=join_field(paths[k + 1], "u_range"),
            )
    return tuple(pieces)


def normalise_meridian(raw: Any, what: str, names: tuple[str, ...], lazy: bool) -> Any:
    """V1 or V2 (parsed now unless ``lazy``); None raises ExpressionError."""
    if raw is None:
        raise ExpressionError(
            f"{what}: expected an expression of v, got None. Give {what}=..., e.g. 'cos(v)'.", field=what
        )
    if isinstance(raw, LazyExpr) and raw.make is parse_meridian_field and raw.args[1:] == (what, names):
        return raw
    text = text_of(raw)
    with in_field(what):
        if text is None:
            return parse_meridian_field(raw, what, names)
        expr = LazyExpr(text, parse_meridian_field, raw, what, names)
        if not lazy:
            _ = expr.value
    return expr


def normalise_folds(folds: Any, u_range: tuple[float, float]) -> tuple[float, ...]:
    """Fold positions: finite, strictly increasing, strictly inside ``u_range``."""
    try:
        if isinstance(folds, (str, bytes)):
            raise TypeError(folds)
        fl = tuple(float(x) for x in folds)
    except (TypeError, ValueError):
        raise FoldError(
            f'folds: expected a sequence of numbers or "tangent", got {folds!r}. '
            'Give folds=(u1, u2, ...), or folds="tangent" for folds where w changes sign.',
            field="folds",
        ) from None
    a, b = u_range
    for x in fl:
        if not (math.isfinite(x) and a < x < b):
            raise FoldError(
                f"folds: expected positions strictly inside u_range=({a!r}, {b!r}), got {x!r}. "
                "Move the fold inside the range or drop it.",
                field="folds",
            )
    if any(y <= x for x, y in zip(fl, fl[1:])):
        raise FoldError(
            f"folds: expected strictly increasing positions, got {fl!r}. Sort them and remove duplicates.",
            field="folds",
        )
    return fl


def used_params(pieces: Sequence[Piece], V1: Any, V2: Any, names: Sequence[str]) -> list[str]:
    """The parameters among ``names`` that some expression uses (parses)."""
    exprs: list[Any] = [e for p in pieces for e in (p.U1, p.U2, p.U3)]  # a Piece field reads as a SymPy expression
    used = {x.name for e in exprs for x in e.free_symbols}
    used |= {x.name for e in (V1, V2) for x in e.free_symbols}
    return sorted(n for n in names if n in used)


def warn_unused_params(params: Mapping[str, float], used: Sequence[str]) -> None:
    """A value for a parameter that no expression uses is almost always a typo: say so."""
    unused = sorted(set(params) - set(used))
    if unused:
        warn(
            f"GoursatSurface: params {unused} are given values but no expression uses them (U1..V2 use "
            f"{sorted(used)}). Check the spelling, or drop them from params.",
            UnusedParameterWarning,
        )
