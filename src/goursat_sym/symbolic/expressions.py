"""Every output of every kernel family as an expression in jet symbols.

The jets (U1, U1', U1'', ... V2'') are placeholders; :mod:`goursat_sym.codegen`
substitutes a surface's derivatives for them piece by piece.  Energy outputs
go through the cancellation-free differences of :mod:`goursat_sym.symbolic.difference`.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from ..kernelspec import FAMILIES
from . import derive
from .difference import delta_triple
from .symbols import eps

__all__ = ["family_expressions"]


@cache
def _generic(u3_zero: bool) -> dict[str, sp.Expr]:
    """Every output of every family as an expression in jet symbols."""
    js = derive.jet_symbols()
    U1, U2, U3 = js["U1"], js["U2"], js["U3"]
    V1, V2 = js["V1"], js["V2"]
    p = derive.general_profile(u3_zero)
    out: dict[str, sp.Expr] = {
        "U1": U1[0],
        "U2": U2[0],
        "U1_1": U1[1],
        "U2_1": U2[1],
        "w": U1[0] * U2[1] - U2[0] * U1[1],
        "P": U1[0] ** 2 + U2[0] ** 2,
        "c2": U1[1] ** 2 + U2[1] ** 2,
        "U3": sp.Integer(0) if u3_zero else U3[0],
        "dtheta_u": derive.to_jets(derive.theta_rate_difference(p), p),
        "V1": V1[0],
        "V2": V2[0],
        "V1_1": V1[1],
        "V2_1": V2[1],
        "dz_v": derive.to_jets(derive.z_rate_difference(p), p),
    }
    for state, suffix in (("deformed", ""), ("rest", "_rest")):
        g = derive.jet_geometry(u3_zero, state)
        gg = dict(g)
        W2 = g["W"] ** 2
        K = (g["L"] * g["N"] - g["M"] ** 2) / W2
        H = (g["L"] * g["G"] - 2 * g["M"] * g["F"] + g["N"] * g["E"]) / (2 * W2)
        s = sp.sqrt(sp.Max(H**2 - K, 0))
        gg.update({"K": K, "H": H, "k1": H + s, "k2": H - s})
        if suffix == "":
            gg["f_theta_u_abs"] = g["ft"].subs(eps, 1)  # f |theta_u| = sqrt(Q)/f >= 0
            out.update({k: gg[k] for k in ("f", "f_u", "f_theta_u_abs")})
        for k, e in gg.items():
            out[k + suffix] = e
    out.update(_energy_expressions(derive.jet_geometry(u3_zero, "deformed")))
    return {k: _drop_even_sign_powers(e) for k, e in out.items()}


def _energy_expressions(g: dict[str, sp.Expr]) -> dict[str, sp.Expr]:
    """Bending densities and normal differences, all through cancellation-free deltas.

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
    E, F, G, W = g["E"], g["F"], g["G"], g["W"]
    _, L0, dL = delta_triple(g["L"])
    _, N0, dN = delta_triple(g["N"])
    W2 = W**2
    dH = (dL * G + dN * E) / (2 * W2)
    H0 = (L0 * G + N0 * E) / (2 * W2)
    K = L0 * N0 / W2
    H = H0 + dH
    s0 = sp.sqrt(sp.Max(H0**2 - K, 0))
    s1 = sp.sqrt(sp.Max(H**2 - K, 0))
    ds = sp.Piecewise((sp.Integer(0), sp.Eq(s1 + s0, 0)), (dH * (H + H0) / (s1 + s0), True))
    a11, a12 = G * dL / W2, -F * dN / W2
    a21, a22 = -F * dL / W2, E * dN / W2
    out = {
        "dH_sq_W": dH**2 * W,
        "ds_sq_W": ds**2 * W,
        "tr_AA_W": (a11**2 + 2 * a12 * a21 + a22**2) * W,
        "trA_sq_W": (a11 + a22) ** 2 * W,
    }
    for c in ("r", "t", "z"):
        _, n0, dn = delta_triple(g[f"n_{c}"])
        out[f"n0_{c}"] = n0
        out[f"dn_{c}"] = dn
    return out


def _drop_even_sign_powers(expr: sp.Expr) -> sp.Expr:
    """eps**2 = tau**2 = 1, without expanding."""
    return expr.replace(
        lambda e: e.is_Pow and e.base in (eps, derive.tau) and e.exp.is_Integer and int(e.exp) % 2 == 0,
        lambda e: sp.Integer(1),
    )


def family_expressions(family: str, u3_zero: bool) -> list[sp.Expr]:
    """The outputs of ``family`` in jet symbols (U3 terms dropped if ``u3_zero``)."""
    fam = FAMILIES[family]
    g = _generic(u3_zero)
    suffix = "_rest" if family.endswith("_rest") else ""
    if family in ("profile", "theta", "meridian"):
        suffix = ""
    return [g[o + suffix] if (o + suffix) in g else g[o] for o in fam.outputs]
