"""Source of the pointwise kernels: vectorised block loops per piece in a driver, and the libm variant.

For a family ``f`` flagged ``vectorised`` in :mod:`goursat_sym.kernelspec` the module gets

* ``f(pid, <arrays>, params, out, lo, hi, loc_f, loc_i)``: the driver.  It
  walks the points lo..hi-1 in blocks (:mod:`goursat_sym.runtime.blocks`);
  each block's points of piece k run through piece k's branch-free loop
  (:func:`block_lines`, written into the driver): parameter-only
  subexpressions computed once per block
  (:func:`~goursat_sym.codegen.hoist.hoist_constants`), sin and cos of
  point-dependent arguments in pairs from
  :func:`goursat_sym.runtime.vecmath.sincos` (vectorisable; libm's are not
  with the registry's llvmlite), so LLVM vectorises the whole loop.
  Outputs are the rows of ``out`` (shape (n_outputs, n)); any input of
  length 1 is broadcast; with location tables (``loc_f``, ``loc_i``
  non-empty) the piece ids and panel signs are computed per block
  (:func:`goursat_sym.runtime.blocks.locate_block`) instead of read, so no
  array of them is made.  Returns the status bits of
  :mod:`goursat_sym.kernelspec`: ``STATUS_LIBM`` when an argument of
  sin/cos needs libm (:func:`~goursat_sym.runtime.vecmath.needs_libm`:
  beyond ``XMAX`` or not finite), ``STATUS_MAYBE_NONFINITE`` when an
  output is not finite (the caller looks for the rows only then).
* ``_f_k(<scalars>, params)`` and ``f_exact(...)`` (same arguments as the
  driver): the same outputs point by point with libm, compiled only when a
  driver reports bit 1 or a call has fewer points than the vectorised loop
  pays for.  ``f_exact`` locates a point (with tables) by
  :func:`goursat_sym.runtime.blocks.locate_point` only when it leaves the
  interval of the previous one, and ``_f_k`` is inlined by Numba
  (``inline="always"``), so each kernel is compiled once, inside its driver.

A family that is not vectorised gets only the point-by-point driver, as
``f`` and ``f_exact``.  The point-by-point drivers return
``STATUS_MAYBE_NONFINITE`` ("outputs not screened"), so a caller that cares
checks them for non-finite values (:meth:`goursat_sym.runtime.kernels.Kernels.rows` does).
"""

from __future__ import annotations

from collections.abc import Sequence

import sympy as sp

from ..kernelspec import STATUS_LIBM, STATUS_MAYBE_NONFINITE, Family
from .fragments import DECOR, DECOR_INLINE, cse_list, needed_jets, ops, param_lines, rename_params
from .hoist import shared_reciprocals
from .jetcode import jet_code, output_lines
from .layout import docstring
from .printer import pycode

__all__ = ["block_lines", "driver_source", "scalar_source", "exact_driver_source", "empty_family_source"]


def _arrays(fam: Family) -> list[str]:
    return [f"{a}_a" for a in fam.args]


def block_lines(
    k: int,
    fam: Family,
    outputs: list[sp.Expr],
    jets: dict[sp.Symbol, sp.Expr],
    params: tuple[str, ...],
    arrays: Sequence[str],
    outs: Sequence[str],
    indent: str,
) -> tuple[list[str], int]:
    """The code of piece k's block: parameter-only values, then one branch-free loop over ``arrays[0]``.

    The loop ORs ``big`` (a sin/cos argument needs libm) and ``bad`` (an output
    is not finite); returns the lines and the op count per point (sin/cos
    pairs not counted).
    """
    needed = needed_jets(outputs, jets)
    jc = jet_code(needed, jets, params, "_j")
    opairs, ored = cse_list(shared_reciprocals(outputs), "_x")
    per_point = jc.ops + ops(opairs, ored)
    i1, i2 = indent, indent + "    "
    lines = [f"{i1}# piece {k}: {per_point} ops per point, {jc.pairs} sin/cos pairs, {jc.hoisted_ops} per block"]
    lines += [f"{i1}# Total ops: {per_point + jc.hoisted_ops}"]
    lines += [f"{i1}# Inputs (parameters) and hoisted constants ({jc.n_consts})"]
    lines += [i1 + x for x in jc.pre]
    lines += [f"{i1}for i in range({arrays[0]}.shape[0]):"]
    lines += [f"{i2}# Inputs: {', '.join(fam.args)}"]
    lines += [f"{i2}{a} = {arr}[i]" for a, arr in zip(fam.args, arrays)]
    lines += [f"{i2}# Jets ({jc.pairs} sin/cos pairs, {jc.n_terms} intermediate terms)"]
    lines += [i2 + x for x in jc.body]
    lines += [f"{i2}# Intermediate terms ({len(opairs)})"]
    lines += [f"{i2}{s} = {pycode(e)}" for s, e in opairs]
    lines += [f"{i2}# Outputs: {', '.join(fam.outputs)}"]
    lines += [i2 + x for x in output_lines(outs, ored, "i")]
    return lines, per_point


