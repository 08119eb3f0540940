"""Symbolic proofs: Goursat's theorem in general and the isometry of one surface.

``verify_goursat_theorem()`` works on undefined functions U1(u), ..., V2(v)
with eps^2 = 1: E, F, G do not depend on h and M = 0 identically.
``verify_isometry(pieces, V1, V2)`` repeats the proof on the user's
expressions (each piece (U1, U2, U3)), and raises :class:`~goursat_sym.errors.IsometryError` with the
simplified non-zero difference when it fails.  The ``inputs`` argument
takes another deformation rule (a function Profile -> FrameInputs), which is
how the tests check that a family not of Goursat form is rejected.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import sympy as sp

from ..errors import IsometryError
from . import derive
from .symbols import h

__all__ = ["simplify_zero", "verify_goursat_theorem", "verify_isometry", "isometry_differences"]

Rule = Callable[[derive.Profile], derive.FrameInputs]


def simplify_zero(expr: sp.Expr) -> sp.Expr:
    """Simplify an expression expected to vanish: eps^2 = 1, common denominator, expand, then simplify.

    First the numerator of the common fraction alone, with eps^2 = 1: when it vanishes, so does the
    expression, and the denominator is never expanded (seconds on a banana's arcs).
    """
    t = sp.together(expr)
    if derive.reduce_eps(sp.numer(t)) == 0:
        return sp.Integer(0)
    e = derive.reduce_eps(t)
    num = sp.expand(sp.numer(sp.together(e)))
    num = derive.reduce_eps(num)
    if num == 0:
        return sp.Integer(0)
    s = sp.simplify(num)
    if s == 0:
        return sp.Integer(0)
    return sp.simplify(e)


def isometry_differences(p: derive.Profile, rule: Rule = derive.deformed_inputs) -> dict[str, sp.Expr]:
    """Simplified E(h) - E(0), F(h) - F(0), G(h) - G(0) and det(S_uv, S_u, S_v)."""
    g = derive.derive_geometry(p, rule(p))
    out = {n: simplify_zero(getattr(g, n) - getattr(g, n).subs(h, 0)) for n in ("E", "F", "G")}
    out["M"] = simplify_zero(g.det_uv)
    return out


def _raise_if_nonzero(diffs: dict[str, sp.Expr], where: str) -> dict[str, sp.Expr]:
    bad = {k: d for k, d in diffs.items() if d != 0}
    if bad:
        shown = "; ".join(f"{k}(h) - {k}(0) = {d}" if k != "M" else f"M numerator = {d}" for k, d in bad.items())
        raise IsometryError(
            f"{where}: expected E, F, G independent of h and M = 0, got {shown}. "
            "The surface is not of Goursat form (or the derivation is wrong)."
        )
    return diffs


def verify_goursat_theorem(rule: Rule = derive.deformed_inputs, u3_zero: bool = False) -> dict[str, sp.Expr]:
    """Prove E, F, G independent of h and M = 0 for arbitrary U1, U2, U3, V1, V2 and eps^2 = 1.

    Returns the simplified differences (all zero) or raises IsometryError.

    Examples
    --------
    >>> verify_goursat_theorem()
    {'E': 0, 'F': 0, 'G': 0, 'M': 0}
    """
    p = derive.general_profile(u3_zero)
    return _raise_if_nonzero(isometry_differences(p, rule), "Goursat theorem")


def verify_isometry(
    pieces: Sequence[tuple[sp.Expr, sp.Expr, sp.Expr]], V1: sp.Expr, V2: sp.Expr, rule: Rule = derive.deformed_inputs
) -> dict[str, sp.Expr]:
    """The same proof on concrete expressions, piece by piece: ``pieces`` holds (U1, U2, U3) triples.

    Examples
    --------
    >>> from goursat_sym.symbolic.symbols import u, v
    >>> verify_isometry([(2 + sp.cos(u), sp.sin(u), sp.Integer(0))], sp.cos(v), 2 * sp.sin(v))
    {'E': 0, 'F': 0, 'G': 0, 'M': 0}
    """
    result: dict[str, sp.Expr] = {}
    for k, (U1, U2, U3) in enumerate(pieces):
        p = derive.Profile(U1, U2, U3, V1, V2)
        diffs = _raise_if_nonzero(isometry_differences(p, rule), f"piece {k}")
        result.update(diffs)
    return result
