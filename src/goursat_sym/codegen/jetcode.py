"""The per-point code shared by the vectorised loops: jets with hoisted constants and staged sin/cos, outputs.

:func:`jet_code` turns the jets a loop needs into the lines before the loop
(parameter loads, parameter-only values, :mod:`.hoist`) and the lines of its
body (sin/cos pairs from :func:`goursat_sym.runtime.vecmath.sincos` with the
``big`` flag, then the jets); :func:`output_lines` writes the outputs and ORs
the ``bad`` flag.  Used by :mod:`.pointwise` (one loop per piece) and
:mod:`goursat_sym.codegen.grid_driver` (one loop per grid row).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import sympy as sp

from .fragments import cse_list, ops, param_lines, rename_params
from .hoist import hoist_constants, stage_trig
from .printer import arraycode, pycode

__all__ = ["JetCode", "jet_code", "output_lines"]


@dataclass(frozen=True)
class JetCode:
    """Lines before the loop, lines of its body (both unindented), per-point op count, sin/cos pairs, hoisted ops.

    ``n_consts``: hoisted constants and their shared terms; ``n_terms``: intermediate terms of the jets.
    """

    pre: list[str]
    body: list[str]
    ops: int
    pairs: int
    hoisted_ops: int
    n_consts: int = 0
    n_terms: int = 0


def jet_code(
    needed: Sequence[sp.Symbol],
    jets: dict[sp.Symbol, sp.Expr],
    params: tuple[str, ...],
    prefix: str,
    arrays: bool = False,
) -> JetCode:
    """The code computing the jets ``needed`` per point (CSE symbols ``<prefix><i>``).

    ``arrays``: the same statements for NumPy arrays (:func:`~.printer.arraycode`;
    :func:`~goursat_sym.runtime.vecmath.sincos_arrays` for the pairs, NaN beyond its range, no
    ``big`` flag: a non-finite output makes the caller compute compiled).
    """
    code = arraycode if arrays else pycode
    psyms = {sp.Symbol(f"p_{n}") for n in params}
    consts, jet_exprs = hoist_constants([rename_params(jets[s], params) for s in needed], psyms)
    stages, jet_exprs = stage_trig(jet_exprs, psyms)
    cpairs, cred = cse_list([e for _, e in consts], "_q")
    jpairs, jred = cse_list(jet_exprs, prefix)
    staged = [(cse_list([a for _, a, _, _ in st], f"_a{i}_"), st) for i, st in enumerate(stages)]
    every = [*cred, *(e for _, e in cpairs), *jred, *(e for _, e in jpairs)]
    every += [e for (p, r), _ in staged for e in (*r, *(x for _, x in p))]
    pre = [x.strip() for x in param_lines(every, params)]
    pre += [f"{s} = {code(e)}" for s, e in cpairs] + [f"{s} = {code(e)}" for (s, _), e in zip(consts, cred)]
    body: list[str] = []
    for (apairs, ared), st in staged:
        body += [f"{s} = {code(e)}" for s, e in apairs]
        for (t, _, s, c), e in zip(st, ared):
            if arrays:
                body += [f"{t} = {code(e)}", f"{s}, {c} = sincos_arrays({t})"]
            else:
                body += [f"{t} = {code(e)}", f"big |= needs_libm({t})", f"{s}, {c} = sincos({t})"]
    body += [f"{s} = {code(e)}" for s, e in jpairs] + [f"{s} = {code(e)}" for s, e in zip(needed, jred)]
    n_ops = ops(jpairs, jred) + sum(ops(p, r) for (p, r), _ in staged)
    n_terms = len(jpairs) + sum(len(p) for (p, _), _ in staged)
    return JetCode(
        pre, body, n_ops, sum(len(st) for st in stages), ops(cpairs, cred), len(cpairs) + len(consts), n_terms
    )


def output_lines(outs: Sequence[str], exprs: Sequence[sp.Expr], index: str) -> list[str]:
    """``o[index] = value`` for every output, ORing ``bad`` where a value is not finite (unindented)."""
    lines = []
    for q, (o, e) in enumerate(zip(outs, exprs)):
        lines += [f"_r{q} = {pycode(e)}", f"bad |= not (abs(_r{q}) < math.inf)", f"{o}[{index}] = _r{q}"]
    return lines
