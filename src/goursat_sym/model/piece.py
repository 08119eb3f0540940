"""One smooth piece of a profile, and the check of a (a, b) range shared by every input."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import sympy as sp

from ..errors import RangeError
from ..symbolic.symbols import to_expr

__all__ = ["ExprLike", "Piece", "check_range"]

ExprLike = sp.Expr | str | float | int


def check_range(value: Any, what: str) -> tuple[float, float]:
    """``value`` as a pair of finite floats a < b, else RangeError naming ``what``."""
    try:
        if isinstance(value, (str, bytes)) or any(isinstance(x, (str, bytes, bool)) for x in value):
            raise TypeError(value)
        a, b = (float(x) for x in value)
    except (TypeError, ValueError):
        raise RangeError(
            f"{what}: expected a pair of finite numbers (a, b) with a < b, got {value!r}. Give e.g. {what}=(0, 1)."
        ) from None
    if not (math.isfinite(a) and math.isfinite(b)):
        raise RangeError(f"{what}: expected finite bounds, got ({a!r}, {b!r}). Give finite numbers.")
    if not a < b:
        raise RangeError(
            f"{what}: expected a < b, got ({a!r}, {b!r}). "
            + ("Swap the bounds." if a > b else "Give an interval of positive length.")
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

    U1: ExprLike
    U2: ExprLike
    U3: ExprLike = 0
    u_range: tuple[float, float] = (0.0, 1.0)

    def __post_init__(self) -> None:
        for name in ("U1", "U2", "U3"):
            expr = to_expr(getattr(self, name), name, allowed=None, forbidden=("v", "h", "eps"))
            object.__setattr__(self, name, expr)
        object.__setattr__(self, "u_range", check_range(self.u_range, "u_range"))
