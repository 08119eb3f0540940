"""The banana-shaped seedpod family (section 3 of the paper): geometry.

Three circular arcs in the z = 0 plane, the y coordinate scaled by b:

* C1, radius R1, centre (R1 / cos a1, 0), from the far point (angle pi) to
  the junction u_jun,1 = R1 a1 (angle pi - a1), where the radial line from
  the origin is tangent to C1;
* C1r, the mirror image of C1 in that tangent line, radius R1, centre
  R1 (1/cos a1 - 2 cos a1, 2 sin a1), run from angle -a1 up to -a2
  (ERRATA 6: the printed formula starts at angle 0 and is discontinuous);
* C2, radius R2 = (2 sin a1 / sin a2 - 1) R1, centre
  (x1r + (R1 + R2) cos a2, 0), from angle pi - a2 down to 0 (the x axis).

V1 = c cos v, V2 = d sin v on [-v0, v0].  R1, a1, a2, b, c, d are runtime
parameters of one generated module (``generated/banana.py``); for a1 = a2
the middle arc is empty and the two-arc module ``banana_circle`` serves.
"""

from __future__ import annotations

import math

import sympy as sp

from ..codegen import ExpressionSet
from ..errors import RangeError
from ..surface import GoursatSurface, Piece
from ..symbols import u

__all__ = ["PARAMS", "banana_arcs", "banana_surface", "builtin_expression_sets", "junctions"]

PARAMS = ("R1", "alpha1", "alpha2", "b", "c", "d")
R1, a1, a2, b, c, d = (sp.Symbol(n, real=True) for n in PARAMS)
v = sp.Symbol("v", real=True)


def _centres() -> dict[str, sp.Expr]:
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
    k = _centres()
    C1 = (k["x1"] + R1 * sp.cos(sp.pi - u / R1), b * R1 * sp.sin(sp.pi - u / R1))
    ang = -a1 + (u - k["uj1"]) / R1
    C1r = (k["x1r"] + R1 * sp.cos(ang), b * (k["y1r"] + R1 * sp.sin(ang)))
    ang2 = sp.pi - a2 - (u - k["uj2"]) / k["R2"]
    C2 = (k["x2"] + k["R2"] * sp.cos(ang2), b * k["R2"] * sp.sin(ang2))
    return (C1, C1r, C2)


def junctions(R1v: float, alpha1: float, alpha2: float) -> tuple[float, float, float]:
    """(u_jun1, u_jun2, u_cl0) for the given R1, alpha1, alpha2."""
    R2 = (2 * math.sin(alpha1) / math.sin(alpha2) - 1) * R1v
    uj1 = R1v * alpha1
    uj2 = uj1 + R1v * (alpha1 - alpha2)
    return uj1, uj2, uj2 + R2 * (math.pi - alpha2)


def _check(R1v: float, alpha1: float, alpha2: float, bv: float, cv: float, dv: float, v0: float) -> None:
    for name, x in (("R1", R1v), ("b", bv), ("c", cv), ("d", dv)):
        if not (math.isfinite(x) and x > 0):
            raise RangeError(f"banana {name}: expected a finite number > 0, got {x!r}. Give {name} > 0.")
    if not (0 < alpha2 <= alpha1 < math.pi / 2):
        raise RangeError(
            f"banana alpha1, alpha2: expected 0 < alpha2 <= alpha1 < pi/2, got alpha1={alpha1!r}, alpha2={alpha2!r}. "
            "Choose the angles in that range."
        )
    if not (0 < v0 < math.pi / 2):
        raise RangeError(f"banana v0: expected 0 < v0 < pi/2, got {v0!r}. Give v0 in (0, pi/2).")


def banana_surface(
    R1: float, alpha1: float, alpha2: float, b: float, c: float, d: float, v0: float, folds: tuple[float, ...] = ()
) -> GoursatSurface:
    """The banana GoursatSurface on u in [0, u_cl0], v in [-v0, v0].

    Examples
    --------
    >>> s = banana_surface(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94)
    >>> len(s.pieces), s.name
    (3, 'banana')
    """
    _check(R1, alpha1, alpha2, b, c, d, v0)
    uj1, uj2, ucl = junctions(R1, alpha1, alpha2)
    arcs = banana_arcs()
    params = dict(R1=R1, alpha1=alpha1, alpha2=alpha2, b=b, c=c, d=d)
    if uj2 > uj1:
        spans = ((0.0, uj1), (uj1, uj2), (uj2, ucl))
        chosen = arcs
        name = "banana"
    else:
        spans = ((0.0, uj1), (uj1, ucl))
        chosen = (arcs[0], arcs[2])
        name = "banana_circle"
    pieces = [Piece(U1=x, U2=y, U3=0, u_range=sp_) for (x, y), sp_ in zip(chosen, spans)]
    return GoursatSurface(
        pieces=pieces,
        V1=sp.Symbol("c", real=True) * sp.cos(v),
        V2=sp.Symbol("d", real=True) * sp.sin(v),
        v_range=(-v0, v0),
        folds=tuple(folds),
        params=params,
        name=name,
    )


def builtin_expression_sets() -> list[ExpressionSet]:
    """The expression sets written to ``generated/`` by scripts/generate_kernels.py."""
    three = banana_surface(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94).expression_set
    two = banana_surface(1.0, 0.7752, 0.7752, 1.0, 10.0, 10.0, 0.94).expression_set
    return [three, two]
