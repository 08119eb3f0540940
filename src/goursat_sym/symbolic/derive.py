"""Pure SymPy derivation of the geometry of a (folded) Goursat surface.

Everything is derived, nothing is copied from the paper: the surface is

    S(u, v, h) = V1(v) f(u, h) e_r + int_{u0}^{u} U3 Gamma dt + z(v, h) e_z,

with f = sqrt(U1^2 + U2^2 + h), theta_u = eps sqrt(Q) / f^2,
Q = w^2 + h (U1'^2 + U2'^2), w = U1 U2' - U2 U1', z' = sqrt(V2'^2 - h V1'^2),
Gamma = d(f e_r)/du.  Vectors are kept as components in the moving frame
(e_r, e_theta, e_z), which is orthonormal and right-handed, and

    d/du (a e_r + b e_theta + c e_z) = (a_u - theta_u b) e_r + (b_u + theta_u a) e_theta + c_u e_z.

So S_u, S_v, S_uu, S_uv, S_vv, E, F, G, L, M, N follow by differentiation
(ERRATA items 1 and 2 are then impossible to make).  Dot products and
determinants of frame components equal the Cartesian ones.

Two sets of inputs exist:

* :func:`deformed_inputs` for h > 0 (theta_u = eps sqrt(Q)/f^2);
* :func:`rest_inputs` for h = 0, where eps sqrt(w^2) = tau w with
  tau = eps sign(w) constant between the zeros of w.  This form has no
  sqrt(w^2), so it is smooth (and finite) at the tangency lines w = 0.

The derivation runs either on undefined functions U1(u) ... V2(v) (the
general theorem, and the "jets" from which kernels are generated) or on a
user's explicit expressions (the isometry check of one surface).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import sympy as sp

from .. import kernelspec
from .symbols import eps, h, u, v

__all__ = [
    "tau",
    "Profile",
    "FrameInputs",
    "Geometry",
    "general_profile",
    "deformed_inputs",
    "rest_inputs",
    "derive_geometry",
    "reduce_eps",
    "theta_rate_difference",
    "z_rate_difference",
    "jet_symbols",
    "to_jets",
    "jet_geometry",
    "jet_shape_rates",
]

tau = sp.Symbol("tau", real=True)

Vec = tuple[sp.Expr, sp.Expr, sp.Expr]


@dataclass(frozen=True)
class Profile:
    """The five generating functions: U1, U2, U3 of u and V1, V2 of v."""

    U1: sp.Expr
    U2: sp.Expr
    U3: sp.Expr
    V1: sp.Expr
    V2: sp.Expr

    @property
    def w(self) -> sp.Expr:
        """w = U1 U2' - U2 U1' (zero where the radial line is tangent)."""
        return self.U1 * sp.diff(self.U2, u) - self.U2 * sp.diff(self.U1, u)

    @property
    def P(self) -> sp.Expr:
        """P = U1^2 + U2^2."""
        return self.U1**2 + self.U2**2

    @property
    def c2(self) -> sp.Expr:
        """|U'|^2 = U1'^2 + U2'^2."""
        return sp.diff(self.U1, u) ** 2 + sp.diff(self.U2, u) ** 2


@dataclass(frozen=True)
class FrameInputs:
    """What the derivation needs beyond the profile: f, theta_u and z'."""

    f: sp.Expr
    theta_u: sp.Expr
    zp: sp.Expr
    h: sp.Expr


def general_profile(u3_zero: bool = False) -> Profile:
    """Undefined functions U1(u), U2(u), U3(u), V1(v), V2(v).

    ``u3_zero=True`` sets U3 = 0 before deriving, so that kernels of surfaces
    without the U3 term carry none of its terms.
    """
    U1, U2, U3 = (sp.Function(n, real=True)(u) for n in ("U1", "U2", "U3"))
    V1, V2 = (sp.Function(n, real=True)(v) for n in ("V1", "V2"))
    return Profile(U1, U2, sp.Integer(0) if u3_zero else U3, V1, V2)


def deformed_inputs(p: Profile, hh: sp.Expr = h, sign: sp.Expr = eps) -> FrameInputs:
    """Goursat's deformation: f = sqrt(P + h), theta_u = eps sqrt(Q) / f^2."""
    Q = p.w**2 + hh * p.c2
    f = sp.sqrt(p.P + hh)
    zp = sp.sqrt(sp.diff(p.V2, v) ** 2 - hh * sp.diff(p.V1, v) ** 2)
    return FrameInputs(f=f, theta_u=sign * sp.sqrt(Q) / f**2, zp=zp, h=hh)


