"""SymPy expressions -> deterministic Numba source (``sympy.cse`` + a printer).

A family may set ``parallel=True`` (a ``numba.prange`` driver); none does:
measured on this 2-core machine with the OpenMP layer, a parallel driver
cost ~6 ms of fixed overhead per call (400 ns/node at 2e4 nodes against
130 ns/node serial), and the energy integrator makes many small calls.

One generated module serves one *expression set* (the pieces' U1, U2, U3 and
V1, V2 with their parameter symbols); parameter values, ranges and folds are
runtime arguments, so one module serves a whole family.  The module has, for
every kernel family, a scalar function per piece (``_forms_0`` ...) and a
driver loop over points (``forms(pid, u, v, h, eps, params, out)``).

The output is deterministic: fixed symbol order, fixed CSE naming, floats
printed with ``repr``.  The header carries the SHA-256 of the symbolic
inputs, the generator, SymPy and Numba versions, and each kernel its op
count.  Files are written atomically.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import sympy as sp
from sympy.printing.precedence import precedence
from sympy.printing.pycode import PythonCodePrinter

from . import derive
from .atomic import write_atomic
from .symbols import eps, u, v

__all__ = [
    "GENERATOR_VERSION",
    "FAMILIES",
    "ExpressionSet",
    "Family",
    "family_expressions",
    "module_source",
    "generate",
    "inputs_hash",
]

#: Bump when the generated text changes for the same inputs.
GENERATOR_VERSION = "1"


class KernelPrinter(PythonCodePrinter):
    """Python printer tuned for Numba: integer powers as products, sqrt calls, repr floats."""

    def __init__(self) -> None:
        super().__init__({"fully_qualified_modules": True, "standard": "python3"})

    def _print_Float(self, expr: sp.Float) -> str:
        return repr(float(expr))

    def _print_Rational(self, expr: sp.Rational) -> str:
        return f"({float(expr.p)!r}/{float(expr.q)!r})"

    def _print_Integer(self, expr: sp.Integer) -> str:
        return repr(float(expr)) if abs(int(expr)) < 2**53 else repr(int(expr))

    def _print_Pow(self, expr: sp.Pow, rational: bool = False) -> str:
        base, ex = expr.args
        b = self.parenthesize(base, precedence(sp.Mul(2, 3, evaluate=False)) + 1, strict=False)
        if ex.is_Integer:
            n = int(ex)
            if 1 <= n <= 4:
                return "(" + "*".join([b] * n) + ")"
            if -4 <= n <= -1:
                return "(1.0/(" + "*".join([b] * (-n)) + "))"
        if ex == sp.Rational(1, 2):
            return f"math.sqrt({self._print(base)})"
        if ex == sp.Rational(-1, 2):
            return f"(1.0/math.sqrt({self._print(base)}))"
        if ex == sp.Rational(3, 2):
            return f"({b}*math.sqrt({self._print(base)}))"
        if ex == sp.Rational(-3, 2):
            return f"(1.0/({b}*math.sqrt({self._print(base)})))"
        return f"({b}**{self.parenthesize(ex, precedence(expr), strict=False)})"


_PRINTER = KernelPrinter()


def pycode(expr: sp.Expr) -> str:
    """Print ``expr`` as Numba-ready Python source.

    >>> pycode(sp.sqrt(u) / u**2)
    '(1.0/(u*math.sqrt(u)))'
    """
    return _PRINTER.doprint(expr)


# --------------------------------------------------------------------------
# What is generated
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class Family:
    """A kernel family: one scalar function per piece plus a driver loop.

    ``axis`` is ``"u"`` (piecewise, needs pid), ``"v"`` (meridian only) or
    ``"uv"`` (piecewise, needs pid).
    """

    name: str
    args: tuple[str, ...]
    outputs: tuple[str, ...]
    axis: str
    parallel: bool = False


FAMILIES: dict[str, Family] = {
    f.name: f
    for f in (
        Family("profile", ("u",), ("U1", "U2", "U1_1", "U2_1", "w", "P", "c2", "U3"), "u"),
        Family("theta", ("u", "h"), ("D", "f", "f_u", "ft_abs", "U3"), "u"),
        Family("meridian", ("v", "h"), ("V1", "V2", "V1_1", "V2_1", "Dz"), "v"),
        Family("forms", ("u", "v", "h", "eps"), ("E", "F", "G", "L", "M", "N", "W"), "uv"),
        Family("forms_rest", ("u", "v", "tau"), ("E", "F", "G", "L", "M", "N", "W"), "uv"),
        Family("curvature", ("u", "v", "h", "eps"), ("K", "H", "k1", "k2"), "uv"),
        Family("curvature_rest", ("u", "v", "tau"), ("K", "H", "k1", "k2"), "uv"),
        Family("normal", ("u", "v", "h", "eps"), ("n_r", "n_t", "n_z"), "uv"),
        Family("normal_rest", ("u", "v", "tau"), ("n_r", "n_t", "n_z"), "uv"),
        Family("bending", ("u", "v", "h", "eps"), ("dH2W", "ds2W", "trA2W", "trAsqW"), "uv"),
        Family("normal_delta", ("u", "v", "h", "eps"), ("n0_r", "n0_t", "n0_z", "dn_r", "dn_t", "dn_z"), "uv"),
    )
}

#: Families that also get a tensor-grid driver ``<name>_grid`` (energies).
GRID_FAMILIES: tuple[str, ...] = ("bending",)

#: The families a full model needs (shape, forms, curvature, fold normals).
ALL_FAMILIES: tuple[str, ...] = tuple(FAMILIES)


@dataclass(frozen=True)
class ExpressionSet:
    """The symbolic inputs of one generated module.

    Parameters
    ----------
    pieces : tuple of (U1, U2, U3)
        SymPy expressions in ``u`` and the parameters, one triple per piece.
    V1, V2 : sympy.Expr
        Expressions in ``v`` and the parameters.
    params : tuple of str
        Parameter names in the order of the kernels' ``params`` array.
    families : tuple of str
        Kernel families to generate.
    name : str
        Module name (file stem).
    """

    pieces: tuple[tuple[sp.Expr, sp.Expr, sp.Expr], ...]
    V1: sp.Expr
    V2: sp.Expr
    params: tuple[str, ...]
    families: tuple[str, ...] = ALL_FAMILIES
    name: str = "surface"


@cache
def generator_fingerprint() -> str:
    """SHA-256 of the generator's own source (codegen, derive, difference).

    Part of every inputs hash, so that a change of the generator makes every
    cached module stale without anyone having to remember to bump
    ``GENERATOR_VERSION``.
    """
    here = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for name in ("codegen.py", "derive.py", "difference.py"):
        h.update((here / name).read_bytes())
    return h.hexdigest()


def inputs_hash(es: ExpressionSet) -> str:
    """SHA-256 of everything that determines the generated text (not the versions)."""
    parts = [
        f"generator={GENERATOR_VERSION}:{generator_fingerprint()}",
        f"params={','.join(es.params)}",
        f"families={','.join(es.families)}",
    ]
    for k, (a, b, c) in enumerate(es.pieces):
        parts.append(f"piece{k}:{sp.srepr(a)}|{sp.srepr(b)}|{sp.srepr(c)}")
    parts.append(f"V:{sp.srepr(es.V1)}|{sp.srepr(es.V2)}")
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()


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
        "D": derive.to_jets(derive.theta_rate_difference(p), p),
        "V1": V1[0],
        "V2": V2[0],
        "V1_1": V1[1],
        "V2_1": V2[1],
        "Dz": derive.to_jets(derive.z_rate_difference(p), p),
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
            gg["ft_abs"] = g["ft"].subs(eps, 1)  # sqrt(Q)/f >= 0
            out.update({k: gg[k] for k in ("f", "f_u", "ft_abs")})
        for k, e in gg.items():
            out[k + suffix] = e
    out.update(_energy_expressions(derive.jet_geometry(u3_zero, "deformed")))
    return {k: _drop_even_sign_powers(e) for k, e in out.items()}


def _energy_expressions(g: dict[str, sp.Expr]) -> dict[str, sp.Expr]:
    """Bending densities and normal differences, all through cancellation-free deltas.

    K is h-invariant, E, F, G, W are h-free, so with Delta L = L(h) - L(0),
    Delta N = N(h) - N(0) (rewritten by :func:`goursat_sym.difference.delta`):

        Delta H = (Delta L G + Delta N E) / (2 W^2)          (M = 0)
        Delta s = Delta H (H + H0) / (s + s0),   s = sqrt(H^2 - K)

    (from s^2 - s0^2 = H^2 - H0^2).  The paper's density
    (Dk1)^2 + 2 nu Dk1 Dk2 + (Dk2)^2 = 2(1+nu) DH^2 + 2(1-nu) Ds^2, so the
    kernel returns DH^2 W and Ds^2 W; the Koiter density
    (1-nu) tr((g^-1 DII)^2) + nu (tr g^-1 DII)^2 needs tr(A^2) W and (tr A)^2 W
    with A = g^-1 diag(DL, DN).
    """
    from .difference import delta_triple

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
        "dH2W": dH**2 * W,
        "ds2W": ds**2 * W,
        "trA2W": (a11**2 + 2 * a12 * a21 + a22**2) * W,
        "trAsqW": (a11 + a22) ** 2 * W,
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
    if family == "theta":
        return [g["D"], g["f"], g["f_u"], g["ft_abs"], g["U3"]]
    return [g[o + suffix] if (o + suffix) in g else g[o] for o in fam.outputs]


# --------------------------------------------------------------------------
# Source text
# --------------------------------------------------------------------------

_HEADER = """\
# Generated by goursat_sym.codegen (generator {gen}) -- DO NOT EDIT.
# Regenerate: python scripts/generate_kernels.py   (user surfaces regenerate themselves)
# inputs-sha256: {sha}
# sympy {sympy_v}, numba {numba_v}
# module: {name}; pieces: {npieces}; params: {params}
# body-sha256: {body_sha}
# end-of-header
"""

#: ``nogil=True`` lets :meth:`goursat_sym.kernels.Kernels.__call__` run chunks on threads.
_DECOR = '@numba.njit(cache=True, nogil=True, error_model="numpy")'


def _jet_definitions(piece: tuple[sp.Expr, sp.Expr, sp.Expr], V1: sp.Expr, V2: sp.Expr) -> dict[sp.Symbol, sp.Expr]:
    js = derive.jet_symbols()
    defs: dict[sp.Symbol, sp.Expr] = {}
    for name, expr in zip(("U1", "U2", "U3"), piece):
        for k, s in enumerate(js[name]):
            defs[s] = sp.diff(expr, u, k)
    for name, expr in (("V1", V1), ("V2", V2)):
        for k, s in enumerate(js[name]):
            defs[s] = sp.diff(expr, v, k)
    return defs


def _param_symbols(names: Sequence[str]) -> dict[sp.Symbol, sp.Symbol]:
    return {sp.Symbol(n, real=True): sp.Symbol(f"p_{n}") for n in names}


def _rename_params(expr: sp.Expr, names: Sequence[str]) -> sp.Expr:
    rep = {s: sp.Symbol(f"p_{s.name}") for s in expr.free_symbols if s.name in set(names)}
    return expr.xreplace(rep)


def _ops(pairs: Sequence[tuple[sp.Symbol, sp.Expr]], exprs: Sequence[sp.Expr]) -> int:
    return int(sum(sp.count_ops(e) for _, e in pairs) + sum(sp.count_ops(e) for e in exprs))


def _scalar_function(
    fname: str,
    fam: Family,
    outputs: list[sp.Expr],
    jets: dict[sp.Symbol, sp.Expr],
    params: tuple[str, ...],
) -> tuple[str, int]:
    """Source of one scalar kernel and its op count."""
    needed: list[sp.Symbol] = []
    seen: set[sp.Symbol] = set()
    for e in outputs:
        for s in sorted(e.free_symbols, key=lambda s: s.name):
            if s in jets and s not in seen:
                seen.add(s)
                needed.append(s)
    needed.sort(key=lambda s: s.name)
    jet_exprs = [_rename_params(jets[s], params) for s in needed]
    jpairs, jred = sp.cse(jet_exprs, symbols=sp.numbered_symbols("_j"), order="canonical")
    opairs, ored = sp.cse(outputs, symbols=sp.numbered_symbols("_x"), order="canonical")
    used_params = sorted(
        {s.name[2:] for e in [*jred, *(x for _, x in jpairs)] for s in e.free_symbols if s.name.startswith("p_")}
    )
    ops = _ops(jpairs, jred) + _ops(opairs, ored)
    lines = [_DECOR, f"def {fname}({', '.join(fam.args)}, params):", f"    # ops: {ops}"]
    for name in used_params:
        lines.append(f"    p_{name} = params[{params.index(name)}]")
    for s, e in jpairs:
        lines.append(f"    {s} = {pycode(e)}")
    for s, e in zip(needed, jred):
        lines.append(f"    {s} = {pycode(e)}")
    for s, e in opairs:
        lines.append(f"    {s} = {pycode(e)}")
    rets = ", ".join(pycode(e) for e in ored)
    lines.append(f"    return ({rets},)")
    return "\n".join(lines) + "\n", ops


def _driver(fam: Family, npieces: int) -> str:
    """The loop over points that dispatches on the piece index."""
    n_out = len(fam.outputs)
    arrays = ", ".join(fam.args)
    if fam.axis == "v":
        head = f"def {fam.name}({arrays}, params, out):"
        call = f"_{fam.name}_0({', '.join(a + '[i]' for a in fam.args)}, params)"
        body = [f"        r = {call}"]
    else:
        head = f"def {fam.name}(pid, {arrays}, params, out):"
        body = ["        k = pid[i]"]
        for k in range(npieces):
            kw = "if" if k == 0 else "elif"
            call = f"_{fam.name}_{k}({', '.join(a + '[i]' for a in fam.args)}, params)"
            body.append(f"        {kw} k == {k}:")
            body.append(f"            r = {call}")
        body.append("        else:")
        body.append(f"            r = ({', '.join(['math.nan'] * n_out)},)")
    decor = _DECOR[:-1] + ", parallel=True)" if fam.parallel else _DECOR
    loop = "numba.prange" if fam.parallel else "range"
    lines = [decor, head, f'    """Outputs: {", ".join(fam.outputs)}."""', f"    for i in {loop}({fam.args[0]}.shape[0]):"]
    lines += body
    for j in range(n_out):
        lines.append(f"        out[i, {j}] = r[{j}]")
    return "\n".join(lines) + "\n"


def _classify(pairs: Sequence[tuple[sp.Symbol, sp.Expr]], u_atoms: set[sp.Symbol], v_atoms: set[sp.Symbol]):
    """Split CSE replacements into u-only, v-only (incl. constant) and mixed, keeping order."""
    dep: dict[sp.Symbol, tuple[bool, bool]] = {}

    def deps(e: sp.Expr) -> tuple[bool, bool]:
        du = dv = False
        for x in e.free_symbols:
            if x in u_atoms:
                du = True
            elif x in v_atoms:
                dv = True
            elif x in dep:
                a, b = dep[x]
                du, dv = du or a, dv or b
        return du, dv

    uo, vo, mx = [], [], []
    for sym, e in pairs:
        dep[sym] = deps(e)
        du, dv = dep[sym]
        (mx if du and dv else uo if du else vo).append((sym, e))
    return uo, vo, mx


def _grid_source(fname: str, es: ExpressionSet) -> tuple[str, tuple[int, ...]]:
    """A tensor-grid driver ``<fname>_grid``: u-only work once per u node, v-only once per v node.

    The jet-level CSE of the family is split into replacements that depend
    on the U jets (and eps) only, on the V jets only, or on both; the grid
    driver evaluates the first kind nu times, the second nv times and only
    the mixed kind nu nv times.
    """
    fam = FAMILIES[fname]
    js = derive.jet_symbols()
    U_jets = {x for n in ("U1", "U2", "U3") for x in js[n]}
    V_jets = {x for n in ("V1", "V2") for x in js[n]}
    u_atoms = U_jets | {eps}
    bodies: list[str] = []
    variants = sorted({bool(sp.sympify(p[2]) == 0) for p in es.pieces}, reverse=True)
    vjets = _jet_definitions(es.pieces[0], es.V1, es.V2)
    ops_out: list[int] = []
    for z in variants:
        tag = "z" if z else "g"
        outputs = family_expressions(fname, z)
        pairs, red = sp.cse(outputs, symbols=sp.numbered_symbols("_x"), order="canonical")
        uo, vo, mx = _classify(pairs, u_atoms, V_jets)
        mixed_syms = {x for _, e in mx for x in e.free_symbols} | {x for e in red for x in e.free_symbols}
        u_export = sorted((x for x in mixed_syms if x in U_jets or x in {q for q, _ in uo} or x == eps),
                          key=lambda q: q.name)
        v_export = sorted((x for x in mixed_syms if x in V_jets or x in {q for q, _ in vo}), key=lambda q: q.name)
        # v part (shared by all pieces of this variant)
        need_v = sorted({x for _, e in vo for x in e.free_symbols if x in V_jets} | {x for x in v_export if x in V_jets},
                        key=lambda q: q.name)
        bodies.append(_part_source(f"_{fname}_vpart_{tag}(v, h, params)", vjets, need_v, vo, v_export,
                                   es.params, "_k"))
        # mixed part
        lines = [_DECOR, f"def _{fname}_mixed_{tag}(a, b, h):", f"    # ops: {_ops(mx, red)}"]
        lines += [f"    {x} = a[{i}]" for i, x in enumerate(u_export)]
        lines += [f"    {x} = b[{i}]" for i, x in enumerate(v_export)]
        lines += [f"    {a} = {pycode(e)}" for a, e in mx]
        lines.append(f"    return ({', '.join(pycode(e) for e in red)},)")
        bodies.append("\n".join(lines) + "\n")
        ops_out.append(_ops(mx, red))
        # u part per piece of this variant
        for k, piece in enumerate(es.pieces):
            if bool(sp.sympify(piece[2]) == 0) != z:
                continue
            ujets = _jet_definitions(piece, es.V1, es.V2)
            need_u = sorted({x for _, e in uo for x in e.free_symbols if x in U_jets} | {x for x in u_export if x in U_jets},
                            key=lambda q: q.name)
            bodies.append(_part_source(f"_{fname}_upart_{k}(u, h, eps, params)", ujets, need_u, uo, u_export,
                                       es.params, "_j"))
    # driver
    n_out = len(fam.outputs)
    lines = [
        _DECOR,
        f"def {fname}_grid(pid, u, v, h, eps, params, out):",
        f'    """Outputs {", ".join(fam.outputs)} on the grid u x v: row i * len(v) + j."""',
        "    nv = v.shape[0]",
    ]
    for z in variants:
        tag = "z" if z else "g"
        lines += [
            f"    r0 = _{fname}_vpart_{tag}(v[0], h, params)",
            f"    B{tag} = np.empty((nv, len(r0)))",
            "    for j in range(nv):",
            f"        r = _{fname}_vpart_{tag}(v[j], h, params)",
            "        for q in range(len(r)):",
            f"            B{tag}[j, q] = r[q]",
        ]
    lines.append("    for i in range(u.shape[0]):")
    lines.append("        k = pid[i]")
    for k, piece in enumerate(es.pieces):
        tag = "z" if bool(sp.sympify(piece[2]) == 0) else "g"
        kw = "if" if k == 0 else "elif"
        lines += [
            f"        {kw} k == {k}:",
            f"            ra = _{fname}_upart_{k}(u[i], h, eps[i], params)",
            "            a = np.empty(len(ra))",
            "            for q in range(len(ra)):",
            "                a[q] = ra[q]",
            "            for j in range(nv):",
            f"                r = _{fname}_mixed_{tag}(a, B{tag}[j], h)",
        ]
        lines += [f"                out[i * nv + j, {o}] = r[{o}]" for o in range(n_out)]
    lines += ["        else:", "            for j in range(nv):"]
    lines += [f"                out[i * nv + j, {o}] = math.nan" for o in range(n_out)]
    bodies.append("\n".join(lines) + "\n")
    return "\n\n".join(bodies), tuple(ops_out)


def _part_source(signature: str, jets: dict[sp.Symbol, sp.Expr], need: list[sp.Symbol],
                 repls: Sequence[tuple[sp.Symbol, sp.Expr]], export: list[sp.Symbol], params: tuple[str, ...],
                 prefix: str) -> str:
    """A one-sided part of a grid kernel: the needed jets (own CSE), its replacements, the exported values."""
    jp, jr = sp.cse([_rename_params(jets[x], params) for x in need], symbols=sp.numbered_symbols(prefix),
                    order="canonical")
    lines = [_DECOR, f"def {signature}:", f"    # ops: {_ops(jp, jr) + _ops(repls, [])}"]
    lines += _param_lines([*jr, *(e for _, e in jp)], params)
    lines += [f"    {a} = {pycode(e)}" for a, e in jp] + [f"    {a} = {pycode(e)}" for a, e in zip(need, jr)]
    lines += [f"    {a} = {pycode(e)}" for a, e in repls]
    lines.append(f"    return ({', '.join(map(str, export))},)" if export else "    return (0.0,)")
    return "\n".join(lines) + "\n"


def _param_lines(exprs: Sequence[sp.Expr], params: tuple[str, ...]) -> list[str]:
    used = sorted({x.name[2:] for e in exprs for x in e.free_symbols if x.name.startswith("p_")})
    return [f"    p_{n} = params[{params.index(n)}]" for n in used]


def module_source(es: ExpressionSet) -> str:
    """The full text of the generated module for ``es`` (deterministic)."""
    import numba

    sha = inputs_hash(es)
    parts = [
        '"""Numba kernels of a Goursat surface, generated by goursat_sym. Do not edit."""\n',
        "import math\n\nimport numba\nimport numpy as np\n",
        f'INPUTS_SHA256 = "{sha}"',
        f'GENERATOR_VERSION = "{GENERATOR_VERSION}"',
        f"PARAMS = {tuple(es.params)!r}",
        f"N_PIECES = {len(es.pieces)}",
        f"U3_ZERO = {tuple(bool(sp.sympify(p[2]) == 0) for p in es.pieces)!r}",
        f"FAMILIES = {tuple(es.families)!r}",
        "OUTPUTS = {",
    ]
    for fname in es.families:
        parts.append(f"    {fname!r}: {FAMILIES[fname].outputs!r},")
    parts.append("}")
    op_lines = ["OPS = {"]
    bodies: list[str] = []
    for fname in es.families:
        fam = FAMILIES[fname]
        counts = []
        targets = range(1) if fam.axis == "v" else range(len(es.pieces))
        for k in targets:
            piece = es.pieces[0 if fam.axis == "v" else k]
            u3_zero = bool(sp.sympify(piece[2]) == 0)
            jets = _jet_definitions(piece, es.V1, es.V2)
            src, ops = _scalar_function(f"_{fname}_{k}", fam, family_expressions(fname, u3_zero), jets, es.params)
            bodies.append(src)
            counts.append(ops)
        bodies.append(_driver(fam, len(es.pieces)))
        op_lines.append(f"    {fname!r}: {tuple(counts)!r},")
        if fname in GRID_FAMILIES:
            src, gops = _grid_source(fname, es)
            bodies.append(src)
            op_lines.append(f"    {fname + '_grid'!r}: {gops!r},  # mixed (per grid point) part only")
    op_lines.append("}")
    parts += op_lines
    body = "\n".join(parts) + "\n\n\n" + "\n\n".join(bodies)
    header = _HEADER.format(
        gen=GENERATOR_VERSION,
        sha=sha,
        sympy_v=sp.__version__,
        numba_v=numba.__version__,
        name=es.name,
        npieces=len(es.pieces),
        params=", ".join(es.params) or "(none)",
        body_sha=hashlib.sha256(body.encode()).hexdigest(),
    )
    return header + body


def generate(es: ExpressionSet, directory: str | Path, filename: str | None = None) -> Path:
    """Write the module for ``es`` into ``directory`` atomically; return its path.

    Examples
    --------
    >>> import tempfile
    >>> es = ExpressionSet(pieces=((2 + sp.cos(u), sp.sin(u), sp.Integer(0)),),
    ...                    V1=sp.cos(v), V2=2*sp.sin(v), params=(), families=("profile",), name="demo")
    >>> generate(es, tempfile.mkdtemp()).name
    'demo.py'
    """
    path = Path(directory) / (filename or f"{es.name}.py")
    write_atomic(path, module_source(es))
    return path