def driver_source(fname: str, fam: Family, blocks: Sequence[list[str]]) -> str:
    """Source of the driver ``<fname>``: blocks of points through the loop of their piece (``blocks[k]``).

    The loops are written into the driver (not called): LLVM would inline
    separately compiled block functions and optimise them twice.
    """
    npieces = len(blocks)
    arrays = _arrays(fam)
    n_out = len(fam.outputs)
    v_axis = fam.axis == "v"
    pieces = 1 if v_axis else npieces
    sign_arg = next((j for j, a in enumerate(fam.args) if a in ("eps", "tau")), None)
    head = (
        f"def {fname}({', '.join(arrays)}, params, out, lo, hi):"
        if v_axis
        else f"def {fname}(pid, {', '.join(arrays)}, params, out, lo, hi, loc_f, loc_i):"
    )
    doc = (
        f"Outputs {', '.join(fam.outputs)} of the points lo..hi-1 into out[:, lo:hi] (inputs of length 1 are "
        "broadcast). "
    )
    if not v_axis:
        doc += (
            "With a non-empty loc_f the piece ids (and panel signs) come from the tables (blocks.locate_block) "
            "and pid (and the sign argument) are not read. "
        )
    doc += (
        f"Returns status bits: {STATUS_LIBM} if an argument of sin/cos needs libm (then run {fname}_exact), "
        f"{STATUS_MAYBE_NONFINITE} if an output is not finite."
    )
    lines = [DECOR, head, docstring(doc, 4)]
    lines += [f"    b{j} = np.empty(BLOCK)" for j in range(len(arrays))]
    lines += [
        f"    bo = np.empty(({n_out}, BLOCK))",
        "    idx = np.empty(BLOCK, dtype=np.int64)",
        "    big = False",
        "    bad = False",
    ]
    if not v_axis:
        lines += [
            "    located = loc_f.shape[0] > 0",
            "    pb = np.empty(BLOCK, dtype=np.int64)",
            "    sb = np.empty(BLOCK)",
        ]
    lines += ["    for c in range(lo, hi, BLOCK):", "        m = min(BLOCK, hi - c)"]
    if v_axis:
        lines.append("        first = 0")
    else:
        lines += [
            "        if located:",
            f"            locate_block({arrays[0]}, c, m, loc_f, loc_i, pb, sb)",
            f"            first = block_piece(pb, 0, m, {npieces})",
            "        else:",
            f"            first = block_piece(pid, c, m, {npieces})",
        ]
    lines += [
        f"        for k in range({pieces}):",
        "            if first >= 0:",
        "                if k != first:",
        "                    continue",
        "                cnt = m",
        "                run = True",
        "            else:",
        "                cnt = select(pb, 0, m, k, idx) if located else select(pid, c, m, k, idx)"
        if not v_axis
        else "                cnt = 0",
        "                if cnt == 0:",
        "                    continue",
        "                run = False",
    ]
    for j, a in enumerate(arrays):
        if j == sign_arg:
            lines += [
                "            if located:",
                f"                x{j} = take(sb, 0, m, idx, cnt, run, b{j})",
                "            else:",
                f"                x{j} = take({a}, c, m, idx, cnt, run, b{j})",
            ]
        else:
            lines.append(f"            x{j} = take({a}, c, m, idx, cnt, run, b{j})")
    lines += ["            if run:"]
    lines += [f"                q{q} = out[{q}, c : c + m]" for q in range(n_out)]
    lines += ["            else:"]
    lines += [f"                q{q} = bo[{q}, :cnt]" for q in range(n_out)]
    for k in range(pieces):
        lines += [f"            {'if' if k == 0 else 'elif'} k == {k}:", *blocks[k]]
    lines += [
        "            if not run:",
        "                scatter(bo, out, c, idx, cnt)",
        f"    return big + {STATUS_MAYBE_NONFINITE} * bad",
    ]  # big: STATUS_LIBM (1)
    return "\n".join(lines) + "\n"


def scalar_source(
    fname: str, k: int, fam: Family, outputs: list[sp.Expr], jets: dict[sp.Symbol, sp.Expr], params: tuple[str, ...]
) -> tuple[str, int]:
    """Source of the libm scalar kernel ``_<fname>_<k>(<scalars>, params)`` and its op count."""
    needed = needed_jets(outputs, jets)
    jpairs, jred = cse_list([rename_params(jets[s], params) for s in needed], "_j")
    opairs, ored = cse_list(outputs, "_x")
    n_ops = ops(jpairs, jred) + ops(opairs, ored)
    lines = [DECOR_INLINE, f"def _{fname}_{k}({', '.join(fam.args)}, params):", f"    # Total ops: {n_ops}"]
    lines += [f"    # Inputs: {', '.join(fam.args)} and the parameters"]
    lines += param_lines([*jred, *(x for _, x in jpairs)], params)
    lines += [f"    # Jets of piece {k} ({len(jpairs)} intermediate terms)"]
    lines += [f"    {s} = {pycode(e)}" for s, e in jpairs]
    lines += [f"    {s} = {pycode(e)}" for s, e in zip(needed, jred)]
    lines += [f"    # Intermediate terms ({len(opairs)})"]
    lines += [f"    {s} = {pycode(e)}" for s, e in opairs]
    lines += [f"    # Outputs: {', '.join(fam.outputs)}"]
    # each output a local first: Numba cannot build a long tuple display whose items branch (conditional
    # expressions of Piecewise)
    lines += [f"    _r{q} = {pycode(e)}" for q, e in enumerate(ored)]
    lines.append(f"    return ({', '.join(f'_r{q}' for q in range(len(ored)))},)")
    return "\n".join(lines) + "\n", n_ops


