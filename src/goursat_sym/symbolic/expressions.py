"""Every output of every kernel family as an expression in jet symbols, derived per family on first use.

The jets (U1, U1', U1'', ... V2'') are placeholders; :mod:`goursat_sym.codegen`
substitutes a surface's derivatives for them piece by piece.  Energy outputs
go through the cancellation-free differences of :mod:`goursat_sym.symbolic.difference`.
Families share cached groups (the geometry of a state, its curvatures, ...),
so ``points`` derives the profile, theta and meridian outputs only (~0.05 s)
and never the curvatures (``sympy.Max`` of their discriminant costs seconds).
The gradient families (``bending_dh``, ``normal_dh``) are ``sympy.diff`` in h of
the geometry (L, N, n), chained through the bending densities by hand.

Each group has one builder, registered with ``@builder("group")``; a family
(:data:`goursat_sym.kernelspec.FAMILIES`) names its group, so adding a family is
one declaration there plus, for a new group, one builder here
(``docs/architecture.md``, "Adding a kernel family").
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache
from typing import Any

import sympy as sp

from ..errors import KernelError
from ..kernelspec import ALL_FAMILIES, FAMILIES
from . import derive, sensitivity
from .difference import delta_triple
from .symbols import eps, h
from .treewalk import replace

__all__ = ["BUILDERS", "Builder", "builder", "family_expressions", "base_outputs"]


#: A group's builder: (u3_zero, state) -> its outputs by name, in jet symbols.
Builder = Callable[[bool, str], dict[str, sp.Expr]]

#: The registered builders by group (:func:`builder`); a family reads the group of its declaration.
BUILDERS: dict[str, Builder] = {}


def builder(group: str) -> Callable[[Builder], Builder]:
    """Register the decorated function as the expression builder of ``group``.

    ``fn(u3_zero, state)`` returns the outputs of every family of the group
    (``kernelspec.Family.group``) by name; ``state`` is the family's
    (``"deformed"`` or ``"rest"``).  Each builder repeats exactly the
    operations of the derivation of every output at once, so the expressions,
    and the generated text, do not depend on which families were asked for first.

    Raises :class:`~goursat_sym.errors.KernelError` if ``group`` has a builder already.
    """

    def register(fn: Builder) -> Builder:
        if group in BUILDERS:
            raise KernelError(
                f"expression builder: expected one builder per group, got a second for {group!r} "
                f"({fn.__qualname__}; the first is {BUILDERS[group].__qualname__}). Name a new group."
            )
        BUILDERS[group] = fn
        return fn

    return register


@cache
def _group(name: str, u3_zero: bool, state: str = "deformed") -> dict[str, sp.Expr]:
    """The outputs of one group, derived on first use (so points never derive the curvatures)."""
    fn = BUILDERS.get(name)
    if fn is None:
        raise KernelError(
            f"expression builder: expected a registered group among {sorted(BUILDERS)}, got {name!r}. "
            "Register one with @builder(group) in goursat_sym.symbolic.expressions, or fix the family's group."
        )
    return {k: _drop_even_sign_powers(e) for k, e in fn(u3_zero, state).items()}


def _u3(u3_zero: bool) -> sp.Expr:
    """U3 in jets, 0 if the piece has none."""
    return sp.Integer(0) if u3_zero else derive.jet_symbols()["U3"][0]


@builder("profile")
def _profile(u3_zero: bool, state: str) -> dict[str, sp.Expr]:
    U1, U2 = derive.jet_symbols()["U1"], derive.jet_symbols()["U2"]
    return {
        "U1": U1[0],
        "U2": U2[0],
        "U1_1": U1[1],
        "U2_1": U2[1],
        "w": U1[0] * U2[1] - U2[0] * U1[1],
        "P": U1[0] ** 2 + U2[0] ** 2,
        "c2": U1[1] ** 2 + U2[1] ** 2,
        "U3": _u3(u3_zero),
    }


@builder("theta")
def _theta(u3_zero: bool, state: str) -> dict[str, sp.Expr]:
    p = derive.general_profile(u3_zero)
    rates = derive.jet_shape_rates(u3_zero)
    return {
        "dtheta_u": derive.to_jets(derive.theta_rate_difference(p), p),
        "f": rates["f"],
        "f_u": rates["f_u"],
        "f_theta_u_abs": rates["ft"].subs(eps, 1),  # f |theta_u| = sqrt(Q)/f >= 0
        "U3": _u3(u3_zero),
    }


@builder("meridian")
def _meridian(u3_zero: bool, state: str) -> dict[str, sp.Expr]:
    p = derive.general_profile(u3_zero)
    V1, V2 = derive.jet_symbols()["V1"], derive.jet_symbols()["V2"]
    return {
        "V1": V1[0],
        "V2": V2[0],
        "V1_1": V1[1],
        "V2_1": V2[1],
        "dz_v": derive.to_jets(derive.z_rate_difference(p), p),
    }


@builder("jets")
def _jets(u3_zero: bool, state: str) -> dict[str, sp.Expr]:
    """The jets themselves (what the chain rule through the jets reads, :mod:`goursat_sym.runtime.jet_chain`)."""
    return {x.name: x for xs in derive.jet_symbols().values() for x in xs}


@builder("forms")
def _forms(u3_zero: bool, state: str) -> dict[str, sp.Expr]:
    g = derive.jet_geometry(u3_zero, state)
    return {k: g[k] for k in ("E", "F", "G", "L", "M", "N", "W")}


@builder("normal")
def _normal(u3_zero: bool, state: str) -> dict[str, sp.Expr]:
    g = derive.jet_geometry(u3_zero, state)
    return {k: g[k] for k in ("n_r", "n_t", "n_z")}


@builder("curvature")
def _curvature(u3_zero: bool, state: str) -> dict[str, sp.Expr]:
    g = derive.jet_geometry(u3_zero, state)
    W2 = g["W"] ** 2
    K = (g["L"] * g["N"] - g["M"] ** 2) / W2
    H = (g["L"] * g["G"] - 2 * g["M"] * g["F"] + g["N"] * g["E"]) / (2 * W2)
    s = _sqrt_max0(H**2 - K)
    return {"K": K, "H": H, "k1": H + s, "k2": H - s}


@builder("bending")
def _bending(u3_zero: bool, state: str) -> dict[str, sp.Expr]:
    return _bending_expressions(derive.jet_geometry(u3_zero, "deformed"))


@builder("bending_dh")
def _bending_dh(u3_zero: bool, state: str) -> dict[str, sp.Expr]:
    return _bending_dh_expressions(derive.jet_geometry(u3_zero, "deformed"))


@builder("normal_dh")
def _normal_dh(u3_zero: bool, state: str) -> dict[str, sp.Expr]:
    g = derive.jet_geometry(u3_zero, "deformed")
    return {f"d_n_{c}": sp.diff(g[f"n_{c}"], h) for c in ("r", "t", "z")}


@builder("fold")
def _fold(u3_zero: bool, state: str) -> dict[str, sp.Expr]:
    g = derive.jet_geometry(u3_zero, "deformed")
    return {**_normal_delta_expressions(g), "G": g["G"]}


@builder("normal_delta")
def _normal_delta(u3_zero: bool, state: str) -> dict[str, sp.Expr]:
    return _normal_delta_expressions(derive.jet_geometry(u3_zero, "deformed"))


def _generic(u3_zero: bool) -> dict[str, sp.Expr]:
    """Every output of every family of a full model as an expression in jet symbols (``*_rest`` for the rest state)."""
    out: dict[str, sp.Expr] = {}
    for family in ALL_FAMILIES:
        suffix = "_rest" if FAMILIES[family].state == "rest" else ""
        out.update({k + suffix: e for k, e in zip(FAMILIES[family].outputs, family_expressions(family, u3_zero))})
    return out


def _bending_expressions(g: dict[str, sp.Expr]) -> dict[str, sp.Expr]:
    """Bending densities through cancellation-free deltas.

    K is h-invariant, E, F, G, W are h-free, so with Delta L = L(h) - L(0),
    Delta N = N(h) - N(0) (rewritten by :func:`goursat_sym.symbolic.difference.delta`):

        Delta H = (Delta L G + Delta N E) / (2 W^2)          (M = 0)
        Delta s = Delta H (H + H0) / (s + s0),   s = sqrt(H^2 - K)

    (from s^2 - s0^2 = H^2 - H0^2).  The paper's density
    (Dk1)^2 + 2 nu Dk1 Dk2 + (Dk2)^2 = 2(1+nu) DH^2 + 2(1-nu) Ds^2, so the
    kernel returns DH^2 W (``dH_sq_W``) and Ds^2 W (``ds_sq_W``); the Koiter density
    (1-nu) tr((g^-1 DII)^2) + nu (tr g^-1 DII)^2 needs tr(A A) W (``tr_AA_W``) and (tr A)^2 W (``trA_sq_W``)
    with A = g^-1 diag(DL, DN).
    """
    p = _bending_parts(g)
    dH, ds, W = p["dH"], p["ds"], p["W"]
    a11, a12, a21, a22 = p["a"]
    return {
        "dH_sq_W": dH**2 * W,
        "ds_sq_W": ds**2 * W,
        "tr_AA_W": (a11**2 + 2 * a12 * a21 + a22**2) * W,
        "trA_sq_W": (a11 + a22) ** 2 * W,
    }


def _bending_parts(g: dict[str, sp.Expr]) -> dict[str, Any]:
    """The pieces of the bending densities: DH, Ds, s(h), H(h), A = g^-1 diag(DL, DN) and their inputs."""
    E, F, G, W = g["E"], g["F"], g["G"], g["W"]
    _, L0, dL = delta_triple(g["L"])
    _, N0, dN = delta_triple(g["N"])
    W2 = W**2
    dH = (dL * G + dN * E) / (2 * W2)
    H0 = (L0 * G + N0 * E) / (2 * W2)
    K = L0 * N0 / W2
    H = H0 + dH
    s0 = _sqrt_max0(H0**2 - K)
    s1 = _sqrt_max0(H**2 - K)
    ds = sp.Piecewise((sp.Integer(0), sp.Eq(s1 + s0, 0)), (dH * (H + H0) / (s1 + s0), True))
    a = (G * dL / W2, -F * dN / W2, -F * dL / W2, E * dN / W2)
    return {"E": E, "F": F, "G": G, "W": W, "W2": W2, "dH": dH, "H": H, "s1": s1, "ds": ds, "a": a}


def _bending_dh_expressions(g: dict[str, sp.Expr]) -> dict[str, sp.Expr]:
    """d/dh of the four bending outputs: the densities of the actuation force dE_b/dh.

    E, F, G, W, K and the rest values are h-free, so d(DL)/dh = L_h = dL/dh and
    d(DN)/dh = N_h (``sympy.diff`` of L and N, not of their cancellation-free
    differences, which are equal and longer), and by the chain rule

        d(DH^2 W)/dh = 2 DH H_h W,           H_h = (L_h G + N_h E) / (2 W^2)
        d(Ds^2 W)/dh = 2 Ds s_h W,           s_h = H H_h / s  (0 where s = 0)
        d(tr(AA) W)/dh = 2 tr(A A_h) W,      d((tr A)^2 W)/dh = 2 tr A tr A_h W,

    with A_h = g^-1 diag(L_h, N_h).  s_h is bounded: H^2 - K >= 0 has a
    minimum (zero) at an umbilic, so its h-derivative 2 H H_h vanishes there too.
    """
    p = _bending_parts(g)
    E, F, G, W, W2 = p["E"], p["F"], p["G"], p["W"], p["W2"]
    Lh, Nh = sp.diff(g["L"], h), sp.diff(g["N"], h)
    Hh = (Lh * G + Nh * E) / (2 * W2)
    s1 = p["s1"]
    sh = sp.Piecewise((sp.Integer(0), sp.Eq(s1, 0)), (p["H"] * Hh / s1, True))
    a11, a12, a21, a22 = p["a"]
    b11, b12, b21, b22 = G * Lh / W2, -F * Nh / W2, -F * Lh / W2, E * Nh / W2
    return {
        "d_dH_sq_W": 2 * p["dH"] * Hh * W,
        "d_ds_sq_W": 2 * p["ds"] * sh * W,
        "d_tr_AA_W": 2 * (a11 * b11 + a12 * b21 + a21 * b12 + a22 * b22) * W,
        "d_trA_sq_W": 2 * (a11 + a22) * (b11 + b22) * W,
    }


def _normal_delta_expressions(g: dict[str, sp.Expr]) -> dict[str, sp.Expr]:
    """The rest normal n0 and the cancellation-free difference n(h) - n0, frame components."""
    out = {}
    for c in ("r", "t", "z"):
        _, n0, dn = delta_triple(g[f"n_{c}"])
        out[f"n0_{c}"] = n0
        out[f"dn_{c}"] = dn
    return out


def _sqrt_max0(a: sp.Expr) -> sp.Expr:
    """sqrt(Max(a, 0)) (a = H^2 - K: rounding may make it slightly negative), built without evaluation.

    ``sympy.Max`` looks for a proof that one argument dominates (``factor_terms``
    of a - 0: ~0.8 s per call on these discriminants, two thirds of deriving the
    energy kernels) and finds none; ``_drop_even_sign_powers`` then rebuilt
    every Max it passed through.  Here eps^2 = 1 is applied to ``a`` first and
    the Max is built unevaluated, which gives the same expression: checked for
    every family and both U3 variants (the jet expressions do not depend on the
    surface) in ``tests/test_derive_per_family.py``.
    """
    return sp.sqrt(sp.Max(_drop_even_sign_powers(a), sp.Integer(0), evaluate=False))


def _drop_even_sign_powers(expr: sp.Expr) -> sp.Expr:
    """eps**2 = tau**2 = 1, without expanding."""
    return replace(
        expr,
        lambda e: e.is_Pow and e.base in (eps, derive.tau) and e.exp.is_Integer and int(e.exp) % 2 == 0,
        lambda e: sp.Integer(1),
    )


def base_outputs(family: str) -> tuple[str, ...]:
    """The outputs of a sensitivity family's base that it differentiates (in its column order)."""
    fam = FAMILIES[family]
    return fam.outputs if fam.wrt == "params" else tuple(o.rsplit("__", 1)[0] for o in fam.outputs)


def family_expressions(family: str, u3_zero: bool) -> list[sp.Expr]:
    """The outputs of ``family`` in jet symbols (U3 terms dropped if ``u3_zero``); derives only that family.

    Sensitivity families in h or u are differentiated here
    (:mod:`.sensitivity`); those in the parameters depend on the surface's
    parameters: :func:`goursat_sym.symbolic.sensitivity.param_derivatives` of
    the base's expressions.
    """
    fam = FAMILIES[family]
    if fam.base is not None:
        base = dict(zip(FAMILIES[fam.base].outputs, family_expressions(fam.base, u3_zero)))
        exprs = [base[o] for o in base_outputs(family)]
        if fam.wrt == "h":
            return sensitivity.h_derivatives(exprs)
        if fam.wrt == "u":
            return sensitivity.u_derivatives(exprs)
        return exprs
    g = _group(fam.group, u3_zero, fam.state)
    return [g[o] for o in fam.outputs]
