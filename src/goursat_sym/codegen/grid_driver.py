"""Source of the tensor-grid drivers ``<family>_grid`` (energies): u work once per u node, v work once per v node.

The jet-level CSE of the family is split into replacements that depend on
the U jets (and eps) only, on the V jets only, or on both.  The grid driver
evaluates the first kind once per u node (``_f_upart_k``, libm, per piece)
and the rest per grid node in a branch-free loop over v (``_f_row_<z|g>``)
that LLVM vectorises: the u values are loop invariants, the v-only values
are recomputed with the vectorisable sin/cos, the outputs are rows of
``out`` (shape (n_outputs, n_u n_v), node i * n_v + j).
``f_grid(pid, u, v, h, eps, params, out, ilo, ihi)`` fills the rows of the
u nodes ilo..ihi-1 (threads take disjoint ranges) and returns status bits
as the pointwise drivers do.
"""

from __future__ import annotations

from collections.abc import Sequence

import sympy as sp

from ..kernelspec import STATUS_LIBM, STATUS_MAYBE_NONFINITE
from ..symbolic.sensitivity import U_JET_NAMES, V_JET_NAMES
from ..symbolic.symbols import eps
from .arrays import UnsupportedForArrays, assignments, with_dels
from .expression_set import ExpressionSet
from .fragments import (
    DECOR,
    DECOR_INLINE,
    concrete_family,
    cse_list,
    ops,
    param_lines,
    piece_inputs,
    rename_params,
    u3_zero,
)
from .jetcode import jet_code, output_lines
from .layout import docstring
from .printer import arraycode, pycode

__all__ = ["grid_source"]


def _classify(
    pairs: Sequence[tuple[sp.Symbol, sp.Expr]], u_atoms: set[sp.Symbol], v_atoms: set[sp.Symbol]
) -> tuple[list[tuple[sp.Symbol, sp.Expr]], list[tuple[sp.Symbol, sp.Expr]], list[tuple[sp.Symbol, sp.Expr]]]:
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

    uo: list[tuple[sp.Symbol, sp.Expr]] = []
    vo: list[tuple[sp.Symbol, sp.Expr]] = []
    mx: list[tuple[sp.Symbol, sp.Expr]] = []
    for sym, e in pairs:
        dep[sym] = deps(e)
        du, dv = dep[sym]
        (mx if du and dv else uo if du else vo).append((sym, e))
    return uo, vo, mx


def _part_sources(
    signature: str,
    jets: dict[sp.Symbol, sp.Expr],
    need: list[sp.Symbol],
    repls: Sequence[tuple[sp.Symbol, sp.Expr]],
    export: list[sp.Symbol],
    params: tuple[str, ...],
    prefix: str,
) -> tuple[str, str | None]:
    """A one-sided part of a grid kernel (the needed jets with their own CSE, its replacements, the
    exported values) and its array twin ``<name>_np`` (:mod:`.arrays`: u of shape (n, 1), a tuple of
    arrays returned; None where a term has no elementwise form), from one CSE."""
    jp, jr = sp.cse(
        [rename_params(jets[x], params) for x in need], symbols=sp.numbered_symbols(prefix), order="canonical"
    )
    ret = f"    return ({', '.join(map(str, export))},)" if export else "    return (0.0,)"
    lines = [DECOR_INLINE, f"def {signature}:", f"    # Total ops: {ops(jp, jr) + ops(repls, [])}"]
    lines += ["    # Inputs: the parameters"]
    lines += param_lines([*jr, *(e for _, e in jp)], params)
    lines += [f"    # Jets ({len(jp)} intermediate terms)"]
    lines += [f"    {a} = {pycode(e)}" for a, e in jp] + [f"    {a} = {pycode(e)}" for a, e in zip(need, jr)]
    lines += [f"    # Intermediate terms ({len(repls)})"]
    lines += [f"    {a} = {pycode(e)}" for a, e in repls]
    lines += ["    # Outputs: the values the row kernel reads (its argument a)", ret]
    try:
        body = [*param_lines([*jr, *(e for _, e in jp)], params, indent=""), *assignments(jp)]
        body += assignments(list(zip(need, jr))) + assignments(repls)
    except UnsupportedForArrays:
        return "\n".join(lines) + "\n", None
    name, _, args = signature.partition("(")
    twin = [f"def {name}_np({args}:", "    # Array twin of the part above (NumPy)"]
    twin += ["    " + x for x in with_dels(body, keep=[*map(str, export), "u", "h", "eps", "params"])]
    return "\n".join(lines) + "\n", "\n".join([*twin, ret]) + "\n"