def exact_driver_source(fname: str, fam: Family, npieces: int) -> str:
    """Source of ``<fname>_exact``: the driver's contract, point by point with the libm kernels.

    For a family that is not vectorised this is its driver (``<fname>``, returning 0, with
    ``<fname>_exact`` an alias).
    """
    name = f"{fname}_exact" if fam.vectorised else fname
    arrays = _arrays(fam)
    n_out = len(fam.outputs)
    args = ", ".join(fam.args)
    if fam.axis == "v":
        lines = [
            DECOR,
            f"def {name}({', '.join(arrays)}, params, out, lo, hi):",
            f'    """{fname} with libm sin/cos (any argument)."""',
            "    for i in range(lo, hi):",
        ]
        lines += [f"        {a} = {arr}[i if {arr}.shape[0] > 1 else 0]" for a, arr in zip(fam.args, arrays)]
        lines.append(f"        r = _{fname}_0({args}, params)")
        lines += [f"        out[{q}, i] = r[{q}]" for q in range(n_out)]
        return _finish(lines, fname, fam)
    lines = [
        DECOR,
        f"def {name}(pid, {', '.join(arrays)}, params, out, lo, hi, loc_f, loc_i):",
        f'    """{fname} with libm sin/cos (any argument); unknown piece ids give NaN."""',
        "    located = loc_f.shape[0] > 0",
        "    k_at, s_at, lo_at, hi_at = 0, 1.0, np.inf, -np.inf  # located: the last point's piece, sign, interval",
        "    for i in range(lo, hi):",
    ]
    for a, arr in zip(fam.args, arrays):
        lines.append(f"        {a} = {arr}[i if {arr}.shape[0] > 1 else 0]")
    sign = next((a for a in fam.args if a in ("eps", "tau")), None)
    lines += [
        "        if located:",
        f"            if not ({fam.args[0]} >= lo_at and {fam.args[0]} < hi_at):",
        f"                k_at, s_at, lo_at, hi_at = locate_point({fam.args[0]}, loc_f, loc_i)",
        "            k = k_at",
        *([f"            {sign} = s_at"] if sign else []),
        "        else:",
        "            k = pid[i if pid.shape[0] > 1 else 0]",
    ]
    for k in range(npieces):
        lines += [
            f"        {'if' if k == 0 else 'elif'} k == {k}:",
            f"            r = _{fname}_{k}({args}, params)",
        ]
    lines += [
        "        else:",
        f"            for q in range({n_out}):",
        "                out[q, i] = math.nan",
        "            continue",
    ]
    lines += [f"        out[{q}, i] = r[{q}]" for q in range(n_out)]
    return _finish(lines, fname, fam)


def _finish(lines: list[str], fname: str, fam: Family) -> str:
    lines.append(f"    return {STATUS_MAYBE_NONFINITE}  # outputs not screened: the caller checks them")
    if not fam.vectorised:
        lines += ["", "", f"{fname}_exact = {fname}"]
    return "\n".join(lines) + "\n"


def empty_family_source(fname: str, fam: Family, grid: bool) -> str:
    """The drivers of a family with no outputs: a sensitivity family of a surface without parameters.

    Nothing is derived for it (``bending_dp`` alone takes ~40 s of SymPy on the README surface,
    all of it for columns that do not exist); the drivers keep their signatures, touch nothing
    and report every output finite (status 0), so the module stays valid Python whatever the
    family.  ``<fname>_exact`` is the same function, and a grid family gets ``<fname>_grid``.
    """
    arrays = ", ".join(_arrays(fam))
    sig = f"{arrays}, params, out, lo, hi" if fam.axis == "v" else f"pid, {arrays}, params, out, lo, hi, loc_f, loc_i"
    lines = [
        DECOR,
        f"def {fname}({sig}):",
        f'    """{fname}: no outputs (the surface has no parameters)."""',
        "    return 0",
        "",
        "",
        f"{fname}_exact = {fname}",
    ]
    if grid:
        lines += [
            "",
            "",
            DECOR,
            f"def {fname}_grid(pid, u, v, h, eps, params, out, ilo, ihi):",
            f'    """{fname} on a grid: no outputs (the surface has no parameters)."""',
            "    return 0",
        ]
    return "\n".join(lines) + "\n"
