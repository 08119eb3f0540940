"""Sensitivity expressions: derivatives of a family's outputs in h, along u, or in the surface's parameters.

Every output of a kernel family is an expression in the jets (U1, U1', ...,
V2''), h and the sign eps (:mod:`.expressions`), and a surface's parameters
enter only through the jets of its pieces.  So, by the chain rule,

    d out / dp = sum_J (d out / d J) dJ/dp,       d out / du = sum_{J in U jets} (d out / d J) J',

with J' the next jet of the same function (U1_k' = U1_{k+1}) and dJ/dp a
*jet sensitivity*: a symbol ``<J>__<p>`` (``U1_1__R1``) that the code
generator defines piece by piece as ``sympy.diff`` of the jet's expression in
p (:func:`jet_sensitivities`).  The partial derivatives d out / dJ depend on
neither the surface nor its parameters: they are derived once per family
(:func:`jet_partials`, cached).

sqrt(Max(a, 0)) (the discriminant root of the curvatures, which vanishes at
umbilics) is differentiated as a function whose derivative is 0 where its
value is 0 (:class:`_sqrt_pos`): the density's derivative is bounded there
(a = s^2 gives a_J / (2 s) = s_J), but the plain chain rule would give 0/0 at
the umbilic itself.  |w| differentiates to sign(w) w_J, which is 0 at w = 0
(the density is continuous there; the integrals do not see the one point).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from functools import cache

import sympy as sp

from . import derive
from .differentiate import partial, partials
from .symbols import h
from .treewalk import replace

__all__ = [
    "jet_partials",
    "h_derivatives",
    "u_derivatives",
    "param_derivatives",
    "sensitivity_symbol",
    "jet_sensitivities",
    "U_JET_NAMES",
    "V_JET_NAMES",
]

U_JET_NAMES = ("U1", "U2", "U3")
V_JET_NAMES = ("V1", "V2")


class _sqrt_pos(sp.Function):
    """sqrt(max(a, 0)), with derivative 0 where the value is 0 (see the module docstring)."""

    def fdiff(self, argindex: int = 1) -> sp.Expr:
        return sp.Piecewise((sp.Integer(0), sp.Eq(self, 0)), (1 / (2 * self), True))


def _protect(expr: sp.Expr) -> sp.Expr:
    """sqrt(Max(a, 0)) -> _sqrt_pos(a)."""
    return replace(
        expr,
        lambda e: (
            e.is_Pow
            and e.exp == sp.Rational(1, 2)
            and isinstance(e.base, sp.Max)
            and sp.Integer(0) in e.base.args
            and len(e.base.args) == 2
        ),
        lambda e: _sqrt_pos(next(a for a in e.base.args if a != 0)),
    )


def _restore(expr: sp.Expr) -> sp.Expr:
    """_sqrt_pos(a) -> sqrt(Max(a, 0)) (unevaluated, as :mod:`.expressions` builds it)."""
    return replace(
        expr, lambda e: isinstance(e, _sqrt_pos), lambda e: sp.sqrt(sp.Max(e.args[0], sp.Integer(0), evaluate=False))
    )


def _jets() -> list[sp.Symbol]:
    js = derive.jet_symbols()
    return [x for n in (*U_JET_NAMES, *V_JET_NAMES) for x in js[n]]


@cache
def _partials(outputs: tuple[sp.Expr, ...]) -> tuple[dict[sp.Symbol, sp.Expr], ...]:
    """Every nonzero d output / d J, in the jets' name order (``partials`` finds which jets each output uses)."""
    jets = sorted(_jets(), key=lambda s: s.name)
    return tuple({J: _restore(d) for J, d in partials(_protect(e), jets).items() if d != 0} for e in outputs)


def jet_partials(outputs: Sequence[sp.Expr]) -> tuple[dict[sp.Symbol, sp.Expr], ...]:
    """For each output, {jet J: d output / d J} over the jets it uses (zero partials dropped)."""
    return tuple(dict(p) for p in _partials(tuple(outputs)))


def h_derivatives(outputs: Sequence[sp.Expr]) -> list[sp.Expr]:
    """d output / dh at fixed jets (the jets do not depend on h)."""
    return [_restore(partial(_protect(e), h)) for e in outputs]


def _next_jet(J: sp.Symbol) -> sp.Symbol:
    name, k = J.name.rsplit("_", 1)
    js = derive.jet_symbols()[name]
    if int(k) + 1 >= len(js):
        raise ValueError(f"u-derivative of an output that uses {J.name}: the jets stop at order {len(js) - 1}")
    return js[int(k) + 1]


def u_derivatives(outputs: Sequence[sp.Expr]) -> list[sp.Expr]:
    """d output / du along one piece: sum over the U jets J of (d output / d J) J'."""
    return [
        sp.Add(*(d * _next_jet(J) for J, d in p.items() if J.name.split("_")[0] in U_JET_NAMES))
        for p in jet_partials(outputs)
    ]


def sensitivity_symbol(J: sp.Symbol, p: str) -> sp.Symbol:
    """The symbol of dJ/dp, ``<J>__<p>``."""
    return sp.Symbol(f"{J.name}__{p}", real=True)


def param_derivatives(
    outputs: Sequence[sp.Expr], params: Sequence[str], zero: Iterable[sp.Symbol] = ()
) -> list[sp.Expr]:
    """d output / dp for p in params (outer), every output (inner): sum_J (d output / d J) ``<J>__<p>``.

    ``zero``: sensitivity symbols known to vanish (a jet that does not depend on p
    on any piece), left out.
    """
    skip = set(zero)
    parts = jet_partials(outputs)
    out = []
    for p in params:
        for part in parts:
            out.append(sp.Add(*(d * s for J, d in part.items() if (s := sensitivity_symbol(J, p)) not in skip)))
    return out


def jet_sensitivities(jets: dict[sp.Symbol, sp.Expr], params: Sequence[str]) -> dict[sp.Symbol, sp.Expr]:
    """``<J>__<p>`` -> d(jet expression)/dp for every jet of ``jets`` (one piece's) and parameter."""
    out: dict[sp.Symbol, sp.Expr] = {}
    for J, e in jets.items():
        syms = {s.name: s for s in e.free_symbols}
        for p in params:
            out[sensitivity_symbol(J, p)] = sp.diff(e, syms[p]) if p in syms else sp.Integer(0)
    return out