def rest_inputs(p: Profile) -> FrameInputs:
    """The rest state h = 0 written without sqrt(w^2): theta_u = tau w / P.

    z' = V2' (V2' > 0 is required of every surface, see ``GoursatSurface``).
    """
    return FrameInputs(f=sp.sqrt(p.P), theta_u=tau * p.w / p.P, zp=sp.diff(p.V2, v), h=sp.Integer(0))


def _du(vec: Vec, rate: sp.Expr) -> Vec:
    a, b, c = vec
    return (sp.diff(a, u) - rate * b, sp.diff(b, u) + rate * a, sp.diff(c, u))


def _dv(vec: Vec) -> Vec:
    return tuple(sp.diff(x, v) for x in vec)


def _dot(a: Vec, b: Vec) -> sp.Expr:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a: Vec, b: Vec) -> Vec:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@dataclass(frozen=True)
class Geometry:
    """Derived expressions; vectors are (e_r, e_theta, e_z) components.

    ``E, F, G`` are as derived (they still contain h and eps until
    simplified, see :mod:`goursat_sym.symbolic.isometry`); ``L, M, N`` are the
    determinants over ``W = sqrt(EG - F^2)`` with ``EG - F^2`` written as
    the squared norm of ``S_u x S_v``.
    """

    f: sp.Expr
    f_u: sp.Expr
    theta_u: sp.Expr
    Gamma: Vec
    S_u: Vec
    S_v: Vec
    S_uu: Vec
    S_uv: Vec
    S_vv: Vec
    E: sp.Expr
    F: sp.Expr
    G: sp.Expr
    cross: Vec
    W2: sp.Expr
    det_uu: sp.Expr
    det_uv: sp.Expr
    det_vv: sp.Expr


def derive_geometry(p: Profile, inp: FrameInputs) -> Geometry:
    """Derive the frame geometry of the surface (p, inp).

    Examples
    --------
    >>> g = derive_geometry(general_profile(), deformed_inputs(general_profile()))
    >>> sp.simplify(reduce_eps(g.E - g.E.subs(h, 0)))
    0
    """
    T = inp.theta_u
    f = inp.f
    f_u = sp.diff(f, u)
    Gamma: Vec = (f_u, f * T, sp.Integer(0))
    S_u: Vec = tuple((p.V1 + p.U3) * x for x in Gamma)
    S_v: Vec = (f * sp.diff(p.V1, v), sp.Integer(0), inp.zp)
    S_uu = _du(S_u, T)
    S_uv = _dv(S_u)
    S_vv = _dv(S_v)
    cr = _cross(S_u, S_v)
    return Geometry(
        f=f,
        f_u=f_u,
        theta_u=T,
        Gamma=Gamma,
        S_u=S_u,
        S_v=S_v,
        S_uu=S_uu,
        S_uv=S_uv,
        S_vv=S_vv,
        E=_dot(S_u, S_u),
        F=_dot(S_u, S_v),
        G=_dot(S_v, S_v),
        cross=cr,
        W2=_dot(cr, cr),
        det_uu=_dot(S_uu, cr),
        det_uv=_dot(S_uv, cr),
        det_vv=_dot(S_vv, cr),
    )


def reduce_eps(expr: sp.Expr, sym: sp.Symbol = eps) -> sp.Expr:
    """Use sym^2 = 1: replace every integer power sym**k by sym**(k mod 2)."""
    expr = sp.expand(expr)
    return expr.replace(
        lambda e: e.is_Pow and e.base == sym and e.exp.is_Integer,
        lambda e: sym ** int(e.exp % 2),
    )


def theta_rate_difference(p: Profile) -> sp.Expr:
    """D = |theta_u(h)| - |theta_u(0)| in a form free of cancellation.

    With P = U1^2 + U2^2, c2 = |U'|^2 and Q = w^2 + h c2,

        sqrt(Q)/(P+h) - |w|/P = h (P c2 / (sqrt(Q) + |w|) - |w|) / (P (P + h)),

    because sqrt(Q) - |w| = h c2 / (sqrt(Q) + |w|).  So theta^eps(u, h) =
    theta^eps(u, 0) + int eps D, and for small h nothing nearly equal is
    subtracted.  (Verified against the plain difference in the tests.)
    """
    aw = sp.Abs(p.w)
    Q = p.w**2 + h * p.c2
    return h * (p.P * p.c2 / (sp.sqrt(Q) + aw) - aw) / (p.P * (p.P + h))


def z_rate_difference(p: Profile) -> sp.Expr:
    """Dz = sqrt(V2'^2 - h V1'^2) - V2' = -h V1'^2 / (sqrt(V2'^2 - h V1'^2) + V2'), V2' > 0."""
    a = sp.diff(p.V2, v)
    b2 = sp.diff(p.V1, v) ** 2
    return -h * b2 / (sp.sqrt(a**2 - h * b2) + a)


