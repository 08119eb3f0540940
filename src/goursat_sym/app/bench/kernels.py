"""Section 1: the curvature kernels (K, H, k1, k2) against lambdify (with and without CSE) and SymEngine LLVM.

Also the profile of the generated kernel: libm sin/cos per call, and per piece
of the surface (different numbers of sin/cos calls).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np

from ...model.surface import GoursatSurface
from ...symbolic.symbols import eps, h, u, v
from .cases import AGREE_TOL, EPS_VALUE, H_VALUE, PIECE, SURFACE_ARGS, curvature_surface
from .common import Config, Report, best_of_interleaved, fmt_ratio, max_rel_diff, table, time_budget
from .expressions import cse_ops, family_exprs, symengine_lambdify
from .machine import flop_rate, per_call_ns, svml_on
from .source import kernel_ops, kernel_source, trig_counts, waste

__all__ = ["KernelCase", "build_kernel_case", "as_n4", "section_kernels", "kernel_profile"]


@dataclass
class KernelCase:
    """The banana curvature case with every method built on the same points."""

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


def build_kernel_case(n_max: int, seed: int) -> KernelCase:
    """Points, the generated kernel and the lambdify / SymEngine peers on the same expressions."""
    import sympy as sp

    s = curvature_surface()
    piece = s.pieces[PIECE]
    rng = np.random.default_rng(seed)
    uu, vv = rng.uniform(*piece.u_range, n_max), rng.uniform(*s.v_range, n_max)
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
    return KernelCase(s, kern.module, exprs, fns, build, uu, vv, hh, ee, pid, X)


def as_n4(method: str, r: Any, n: int) -> np.ndarray:
    """A method's result as an (n, 4) array (lambdify returns a list of 4 arrays or scalars)."""
    if method.startswith("lambdify"):
        return np.column_stack([np.broadcast_to(np.asarray(x, float), (n,)) for x in r])
    return np.asarray(r).reshape(n, 4)


def section_kernels(cfg: Config, rep: Report) -> KernelCase:
    kc = build_kernel_case(max(cfg.sizes), cfg.seed)
    rate = flop_rate(cfg.repeats)
    ops = kernel_ops(kc.mod, "curvature", PIECE)
    ops_cse, trig_cse = cse_ops(kc.exprs)
    have_se = "symengine" in kc.fns
    fast = [m for m in ("numba1", "numba2", "lambdify_cse", "symengine") if m in kc.fns]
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
        for m in ("lambdify_cse", "lambdify_nocse", "symengine"):
            if m in timed:
                worst[m] = max(worst.get(m, 0.0), max_rel_diff(as_n4(m, timed[m][1], n), ref))
        del timed
    limit_ns = ops / rate * 1e9
    rep.values.update(kernel_ns=ns, flop_rate=rate, ops=ops, ops_cse=ops_cse, trig_cse=trig_cse, limit_ns=limit_ns,
                      have_se=have_se)
    for m, d in worst.items():
        rep.check(f"curvature: {m} vs Numba (max over outputs of max|a-b|/max|b|, all sizes)", d, AGREE_TOL)
    rep.check("curvature: Numba threads=2 bit-identical to threads=1 (0 = identical)", 0.0 if identical else 1.0, 0.0)

    def cell(n: int, m: str) -> str:
        return f"{ns[n][m]:.1f}" if m in ns[n] else "n/a"

    rep.add("## 1. Curvature kernels (K, H, k1, k2)", "",
            f"`banana_surface{SURFACE_ARGS}`, piece {PIECE} (u in {kc.s.pieces[PIECE].u_range}), "
            f"v in {kc.s.v_range}, h = {H_VALUE}, eps = {EPS_VALUE:+g}, N seeded random points "
            f"(seed {cfg.seed}); "
            f"the four outputs together. Best of {cfg.repeats} interleaved rounds after a warm-up call "
            "(every method once per round, so all see the same machine load); lambdify without CSE: best of "
            f"up to {cfg.repeats} calls within {cfg.nocse_budget:g} s. "
            "Numba includes the output allocation and the (n, 4) layout; lambdify returns a list of 4 arrays "
            "(no stacking timed); SymEngine gets a prebuilt (N, 4) input array (packing not timed). "
            "Numba 2 threads: `threads=2` (contiguous chunks on a thread pool; below 2 x 2^14 points the "
            "driver uses one thread, so the 1e4 row is single-threaded).", "",
            "**ns per point**", "")
    rows = [[f"{n:,}", cell(n, "numba1"), cell(n, "numba2"), cell(n, "lambdify_cse"), cell(n, "lambdify_nocse"),
             cell(n, "symengine"), f"{limit_ns:.1f}"] for n in cfg.sizes]
    rep.add(*table(("N", "Numba 1 thread", "Numba 2 threads", "lambdify CSE", "lambdify no CSE",
                    "SymEngine LLVM", "arithmetic limit"), rows))

    def ratio(n: int, m: str) -> str:
        return fmt_ratio(ns[n][m] / ns[n]["numba1"]) if m in ns[n] else "n/a"

    rows = [[f"{n:,}", ratio(n, "lambdify_cse"), ratio(n, "lambdify_nocse"), ratio(n, "symengine"),
             fmt_ratio(ns[n]["numba1"] / ns[n]["numba2"]), fmt_ratio(ns[n]["numba1"] / limit_ns)] for n in cfg.sizes]
    rep.add("**Ratios** (time of the method / time of Numba 1 thread: how many times faster Numba is)", "",
            *table(("N", "lambdify CSE", "lambdify no CSE", "SymEngine LLVM", "Numba 1 / 2 threads",
                    "Numba 1 thread / arithmetic limit"), rows))
    rep.add(f"Op count: the generated `_curvature_{PIECE}` carries `# ops: {ops}` (SymPy `count_ops` of its CSE'd "
            f"statements; sin, cos, sqrt and division count 1 each). lambdify with CSE executes {ops_cse} NumPy "
            f"operations per point ({trig_cse} of them sin/cos). Measured scalar flop rate: {rate / 1e9:.2f} "
            f"Gflop/s (one core, best of {max(cfg.repeats, 5)} runs of `_flop_chains`: 12 independent mul+add "
            f"chains, no SIMD, no FMA). Arithmetic limit = ops x points / rate = {limit_ns:.1f} ns/point.", "",
            "Set-up (s): " + ", ".join(f"{k} {t:.2f}" for k, t in kc.build_s.items()), "")
    return kc


