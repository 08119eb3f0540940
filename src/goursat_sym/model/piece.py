"""One smooth piece of a profile, and the check of a (a, b) range shared by every input.

A piece given as text (strings and numbers) that an earlier process parsed
already (a marker in the cache index, :func:`piece_marker`) keeps its text and
is parsed when a field is first read (:mod:`.lazyexpr`); any other is parsed
at construction, so a bad expression raises here as always.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Union

import numpy as np

from ..codegen.index import marked
from ..codegen.store import toolchain
from ..errors import RangeError, in_field
from .lazyexpr import ExprField, LazyExpr, raw_field
from .parsing import parse_piece_field
from .textkey import parser_fingerprint, text_of, texts_of

if TYPE_CHECKING:
    import sympy as sp

__all__ = ["ExprLike", "Piece", "check_range", "piece_marker"]

ExprLike = Union["sp.Expr", str, float, int]
_FIELDS = ("U1", "U2", "U3")

#: Largest |bound| of a u or v range.  Beyond it the squares of a coordinate and of the range's width
#: (which the expressions, the quadrature maps and the domain checks form) overflow, or come within a
#: factor 1e8 of it: such a range gives inf or NaN, not a surface.
MAX_BOUND = 1e150


def check_range(value: Any, what: str) -> tuple[float, float]:
    """``value`` as a pair of finite floats a < b with |a|, |b| <= :data:`MAX_BOUND`, else RangeError naming ``what``
    (its ``field``)."""
    try:
        if isinstance(value, (str, bytes)) or any(isinstance(x, (str, bytes, bool, np.bool_, complex)) for x in value):
            raise TypeError(value)
        a, b = (float(x) for x in value)
    except (TypeError, ValueError, OverflowError):
        raise RangeError(
            f"{what}: expected a pair of finite numbers (a, b) with a < b, got {value!r}. Give e.g. {what}=(0, 1).",
            field=what,
        ) from None
    if not (math.isfinite(a) and math.isfinite(b)):
        raise RangeError(f"{what}: expected finite bounds, got ({a!r}, {b!r}). Give finite numbers.", field=what)
    if max(abs(a), abs(b)) > MAX_BOUND:
        raise RangeError(
            f"{what}: expected bounds within +-{MAX_BOUND:g} (squares of the coordinate and of the width must stay "
            f"finite), got ({a!r}, {b!r}). Rescale the coordinate (e.g. u -> u/L in the expressions) or narrow {what}.",
            field=what,
        )
    if not a < b:
        raise RangeError(
            f"{what}: expected a < b, got ({a!r}, {b!r}). "
            + ("Swap the bounds." if a > b else "Give an interval of positive length."),
            field=what,
        )
    return (a, b)


@dataclass(frozen=True)
class Piece:
    """One smooth piece of the profile: U1, U2, U3 on ``u_range``.

    Parameters
    ----------
    U1, U2 : sympy.Expr or str
        The profile curve (U1(u), U2(u)) in the z = 0 plane.
    U3 : sympy.Expr or str, default 0
        The third generating function (offsets the surface along Gamma).
    u_range : (float, float)
        The u interval of this piece; pieces must be contiguous.

    Examples
    --------
    >>> Piece(U1="2 + cos(u)", U2="sin(u)", u_range=(0, 1)).U1
    cos(u) + 2
    """

    U1: ExprLike = ExprField()
    U2: ExprLike = ExprField()
    U3: ExprLike = ExprField(0)
    u_range: tuple[float, float] = (0.0, 1.0)

    def __post_init__(self) -> None:
        raws = [raw_field(self, n) for n in _FIELDS]
        lazy = all(isinstance(r, LazyExpr) for r in raws) or ((key := piece_marker(raws)) is not None and marked(key))
        for name, raw in zip(_FIELDS, raws):
            if isinstance(raw, LazyExpr):
                continue
            text = text_of(raw)
            with in_field(name):  # an error's field: the entry that was parsed
                if text is None:  # a SymPy expression (or something to refuse): parse now
                    object.__setattr__(self, name, parse_piece_field(raw, name))
                    continue
                expr = LazyExpr(text, parse_piece_field, raw, name)
                if not lazy:
                    _ = expr.value  # parse now: a bad expression raises here
            object.__setattr__(self, name, expr)
        object.__setattr__(self, "u_range", check_range(self.u_range, "u_range"))


def piece_marker(raws: list[Any]) -> str | None:
    """The index key that marks the text of (U1, U2, U3) as parsed before; None when one has no text."""
    texts = texts_of(raws)
    if texts is None:
        return None
    blob = "\n".join(["piece-marker 1", parser_fingerprint(), toolchain()[0], *texts])
    return hashlib.sha256(blob.encode()).hexdigest()
