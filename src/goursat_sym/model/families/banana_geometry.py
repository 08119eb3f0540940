"""The banana's expressions (SymPy, built on first use) and their text for the text key.

Three circular arcs in the z = 0 plane, the y coordinate scaled by b:

* C1, radius R1, centre (R1 / cos a1, 0), from the far point (angle pi) to
  the junction u_jun,1 = R1 a1 (angle pi - a1), where the radial line from
  the origin is tangent to C1;
* C1r, the mirror image of C1 in that tangent line, radius R1, centre
  R1 (1/cos a1 - 2 cos a1, 2 sin a1), run from angle -a1 up to -a2
  (ERRATA 6: the printed formula starts at angle 0 and is discontinuous);
* C2, radius R2 = (2 sin a1 / sin a2 - 1) R1, centre
  (x1r + (R1 + R2) cos a2, 0), from angle pi - a2 down to 0 (the x axis).

V1 = c cos v, V2 = d sin v.  Only this file decides these expressions: its
SHA-256 is in the text of every banana field (:func:`lazy_fields`), so a
process finds ``generated/banana.py`` by the text key without importing SymPy,
and an edit here gives new keys (then ``python scripts/generate_kernels.py``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..lazyexpr import LazyExpr
from ..parsing import parse_piece_field
from ..textkey import source_fingerprint

if TYPE_CHECKING:
    import sympy as sp

__all__ = ["PARAMS", "banana_arcs", "lazy_fields"]

PARAMS = ("R1", "alpha1", "alpha2", "b", "c", "d")
_SOURCE = ("model/families/banana_geometry.py",)


def _centres() -> dict[str, sp.Expr]:
    import sympy as sp

    R1, a1, a2 = (sp.Symbol(n, real=True) for n in PARAMS[:3])
    x1 = R1 / sp.cos(a1)
    x1r = R1 * (1 / sp.cos(a1) - 2 * sp.cos(a1))
    y1r = 2 * R1 * sp.sin(a1)
    R2 = (2 * sp.sin(a1) / sp.sin(a2) - 1) * R1
    x2 = x1r + (R1 + R2) * sp.cos(a2)
    uj1 = R1 * a1
    uj2 = uj1 + R1 * (a1 - a2)
    return dict(x1=x1, x1r=x1r, y1r=y1r, R2=R2, x2=x2, uj1=uj1, uj2=uj2)


def banana_arcs() -> tuple[tuple[sp.Expr, sp.Expr], ...]:
    """(U1, U2) of C1, C1r, C2 as expressions in u and the parameters."""
    import sympy as sp

    from ...symbolic.symbols import u

    R1, a1, a2, b = (sp.Symbol(n, real=True) for n in PARAMS[:4])
    k = _centres()
    C1 = (k["x1"] + R1 * sp.cos(sp.pi - u / R1), b * R1 * sp.sin(sp.pi - u / R1))
    ang = -a1 + (u - k["uj1"]) / R1
    C1r = (k["x1r"] + R1 * sp.cos(ang), b * (k["y1r"] + R1 * sp.sin(ang)))
    ang2 = sp.pi - a2 - (u - k["uj2"]) / k["R2"]
    C2 = (k["x2"] + k["R2"] * sp.cos(ang2), b * k["R2"] * sp.sin(ang2))
    return (C1, C1r, C2)


#: The arcs of each module: three for ``banana``, C1 and C2 for ``banana_circle`` (alpha1 = alpha2).
ARCS = {"banana": (0, 1, 2), "banana_circle": (0, 2)}


def piece_field(name: str, k: int, field: str) -> Any:
    """U1, U2 or U3 of piece k of the module ``name``, as :class:`~..piece.Piece` parses it."""
    if field == "U3":
        return parse_piece_field(0, "U3")
    arc = banana_arcs()[ARCS[name][k]]
    return parse_piece_field(arc[0] if field == "U1" else arc[1], field)


def meridian_field(field: str) -> Any:
    """V1 = c cos v or V2 = d sin v."""
    import sympy as sp

    v = sp.Symbol("v", real=True)
    return sp.Symbol("c", real=True) * sp.cos(v) if field == "V1" else sp.Symbol("d", real=True) * sp.sin(v)


def lazy_fields(name: str) -> tuple[list[tuple[LazyExpr, LazyExpr, LazyExpr]], LazyExpr, LazyExpr]:
    """(U1, U2, U3) per piece and V1, V2 of the module ``name``, unparsed, with texts naming this file."""
    tag = f"builtin:{source_fingerprint(_SOURCE)}:{name}"
    pieces = []
    for k in range(len(ARCS[name])):
        U1, U2, U3 = (LazyExpr(f"{tag}:piece{k}:{f}", piece_field, name, k, f) for f in ("U1", "U2", "U3"))
        pieces.append((U1, U2, U3))
    V1, V2 = (LazyExpr(f"{tag}:{f}", meridian_field, f) for f in ("V1", "V2"))
    return pieces, V1, V2