def kernel_profile(cfg: Config, kc: KernelCase, rep: Report) -> None:
    """Where the Numba kernel's time goes: libm sin/cos per call, and per piece (different trig counts)."""
    calls = per_call_ns(cfg.repeats)
    per_call = 0.5 * (calls["numba_sin"] + calls["numba_cos"])
    rng = np.random.default_rng(cfg.seed + 1)
    n = cfg.profile_n
    kern, s = kc.s.kernels, kc.s
    fns = {}
    for k, piece in enumerate(s.pieces):
        a = (rng.uniform(*piece.u_range, n), rng.uniform(*s.v_range, n), np.full(n, H_VALUE), np.ones(n),
             np.full(n, k, dtype=np.int64))
        fns[k] = lambda a=a: kern("curvature", s.param_values, *a[:4], pid=a[4])
    timed = best_of_interleaved(fns, max(cfg.repeats, 3))
    rows, per_piece = [], {}
    for k in fns:
        t = timed[k][0] * 1e9 / n
        src = kernel_source(kc.mod, f"_curvature_{k}")
        c = trig_counts(src)
        param_trig, dups, distinct = waste(src)
        floor = distinct * per_call
        per_piece[k] = {"ns": t, "counts": c, "trig_ns": floor, "ops": kernel_ops(kc.mod, "curvature", k),
                        "param_trig": param_trig, "dups": dups, "distinct": distinct}
        rows.append([k, per_piece[k]["ops"], f"{c['sin']} / {c['cos']}", distinct, param_trig,
                     ", ".join(f"`{x}` = `{y}`" for x, y in dups) or "-", c["sqrt"], c["div"], f"{floor:.1f}",
                     f"{t:.1f}", f"{floor / t:.0%}"])
    rep.values.update(trig_calls=calls, per_piece=per_piece)
    np_vec = calls["numpy_sin"] < 0.5 * calls["numba_sin"]
    rep.add("**Profile of the kernel.** Per call, on 1e6 arguments in [-3, 3]: Numba (libm) sin "
            f"{calls['numba_sin']:.1f} ns, cos {calls['numba_cos']:.1f} ns; NumPy ufuncs np.sin "
            f"{calls['numpy_sin']:.1f} ns, np.cos {calls['numpy_cos']:.1f} ns per element ("
            + ("NumPy's are SIMD" if np_vec else "NumPy has no SIMD float64 sin/cos here either") + "; "
            f"Numba's SVML support is {'on' if svml_on() else 'off (llvmlite built without it)'}). "
            f"Per piece of the same surface ({n:,} random points of that piece, the three interleaved, best of "
            f"{max(cfg.repeats, 3)}; call counts from the generated source):", "",
            *table(("piece", "# ops", "sin / cos in source", "distinct sin/cos", "of parameters only",
                    "duplicated jet statements", "sqrt", "/", "trig floor [ns/pt]", "kernel [ns/pt]", "trig share"),
                   rows),
            "Distinct sin/cos: after identifying duplicated jet statements (identical right-hand sides, which "
            "LLVM's CSE merges); trig floor = distinct calls x the mean libm cost per call. Parameter-only calls "
            "are made for every point (the per-piece times follow the distinct count including them): LLVM does "
            "not hoist them out of the driver loop. Giving the per-piece functions the parameters as a tuple of "
            "scalars loaded before the loop (no loads that could alias the `out` stores) was tried on 2026-12-16 "
            "and changed nothing (bit-identical results, times within 3%), so the libm calls themselves are not "
            "treated as loop-invariant: the generator would have to hoist them.", "")
