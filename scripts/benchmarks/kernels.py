"""Section 1: curvatures (K, H, k1, k2): the public call and the kernel against lambdify and SymEngine LLVM.

The public ``s.curvatures(u, v, h)`` (what a user calls: its check pass, the
pieces and panel signs located inside the driver, the output arrays) and the
kernel alone (``s.kernels("curvature", ...)`` with the piece ids and signs
given) are timed in the same interleaved rounds as the peers, on the same
points.  The profile of the kernel is :mod:`.kernel_profile`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np

from goursat_sym.model.surface import GoursatSurface
from goursat_sym.runtime.profile import piece_index
from goursat_sym.symbolic.symbols import eps, h, u, v

from .cases import AGREE_TOL, EPS_VALUE, H_VALUE, PIECE, SURFACE_ARGS, curvature_surface
from .common import Config, Report, best_of_interleaved, fmt_ratio, max_rel_diff, table, time_budget
from .expressions import cse_ops, family_exprs, symengine_lambdify
from .machine import (
    div_sqrt_ns,
    flop_rate,
    lanes,
    loop_asm_counts,
    simd_flop_rate,
    simd_loop_asm,
    simd_width,
    sincos_ns,
)
from .source import block_source, find_function, loop_counts

__all__ = ["KernelCase", "build_kernel_case", "as_n4", "section_kernels", "simd_limit_ns"]

HEADING = "## 1. Curvatures (K, H, k1, k2): the public call and the kernel"

#: Methods timed in the interleaved rounds (lambdify without CSE is timed apart, within a budget).
FAST = ("numba1", "numba2", "public", "public_all", "lambdify_cse", "symengine")


@dataclass
class KernelCase:
    """The banana curvature case with every method built on the same points.

    ``uu, vv`` are random points of piece ``PIECE``; ``ua`` random u over all
    three arcs (with ``pid_a``, ``ee_a`` its piece ids and panel signs) for
    the public call's all-arcs row.
    """

    s: GoursatSurface
    mod: ModuleType
    exprs: list[Any]
    fns: dict[str, Callable[..., Any]]
    build_s: dict[str, float]
    uu: np.ndarray
    vv: np.ndarray
    hh: np.ndarray
    ee: np.ndarray
    pid: np.ndarray
    X: np.ndarray | None
    ua: np.ndarray
    pid_a: np.ndarray
    ee_a: np.ndarray


def build_kernel_case(n_max: int, seed: int) -> KernelCase:
    """Points, the public call, the generated kernel and the lambdify / SymEngine peers on the same expressions."""
    import sympy as sp

    s = curvature_surface()
    piece = s.pieces[PIECE]
    rng = np.random.default_rng(seed)
    uu, vv = rng.uniform(*piece.u_range, n_max), rng.uniform(*s.v_range, n_max)
    ua = rng.uniform(*s.u_range, n_max)
    hh, ee = np.full(n_max, H_VALUE), np.full(n_max, EPS_VALUE)
    pid = np.full(n_max, PIECE, dtype=np.int64)
    kern = s.kernels
    build: dict[str, float] = {}
    t0 = time.perf_counter()
    exprs = family_exprs(s, PIECE, "curvature")
    build["substitution"] = time.perf_counter() - t0
    fns: dict[str, Callable[..., Any]] = {
        "numba1": lambda a, b, c, d, p: kern("curvature", s.param_values, a, b, c, d, pid=p, threads=1),
        "numba2": lambda a, b, c, d, p: kern("curvature", s.param_values, a, b, c, d, pid=p, threads=2),
        "public": lambda a, b, c, d, p: s.curvatures(a, b, H_VALUE),
        "public_all": lambda a, b, c, d, p: s.curvatures(ua[: a.shape[0]], b, H_VALUE),
    }
    for cse in (True, False):
        t0 = time.perf_counter()
        f = sp.lambdify((u, v, h, eps), exprs, "numpy", cse=cse)
        build[f"lambdify cse={cse}"] = time.perf_counter() - t0
        fns["lambdify_cse" if cse else "lambdify_nocse"] = lambda a, b, c, d, p, f=f: f(a, b, c, d)
    X = None
    f_se = symengine_lambdify([u, v, h, eps], exprs, build)
    if f_se is not None:
        X = np.ascontiguousarray(np.column_stack([uu, vv, hh, ee]))
        fns["symengine"] = lambda a, b, c, d, p: f_se(X[: a.shape[0]])
    fns["numba1"](uu[:2], vv[:2], hh[:2], ee[:2], pid[:2])  # the curvature family loaded (or provided) now
    return KernelCase(
        s,
        kern.module,
        exprs,
        fns,
        build,
        uu,
        vv,
        hh,
        ee,
        pid,
        X,
        ua,
        piece_index(s.junctions, ua),
        s.structure.eps_at(ua),
    )


def as_n4(method: str, r: Any, n: int) -> np.ndarray:
    """A method's result as an (n, 4) array (lambdify returns a list of 4 arrays or scalars, the public call a
    named tuple of 4 arrays)."""
    if method.startswith(("lambdify", "public")):
        return np.column_stack([np.broadcast_to(np.asarray(x, float), (n,)) for x in r])
    return np.asarray(r).reshape(n, 4)


def simd_limit_ns(ops: int, pairs: int, n_sqrt: int, n_div: int, m: dict[str, Any]) -> dict[str, float]:
    """Lower bounds [ns/point] of a vectorised loop from the measured packed costs in ``m`` (:func:`_machine`).

    ``fp``: the ops other than sqrt and division at the packed flop rate plus
    the sin/cos pairs at the measured cost of one (in L1); ``divider``: the
    square roots and divisions at the packed divider's measured throughput
    (a separate unit: it runs beside the multiply and add ports); ``limit``:
    the larger of the two.

    >>> m = {"simd_rate": 50e9, "sincos": {"vecmath_l1": 1.5}, "div_sqrt": {"div": 0.5, "sqrt": 1.0}}
    >>> simd_limit_ns(110, 2, 4, 6, m)
    {'fp': 5.0, 'divider': 7.0, 'limit': 7.0}
    """
    fp = (ops - n_sqrt - n_div) / m["simd_rate"] * 1e9 + pairs * m["sincos"]["vecmath_l1"]
    divider = n_sqrt * m["div_sqrt"]["sqrt"] + n_div * m["div_sqrt"]["div"]
    return {"fp": fp, "divider": divider, "limit": max(fp, divider)}


def _loop_asm(kc: KernelCase) -> tuple[str, dict[str, int] | None]:
    """The function holding piece PIECE's vectorised loop and :func:`.machine.packed_counts` of a fresh compile.

    ``_curvature_blk_<k>`` where the generator writes one; else the driver
    ``curvature`` (every piece's loop inside it).
    """
    x = np.full(64, 0.5)
    blk = find_function(kc.mod, f"_curvature_blk_{PIECE}")
    if blk is not None:
        o = [np.empty(64) for _ in range(4)]
        return f"_curvature_blk_{PIECE}", loop_asm_counts(
            blk, x * 0.3, x * 0.2, x * 0 + H_VALUE, x * 0 + EPS_VALUE, kc.s.param_values, *o
        )
    drv = kc.mod.curvature
    return "curvature", loop_asm_counts(
        drv,
        np.zeros(64, dtype=np.int64),
        x * 0.3,
        x * 0.2,
        x * 0 + H_VALUE,
        x * 0 + EPS_VALUE,
        kc.s.param_values,
        np.empty((4, 64)),
        0,
        64,
        np.empty(0),
        np.empty(0, dtype=np.int64),
    )


def _machine(cfg: Config, kc: KernelCase) -> dict[str, Any]:
    """The machine's packed and scalar rates, the sin/cos pair, division and sqrt costs, and the kernel loop's
    vector width (machine code of a fresh compile; not in a quick run)."""
    simd_asm = simd_loop_asm()
    where, kern_asm = ("curvature", None) if cfg.quick else _loop_asm(kc)  # the fresh compile: ~10 s
    return {
        "flop_rate": flop_rate(cfg.repeats),
        "simd_rate": simd_flop_rate(cfg.repeats),
        "sincos": sincos_ns(cfg.repeats),
        "div_sqrt": div_sqrt_ns(cfg.repeats),
        "simd_asm": simd_asm,
        "kernel_asm": kern_asm,
        "kernel_asm_fn": where,
        "simd_lanes": None if simd_asm is None else lanes(simd_asm),
        "kernel_lanes": None if kern_asm is None else lanes(kern_asm),
        "cpu_lanes": simd_width(),
    }


def section_kernels(cfg: Config, rep: Report) -> KernelCase:
    kc = build_kernel_case(max(cfg.sizes), cfg.seed)
    mach = _machine(cfg, kc)
    (ops, pairs, per_call), src = block_source(kc.mod, "curvature", PIECE)
    loop = loop_counts(src)
    ops_cse, trig_cse = cse_ops(kc.exprs)
    have_se = "symengine" in kc.fns
    fast = [m for m in FAST if m in kc.fns]
    ns: dict[int, dict[str, float]] = {}
    worst: dict[str, float] = {}
    identical = True
    for n in cfg.sizes:
        a = (kc.uu[:n], kc.vv[:n], kc.hh[:n], kc.ee[:n], kc.pid[:n])
        timed = best_of_interleaved({m: (lambda m=m, a=a: kc.fns[m](*a)) for m in fast}, cfg.repeats)
        if n == min(cfg.sizes):
            kc.fns["lambdify_nocse"](*a)  # warm-up once
        timed["lambdify_nocse"] = time_budget(lambda a=a: kc.fns["lambdify_nocse"](*a), cfg.repeats, cfg.nocse_budget)
        ns[n] = {m: t * 1e9 / n for m, (t, _) in timed.items()}
        ref = timed["numba1"][1]
        identical &= bool(np.array_equal(timed["numba2"][1], ref))
        for m in ("public", "lambdify_cse", "lambdify_nocse", "symengine"):
            if m in timed:
                worst[m] = max(worst.get(m, 0.0), max_rel_diff(as_n4(m, timed[m][1], n), ref))
        ref_all = kc.s.kernels(
            "curvature", kc.s.param_values, kc.ua[:n], kc.vv[:n], H_VALUE, kc.ee_a[:n], pid=kc.pid_a[:n]
        )
        worst["public_all"] = max(
            worst.get("public_all", 0.0), max_rel_diff(as_n4("public_all", timed["public_all"][1], n), ref_all)
        )
        del timed, ref_all
    bound = simd_limit_ns(ops, pairs, loop["sqrt"], loop["div"], mach)
    rep.values.update(
        kernel_ns=ns,
        ops=ops,
        pairs=pairs,
        per_call_ops=per_call,
        loop=loop,
        ops_cse=ops_cse,
        trig_cse=trig_cse,
        bound=bound,
        limit_ns=bound["limit"],
        have_se=have_se,
        **mach,
    )
    labels = {
        "public": "public curvatures vs the kernel (piece 0 points)",
        "public_all": "public curvatures vs the kernel with piece_index ids (all three arcs)",
    }
    for m, d in worst.items():
        rep.check(
            f"curvature: {labels.get(m, f'{m} vs Numba kernel')} (max over outputs of max|a-b|/max|b|, all sizes)",
            d,
            AGREE_TOL,
        )
    rep.check("curvature: kernel threads=2 bit-identical to threads=1 (0 = identical)", 0.0 if identical else 1.0, 0.0)
    _write(cfg, rep, kc, ns)
    return kc


def _write(cfg: Config, rep: Report, kc: KernelCase, ns: dict[int, dict[str, float]]) -> None:
    v = rep.values
    limit_ns = v["limit_ns"]

    def cell(n: int, m: str) -> str:
        return f"{ns[n][m]:.1f}" if m in ns[n] else "n/a"

    rep.add(
        HEADING,
        "",
        f"`banana_surface{SURFACE_ARGS}`, piece {PIECE} (u in {kc.s.pieces[PIECE].u_range}), "
        f"v in {kc.s.v_range}, h = {H_VALUE}, eps = {EPS_VALUE:+g}, N seeded random points (seed {cfg.seed}); "
        f"the four outputs together. Best of {cfg.repeats} interleaved rounds after a warm-up call "
        "(every method once per round, so all see the same machine load); lambdify without CSE: best of "
        f"up to {cfg.repeats} calls within {cfg.nocse_budget:g} s.",
        "",
        f"* **public `curvatures`**: `s.curvatures(u, v, {H_VALUE})` as a user calls it (h a scalar): one "
        "compiled read-only pass checks the points (finite, in range, 0 <= h <= h_max), the driver finds "
        "each block's piece and panel sign itself, writes the four output rows and screens them; it returns "
        "a named tuple of four contiguous arrays. Same points as the peers.",
        "* **public, all three arcs**: the same call on N points with u uniform over the whole u range "
        f"{tuple(round(x, 4) for x in kc.s.u_range)} (random order: almost every block of 1024 points mixes "
        "pieces, so the driver gathers each piece's points). Ours only: a peer would need one lambdify per arc "
        "and the piece lookup; no ratio is formed with it.",
        "* **kernel**: `s.kernels('curvature', params, u, v, h, eps, pid=...)`, the driver alone with the "
        "piece ids and eps given as arrays (no checks); includes the output allocation, returns the (n, 4) "
        "transposed view of the rows. 2 threads: `threads=2` (contiguous ranges on a thread pool; below "
        "2 x 2^14 points one thread is used, so the 1e4 row is single-threaded).",
        "* lambdify returns a list of 4 arrays (no stacking timed); SymEngine gets a prebuilt (N, 4) input "
        "array (packing not timed).",
        "",
        "**ns per point**",
        "",
    )
    rows = [
        [
            f"{n:,}",
            cell(n, "public"),
            cell(n, "public_all"),
            cell(n, "numba1"),
            cell(n, "numba2"),
            cell(n, "lambdify_cse"),
            cell(n, "lambdify_nocse"),
            cell(n, "symengine"),
            f"{limit_ns:.1f}",
        ]
        for n in cfg.sizes
    ]
    rep.add(
        *table(
            (
                "N",
                "public curvatures",
                "public, all three arcs",
                "kernel 1 thread",
                "kernel 2 threads",
                "lambdify CSE",
                "lambdify no CSE",
                "SymEngine LLVM",
                "SIMD arithmetic limit",
            ),
            rows,
        )
    )

    def ratio(n: int, m: str, of: str) -> str:
        return fmt_ratio(ns[n][m] / ns[n][of]) if m in ns[n] else "n/a"

    rows = [
        [
            f"{n:,}",
            ratio(n, "lambdify_cse", "public"),
            ratio(n, "symengine", "public"),
            ratio(n, "lambdify_cse", "numba1"),
            ratio(n, "lambdify_nocse", "numba1"),
            ratio(n, "symengine", "numba1"),
            ratio(n, "public", "numba1"),
            ratio(n, "numba1", "numba2"),
            fmt_ratio(ns[n]["numba1"] / limit_ns),
        ]
        for n in cfg.sizes
    ]
    rep.add(
        "**Ratios** (time of the method / time of ours: how many times faster ours is; per core)",
        "",
        *table(
            (
                "N",
                "lambdify CSE / public",
                "SymEngine / public",
                "lambdify CSE / kernel",
                "lambdify no CSE / kernel",
                "SymEngine / kernel",
                "public / kernel (its overhead)",
                "kernel 1 / 2 threads",
                "kernel / SIMD limit",
            ),
            rows,
        ),
    )
    sc, ds, b, lp = v["sincos"], v["div_sqrt"], v["bound"], v["loop"]
    sl = v["simd_lanes"]
    rep.add(
        f"Op count: the generated vectorised loop of piece {PIECE} does {v['ops']} ops ({lp['sqrt']} of them "
        f"sqrt, {lp['div']} divisions) and {v['pairs']} sin/cos pairs per point, and {v['per_call_ops']} ops once "
        "before the loop (its `# ops` / `# piece` comment: SymPy `count_ops` of its CSE'd statements; "
        "parameter-only values hoisted out of the loop). lambdify with CSE executes "
        f"{v['ops_cse']} NumPy operations per point ({v['trig_cse']} of them sin/cos). Measured on this core in "
        f"this run (best of repeated runs): scalar {v['flop_rate'] / 1e9:.2f} "
        f"Gflop/s (`_flop_chains`: 12 independent mul+add chains), packed {v['simd_rate'] / 1e9:.2f} Gflop/s "
        "(`_simd_flops`: a loop LLVM vectorises, "
        + (f"{sl} lanes in its machine code" if sl else "lanes not inspected")
        + "; no FMA, as in the kernels); "
        f"per point in vectorised loops over one block (1024 points in L1): a (sin, cos) pair from "
        f"`runtime.vecmath.sincos` {sc['vecmath_l1']:.2f} ns, a division {ds['div']:.2f} ns, a square root "
        f"{ds['sqrt']:.2f} ns. SIMD arithmetic limit = the larger of the multiply/add ports' work "
        f"(({v['ops']} - {lp['sqrt']} - {lp['div']}) ops / packed rate + {v['pairs']} pairs = {b['fp']:.1f} ns) "
        f"and the divider's ({lp['sqrt']} sqrt + {lp['div']} divisions = {b['divider']:.1f} ns): "
        f"{b['limit']:.1f} ns/point.",
        "",
        "Set-up (s): " + ", ".join(f"{k} {t:.2f}" for k, t in kc.build_s.items()),
        "",
    )