def _row_twin_source(
    name: str,
    u_export: list[sp.Symbol],
    vjets: dict[sp.Symbol, sp.Expr],
    need_v: list[sp.Symbol],
    rest: Sequence[tuple[sp.Symbol, sp.Expr]],
    red: Sequence[sp.Expr],
    params: tuple[str, ...],
) -> str:
    """The array twin of a row kernel: ``a`` the u parts' values ((n, 1) each), ``v`` of shape (1, n_v).

    Returns the outputs as a tuple of arrays (n, n_v) (or broadcastable to it).
    """
    jc = jet_code(need_v, vjets, params, "_k", arrays=True)
    body = [*jc.pre, *(f"{x} = a[{i}]" for i, x in enumerate(u_export)), *jc.body, *assignments(rest)]
    body += [f"_r{q} = {arraycode(e)}" for q, e in enumerate(red)]
    outs = [f"_r{q}" for q in range(len(red))]
    lines = [f"def {name}_np(a, v, h, params):", "    # Array twin of the row kernel above (NumPy)"]
    lines += ["    " + x for x in with_dels(body, keep=[*outs, "a", "v", "h", "params"])]
    lines.append(f"    return ({', '.join(outs)},)")
    return "\n".join(lines) + "\n"


def _row_source(
    name: str,
    u_export: list[sp.Symbol],
    vjets: dict[sp.Symbol, sp.Expr],
    need_v: list[sp.Symbol],
    vo: Sequence[tuple[sp.Symbol, sp.Expr]],
    mx: Sequence[tuple[sp.Symbol, sp.Expr]],
    red: Sequence[sp.Expr],
    params: tuple[str, ...],
) -> tuple[str, int]:
    """One row of the grid: a branch-free loop over v nodes with the u values fixed.

    The v-only work is recomputed per node inside the loop (with the
    vectorisable sin/cos and the parameter-only values hoisted, as in
    :mod:`.pointwise`): a table of v values read per node would be ~20
    loads from one 2-D array, whose aliasing with the output rows LLVM
    cannot rule out cheaply, and the loop would stay scalar.
    """
    jc = jet_code(need_v, vjets, params, "_k")
    n_ops = jc.ops + ops(vo, []) + ops(mx, red)
    outs = [f"o{q}" for q in range(len(red))]
    lines = [
        DECOR,
        f"def {name}(a, v_a, h, params, {', '.join(outs)}):",
        f"    # ops: {n_ops} per grid node, {jc.pairs} sin/cos pairs",
        f"    # Total ops: {n_ops + jc.hoisted_ops}",
        f"    # Inputs (parameters) and hoisted constants ({jc.n_consts})",
    ]
    lines += ["    " + x for x in jc.pre]
    lines += [f"    # Inputs: the values of the u node ({len(u_export)})"]
    lines += [f"    {x} = a[{i}]" for i, x in enumerate(u_export)]
    lines += ["    big = False", "    bad = False", "    for j in range(v_a.shape[0]):", "        v = v_a[j]"]
    lines += [f"        # Jets ({jc.pairs} sin/cos pairs, {jc.n_terms} intermediate terms)"]
    lines += ["        " + x for x in jc.body]
    lines += [f"        # Intermediate terms ({len(vo) + len(mx)})"]
    lines += [f"        {x} = {pycode(e)}" for x, e in (*vo, *mx)]
    lines += ["        # Outputs: the rows o0, o1, ..."]
    lines += ["        " + x for x in output_lines(outs, red, "j")]
    lines.append(f"    return big + {STATUS_MAYBE_NONFINITE} * bad")  # big: STATUS_LIBM (1)
    return "\n".join(lines) + "\n", n_ops