# --------------------------------------------------------------------------
# Jets: the derivation on undefined functions, with derivatives as symbols.
# --------------------------------------------------------------------------

JET_ORDER = kernelspec.JET_ORDER


@cache
def jet_symbols() -> dict[str, tuple[sp.Symbol, ...]]:
    """Symbols U1_0, U1_1, ... standing for U1, U1', ... (real)."""
    return {n: tuple(sp.Symbol(f"{n}_{k}", real=True) for k in range(m + 1)) for n, m in JET_ORDER.items()}


def to_jets(expr: sp.Expr, p: Profile) -> sp.Expr:
    """Replace U1(u), U1'(u), ... of a general profile by jet symbols."""
    js = jet_symbols()
    rep: dict[sp.Basic, sp.Basic] = {}
    for name, fn in (("U1", p.U1), ("U2", p.U2), ("U3", p.U3), ("V1", p.V1), ("V2", p.V2)):
        if not isinstance(fn, sp.Function) and not fn.has(sp.Function):
            continue
        var = u if name.startswith("U") else v
        for k in range(len(js[name]) - 1, 0, -1):
            rep[sp.Derivative(fn, (var, k))] = js[name][k]
        rep[fn] = js[name][0]
    return expr.xreplace(rep)


@cache
def jet_shape_rates(u3_zero: bool) -> dict[str, sp.Expr]:
    """The shape rates of the deformed state in jet symbols: ``f``, ``f_u`` and ``ft`` = f theta_u.

    The same expressions as those of :func:`jet_geometry` (``"deformed"``),
    without deriving the forms: what the ``theta`` kernels need.
    """
    p = general_profile(u3_zero)
    inp = deformed_inputs(p)
    out = {"f": inp.f, "f_u": sp.diff(inp.f, u), "ft": inp.f * inp.theta_u}
    return {k: to_jets(e, p) for k, e in out.items()}


@cache
def jet_geometry(u3_zero: bool, state: str) -> dict[str, sp.Expr]:
    """Kernel-ready expressions in jet symbols, cached.

    Parameters
    ----------
    u3_zero : bool
        Whether U3 = 0 (its terms are then absent).
    state : {"deformed", "rest"}
        ``"deformed"``: h > 0, sign argument ``eps``; ``"rest"``: h = 0,
        sign argument ``tau`` = eps sign(w).

    Returns
    -------
    dict
        ``E F G W L M N`` and the unit normal ``n_r n_t n_z`` (frame
        components), plus the shape rates ``f f_u ft`` (ft = f theta_u).
        E, F, G are the h-free simplified forms (proved equal to the derived
        ones by :func:`goursat_sym.symbolic.isometry.verify_goursat_theorem`).
    """
    p = general_profile(u3_zero)
    inp = deformed_inputs(p) if state == "deformed" else rest_inputs(p)
    g = derive_geometry(p, inp)
    # h-free first form (Goursat's theorem): evaluate the rest-state derivation.
    g0 = derive_geometry(p, rest_inputs(p))
    E = sp.factor(reduce_eps(g0.E, tau))
    F = sp.factor(g0.F)
    G = sp.factor(g0.G)
    W2 = sp.factor(reduce_eps(sp.expand(g0.W2), tau))
    W = sp.sqrt(W2)
    out = {
        "E": E,
        "F": F,
        "G": G,
        "W": W,
        "L": g.det_uu / W,
        "M": sp.Integer(0),
        "N": g.det_vv / W,
        "n_r": g.cross[0] / W,
        "n_t": g.cross[1] / W,
        "n_z": g.cross[2] / W,
        "f": g.f,
        "f_u": g.f_u,
        "ft": g.f * g.theta_u,
    }
    return {k: to_jets(e, p) for k, e in out.items()}


def fold_cosine(p: Profile, hh: sp.Expr = h) -> sp.Expr:
    """cos alpha at a fold inside one piece: n(eps = +1) . n(eps = -1), symbolically.

    Both one-sided surfaces share S_v and |S_u x S_v| (= W); only the sign
    of theta_u differs, so cos alpha = (S_u+ x S_v) . (S_u- x S_v) / W^2.
    (The paper's eq. 1.4.3 prints N+ with -f theta_u e_theta; ERRATA 8.)
    """
    gp = derive_geometry(p, deformed_inputs(p, hh, sp.Integer(1)))
    gm = derive_geometry(p, deformed_inputs(p, hh, sp.Integer(-1)))
    return _dot(gp.cross, gm.cross) / gp.W2


__all__ += ["fold_cosine"]