def grid_source(fname: str, es: ExpressionSet) -> tuple[str, tuple[int, ...]]:
    """Source of ``<fname>_grid`` and its parts; the op counts of the mixed parts (per grid node)."""
    fam = concrete_family(fname, tuple(es.params))
    inputs = [piece_inputs(fname, es, k) for k in range(len(es.pieces))]
    every = {x for _, jets in inputs for x in jets}
    U_jets = {x for x in every if x.name.split("_")[0] in U_JET_NAMES}
    V_jets = {x for x in every if x.name.split("_")[0] in V_JET_NAMES}
    u_atoms = U_jets | {eps}
    bodies: list[str] = []
    variants = sorted({u3_zero(p) for p in es.pieces}, reverse=True)
    vjets = inputs[0][1]
    ops_out: list[int] = []
    twins: list[str] | None = []  # the array twins (None: a term has no NumPy counterpart)
    for z in variants:
        tag = "z" if z else "g"
        first = next(k for k, p in enumerate(es.pieces) if u3_zero(p) == z)
        pairs, red = cse_list(inputs[first][0], "_x")
        uo, vo, mx = _classify(pairs, u_atoms, V_jets)
        mixed_syms = {x for _, e in mx for x in e.free_symbols} | {x for e in red for x in e.free_symbols}
        u_names = {q for q, _ in uo}
        v_names = {q for q, _ in vo}
        u_export = sorted((x for x in mixed_syms if x in U_jets or x in u_names or x == eps), key=lambda q: q.name)
        v_export = sorted((x for x in mixed_syms if x in V_jets or x in v_names), key=lambda q: q.name)
        need_v = sorted(
            {x for _, e in vo for x in e.free_symbols if x in V_jets} | {x for x in v_export if x in V_jets},
            key=lambda q: q.name,
        )
        src, n_ops = _row_source(f"_{fname}_row_{tag}", u_export, vjets, need_v, vo, mx, red, es.params)
        bodies.append(src)
        ops_out.append(n_ops)
        if twins is not None:
            try:
                twins.append(
                    _row_twin_source(f"_{fname}_row_{tag}", u_export, vjets, need_v, [*vo, *mx], red, es.params)
                )
            except UnsupportedForArrays:
                twins = None
        for k, piece in enumerate(es.pieces):
            if u3_zero(piece) != z:
                continue
            need_u = sorted(
                {x for _, e in uo for x in e.free_symbols if x in U_jets} | {x for x in u_export if x in U_jets},
                key=lambda q: q.name,
            )
            part_args = (f"_{fname}_upart_{k}(u, h, eps, params)", inputs[k][1], need_u, uo, u_export, es.params, "_j")
            part, part_twin = _part_sources(*part_args)
            bodies.append(part)
            if twins is not None:
                twins = None if part_twin is None else [*twins, part_twin]
    n_out = len(fam.outputs)
    rows = ", ".join(f"out[{o}, i * nv : (i + 1) * nv]" for o in range(n_out))
    doc = (
        f"Outputs {', '.join(fam.outputs)} on the rows ilo..ihi-1 of the grid u x v: out[:, i * len(v) + j]. "
        f"Returns status bits: {STATUS_LIBM} if an argument of sin/cos needs libm (then use the pointwise exact "
        f"driver), {STATUS_MAYBE_NONFINITE} if an output is not finite."
    )
    lines = [
        DECOR,
        f"def {fname}_grid(pid, u, v, h, eps, params, out, ilo, ihi):",
        docstring(doc, 4),
        "    nv = v.shape[0]",
        "    status = 0",
        "    for i in range(ilo, ihi):",
        "        k = pid[i]",
    ]
    # One call of each row kernel, after the pieces of its kind computed their u parts: the row's SIMD
    # loop stands once in the driver, not once per piece (for the banana's bending_dp_grid this made no
    # measurable difference to its 11 s of compilation, which is Numba typing the row, not LLVM).
    for n, z in enumerate(variants):
        tag = "z" if z else "g"
        ks = [k for k, p in enumerate(es.pieces) if u3_zero(p) == z]
        cond = " or ".join(f"k == {k}" for k in ks)
        lines.append(f"        {'if' if n == 0 else 'elif'} {cond}:")
        for j, k in enumerate(ks):
            part = f"a_{tag} = _{fname}_upart_{k}(u[i], h, eps[i], params)"
            if len(ks) == 1:
                lines.append(f"            {part}")
                continue
            branch = "else:" if j == len(ks) - 1 else f"{'if' if j == 0 else 'elif'} k == {k}:"
            lines.append(f"            {branch}")
            lines.append(f"                {part}")
        lines.append(f"            status |= _{fname}_row_{tag}(a_{tag}, v, h, params, {rows})")
    lines += ["        else:", "            for j in range(nv):"]
    lines += [f"                out[{o}, i * nv + j] = math.nan" for o in range(n_out)]
    lines.append("    return status")
    bodies.append("\n".join(lines) + "\n")
    if twins is not None:
        bodies += [*twins, _driver_twin_source(fname, es, variants, n_out)]
    return "\n\n".join(bodies), tuple(ops_out)


def _driver_twin_source(fname: str, es: ExpressionSet, variants: list[bool], n_out: int) -> str:
    """``<fname>_grid_np(pid, u, v, h, eps, params, o)``: the grid driver on arrays, all u nodes of a piece at once.

    ``o`` is the output viewed as (n_outputs, n_u, n_v).  Status 0: NumPy's sin/cos need no libm
    rerun; the caller screens the outputs.
    """
    doc = (
        f"Array twin of ``{fname}_grid`` (NumPy, for its first calls while Numba has not compiled it): the same "
        "values in ``o[q, i, j]`` (``o``: the output as (n_outputs, len(u), len(v))) for every u node."
    )
    lines = [f"def {fname}_grid_np(pid, u, v, h, eps, params, o):", docstring(doc, 4), "    vv = v.reshape(1, -1)"]
    for z in variants:
        tag = "z" if z else "g"
        for k, piece in enumerate(es.pieces):
            if u3_zero(piece) != z:
                continue
            lines += [
                f"    sel = np.flatnonzero(pid == {k})",
                "    if sel.size:",
                f"        a = _{fname}_upart_{k}_np(u[sel].reshape(-1, 1), h, eps[sel].reshape(-1, 1), params)",
                f"        r = _{fname}_row_{tag}_np(a, vv, h, params)",
                f"        for q in range({n_out}):",
                "            o[q, sel] = r[q]",
            ]
    lines += [
        f"    sel = np.flatnonzero(np.logical_or(pid < 0, pid >= {len(es.pieces)}))",
        "    if sel.size:",
        "        o[:, sel] = math.nan",
        "    return 0",
    ]
    return "\n".join(lines) + "\n"
