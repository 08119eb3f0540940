#!/usr/bin/env python
"""Benchmark the generated Numba curvature kernel of the banana surface.

On piece 0 of ``banana_surface(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94)``
(u in its u_range, v in v_range, h = 0.3, eps = +1, N seeded random points)
K, H, k1, k2 are evaluated together by

* the generated Numba kernel (``s.kernels("curvature", ...)``),
* ``sympy.lambdify(..., "numpy", cse=True)`` of the same expressions written
  explicitly in u, v, h, eps with the parameter values substituted,
* SymEngine's ``Lambdify(..., backend="llvm", cse=True)`` (vectorised call on
  an (N, 4) array), if its LLVM backend is available;

all single-threaded, best of ``--repeats`` runs after a warm-up call.  The
three must agree (and agree with an independent derivation through
``derive.derive_geometry``), else the script exits with status 1.

It also times code generation (derive + CSE + print, and write), the cold
compile of the curvature family in a fresh process with an empty cache, and
a second process' warm-cache import + load.  Nothing outside a temporary
directory is written.

Usage::

    python scripts/bench_kernels.py            # N = 1_000_000
    python scripts/bench_kernels.py --quick    # N = 10_000
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from typing import Any

import numpy as np

SURFACE_ARGS = (1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94)
PIECE = 0
H_VALUE = 0.3
EPS_VALUE = 1.0
#: max |a - b| / max |b| per output (K changes sign, so pointwise relative errors are meaningless near K = 0).
AGREE_TOL = 1e-11
TARGET_LAMBDIFY = 25.0
TARGET_SYMENGINE = 2.0

# Runs in a fresh interpreter: import, load the module from GOURSAT_SYM_CACHE, first and second call.
_CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
import numpy as np
from goursat_sym.model.loading import load_module
from goursat_sym.model.families import banana_surface
t1 = time.perf_counter()
s = banana_surface(*json.loads(sys.argv[1]))
mod = load_module(s.expression_set, builtin=False)
assert s.kernels.module is mod
t2 = time.perf_counter()
n = 1000
lo, hi = s.pieces[0].u_range
a = [np.linspace(lo, hi, n), np.linspace(*s.v_range, n), np.full(n, 0.3), np.ones(n)]
pid = np.zeros(n, dtype=np.int64)
s.kernels("curvature", s.param_values, *a, pid=pid)
t3 = time.perf_counter()
s.kernels("curvature", s.param_values, *a, pid=pid)
t4 = time.perf_counter()
st = mod.curvature.stats
print(json.dumps({"file": mod.__file__, "import": t1 - t0, "load": t2 - t1, "first_call": t3 - t2,
                  "second_call": t4 - t3, "cache_hits": sum(st.cache_hits.values()),
                  "cache_misses": sum(st.cache_misses.values())}))
"""


def best_of_interleaved(fns: dict[str, Callable[[], Any]], repeats: int) -> dict[str, tuple[float, Any]]:
    """Best wall time of each callable and its last result.

    One warm-up call each, then ``repeats`` rounds calling every callable once
    per round, so that all methods see the same machine load (the ratios are
    what matters).
    """
    results = {k: fn() for k, fn in fns.items()}
    best = dict.fromkeys(fns, float("inf"))
    for _ in range(repeats):
        for k, fn in fns.items():
            t0 = time.perf_counter()
            results[k] = fn()
            best[k] = min(best[k], time.perf_counter() - t0)
    return {k: (best[k], results[k]) for k in fns}


def max_rel_diff(a: np.ndarray, ref: np.ndarray) -> float:
    """max over outputs of max|a - ref| / max|ref| (NaN anywhere counts as a failure)."""
    a, ref = np.asarray(a, dtype=np.float64), np.asarray(ref, dtype=np.float64)
    if a.shape != ref.shape or not (np.all(np.isfinite(a)) and np.all(np.isfinite(ref))):
        return float("inf")
    scale = np.abs(ref).max(axis=0)
    scale[scale == 0] = 1.0
    return float((np.abs(a - ref).max(axis=0) / scale).max())


def run_child(cache: str) -> dict[str, Any]:
    env = dict(os.environ, GOURSAT_SYM_CACHE=cache)
    env.pop("NUMBA_CACHE_DIR", None)  # keep Numba's cache next to the module in the fresh directory
    env.pop("NUMBA_DISABLE_JIT", None)
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-c", _CHILD, json.dumps(SURFACE_ARGS)], env=env, capture_output=True, text=True, check=False
    )
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"benchmark subprocess failed:\n{proc.stderr}")
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    out["wall"] = wall
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--n", type=int, default=1_000_000, help="number of points (default 1_000_000)")
    ap.add_argument("--quick", action="store_true", help="N = 10_000")
    ap.add_argument(
        "--repeats", type=int, default=7, help="timed rounds (each method once per round), best is reported (default 7)"
    )
    ap.add_argument("--seed", type=int, default=12345)
    args = ap.parse_args(argv)
    n = 10_000 if args.quick else args.n
    if n < 1 or args.repeats < 1:
        ap.error("--n and --repeats must be >= 1")

    t_script = time.perf_counter()
    tmp = tempfile.mkdtemp(prefix="goursat_bench_")
    os.environ["GOURSAT_SYM_CACHE"] = tmp  # this process never touches the user's cache
    try:
        return _run(n, args.repeats, args.seed, tmp, t_script)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _run(n: int, repeats: int, seed: int, tmp: str, t_script: float) -> int:
    t0 = time.perf_counter()
    import numba
    import sympy as sp

    from goursat_sym import codegen
    from goursat_sym.model.loading import load_module
    from goursat_sym.symbolic import derive
    from goursat_sym.model.families import banana_surface
    from goursat_sym.symbolic.symbols import eps, h, u, v

    t_import = time.perf_counter() - t0
    try:
        import symengine as se

        have_llvm = bool(getattr(se, "have_llvm", False))
        se_version = se.__version__
    except ImportError:
        se, have_llvm, se_version = None, False, "not installed"

    s = banana_surface(*SURFACE_ARGS)
    es = s.expression_set
    piece = s.pieces[PIECE]
    print("# goursat_sym kernel benchmark: banana curvature (K, H, k1, k2)")
    print(
        f"python {platform.python_version()}, numpy {np.__version__}, sympy {sp.__version__}, "
        f"numba {numba.__version__}, symengine {se_version}; {os.cpu_count()} CPUs ({platform.machine()}); "
        f"load average {os.getloadavg()[0]:.2f}; every method single-threaded"
    )
    print(
        f"surface banana_surface{SURFACE_ARGS}, piece {PIECE}, u in {piece.u_range}, v in {s.v_range}, "
        f"h = {H_VALUE}, eps = {EPS_VALUE:+g}; N = {n:,} points (seed {seed}), best of {repeats} interleaved rounds"
    )
    print(f"import goursat_sym + sympy + numba: {t_import:.2f} s")

    # ---------------------------------------------------------- code generation
    print("\n## Code generation (whole banana module, all families)")
    t0 = time.perf_counter()
    src = codegen.module_source(es)
    t_src = time.perf_counter() - t0
    t0 = time.perf_counter()
    codegen.generate(es, tmp)  # tmp/banana.py: the cache name for builtin=False
    t_gen = time.perf_counter() - t0
    print(f"module_source(es), first call (jet derivation + CSE + print): {t_src:.2f} s  ({len(src):,} chars)")
    print(f"generate(es, tmpdir) (derivation cached; CSE + print + atomic write): {t_gen:.2f} s")

    # ------------------------------------------------------ compile and load
    print("\n## Compile and load (curvature family, fresh processes, GOURSAT_SYM_CACHE = temp dir)")
    cold = run_child(tmp)
    warm = run_child(tmp)
    for label, r in (("cold (empty Numba cache)", cold), ("warm (second process)", warm)):
        print(
            f"{label}: import {r['import']:.2f} s, load module {r['load']:.2f} s, first call {r['first_call']:.2f} s, "
            f"second call {r['second_call'] * 1e3:.2f} ms; cache hits/misses {r['cache_hits']}/{r['cache_misses']}; "
            f"process wall {r['wall']:.2f} s"
        )
    t_cold = cold["first_call"]
    t_warm_load = warm["first_call"]
    t_warm_import = warm["import"] + warm["load"] + warm["first_call"]
    if cold["cache_misses"] == 0 or warm["cache_hits"] == 0:
        print("WARNING: expected a cache miss in the cold process and a hit in the warm one")

    # ------------------------------------------------------------ the points
    rng = np.random.default_rng(seed)
    uu = rng.uniform(*piece.u_range, n)
    vv = rng.uniform(*s.v_range, n)
    hh = np.full(n, H_VALUE)
    ee = np.full(n, EPS_VALUE)
    pid = np.full(n, PIECE, dtype=np.int64)
    params = s.param_values

    # --------------------------------------------------------------- Numba
    mod = load_module(es, builtin=False)  # warm, from tmp; s.kernels then finds it loaded
    kern = s.kernels
    assert kern.module is mod, "expected s.kernels to use the benchmarked module"
    methods: dict[str, Callable[[], Any]] = {"numba": lambda: kern("curvature", params, uu, vv, hh, ee, pid=pid)}

    # ------------------------------------- the same expressions in u, v, h, eps
    t0 = time.perf_counter()
    pvals = {sp.Symbol(k, real=True): sp.Float(x) for k, x in zip(s.param_names, params)}
    jets = codegen._jet_definitions((piece.U1, piece.U2, piece.U3), s.V1, s.V2)
    jets = {k: e.xreplace(pvals) for k, e in jets.items()}
    exprs = [e.xreplace(jets) for e in codegen.family_expressions("curvature", u3_zero=True)]
    extra = set().union(*(e.free_symbols for e in exprs)) - {u, v, h, eps}
    if extra:
        raise RuntimeError(f"expected expressions in u, v, h, eps only, got also {sorted(map(str, extra))}")
    t_subs = time.perf_counter() - t0

    t0 = time.perf_counter()
    f_np = sp.lambdify((u, v, h, eps), exprs, "numpy", cse=True)
    t_lam_build = time.perf_counter() - t0
    methods["lambdify"] = lambda: f_np(uu, vv, hh, ee)

    t_se_build = None
    if se is None:
        print("\nSymEngine is not installed: skipping the SymEngine LLVM comparison")
    elif not have_llvm:
        print("\nSymEngine was built without LLVM (symengine.have_llvm is False): skipping it")
    else:
        try:
            t0 = time.perf_counter()
            f_se = se.Lambdify([u, v, h, eps], exprs, backend="llvm", cse=True)
            t_se_build = time.perf_counter() - t0
            X = np.ascontiguousarray(np.column_stack([uu, vv, hh, ee]))
            f_se(X[:2])  # fail here, not in the timing loop, if the backend cannot run
            methods["symengine"] = lambda: f_se(X)
        except Exception as exc:  # any backend failure means "not available"
            print(f"\nSymEngine LLVM backend not usable ({exc!r}): skipping it")

    timed = best_of_interleaved(methods, repeats)
    t_nb, r_nb = timed["numba"]
    t_np, r_np = timed["lambdify"][0], np.column_stack(timed["lambdify"][1])
    t_se = r_se = None
    if "symengine" in timed:
        t_se, r_se = timed["symengine"][0], np.asarray(timed["symengine"][1]).reshape(n, 4)

    # ------------------------- an independent derivation (not via the jets)
    m = min(n, 20_000)
    t0 = time.perf_counter()
    prof = derive.Profile(piece.U1, piece.U2, sp.Integer(0), s.V1, s.V2)
    g = derive.derive_geometry(prof, derive.deformed_inputs(prof))
    K = (g.det_uu * g.det_vv - g.det_uv**2) / g.W2**2
    H = (g.det_uu * g.G - 2 * g.det_uv * g.F + g.det_vv * g.E) / (2 * g.W2 ** sp.Rational(3, 2))
    root = sp.sqrt(sp.Max(H**2 - K, 0))
    f_ind = sp.lambdify((u, v, h, eps), [e.xreplace(pvals) for e in (K, H, H + root, H - root)], "numpy", cse=True)
    r_ind = np.column_stack(f_ind(uu[:m], vv[:m], hh[:m], ee[:m]))
    t_ind = time.perf_counter() - t0

    # ---------------------------------------------------------------- report
    ns = 1e9 / n
    print("\n## Evaluation of K, H, k1, k2 (ns per point, best of runs)")
    print(f"Numba generated kernel (s.kernels, incl. output allocation): {t_nb * ns:8.1f} ns/point")
    print(
        f"sympy.lambdify numpy, cse=True:                            {t_np * ns:8.1f} ns/point  "
        f"-> Numba is {t_np / t_nb:.2f}x faster  (substitution {t_subs:.2f} s, lambdify {t_lam_build:.2f} s)"
    )
    if t_se is not None:
        print(
            f"SymEngine Lambdify llvm, cse=True ((N,4) input):           {t_se * ns:8.1f} ns/point  "
            f"-> Numba is {t_se / t_nb:.2f}x faster  (LLVM build {t_se_build:.2f} s)"
        )

    print("\n## Agreement (max over outputs of max|a - b| / max|b|; K changes sign on the arc)")
    checks = [("lambdify vs Numba", max_rel_diff(r_np, r_nb))]
    if r_se is not None:
        checks += [
            ("SymEngine vs Numba", max_rel_diff(r_se, r_nb)),
            ("SymEngine vs lambdify", max_rel_diff(r_se, r_np)),
        ]
    checks.append(
        (f"independent derive_geometry (first {m:,} points, {t_ind:.1f} s) vs Numba", max_rel_diff(r_ind, r_nb[:m]))
    )
    for label, d in checks:
        print(f"{label}: {d:.2e}")
    worst = max(d for _, d in checks)
    agree = worst <= AGREE_TOL
    print(f"max relative difference {worst:.2e} (tolerance {AGREE_TOL:.0e}): {'OK' if agree else 'FAILED'}")

    rl = t_np / t_nb
    rs = None if t_se is None else t_se / t_nb
    print("\n## Summary\n")
    print("| quantity | value | Numba speed-up |")
    print("|---|---:|---:|")
    print(f"| Numba generated kernel | {t_nb * ns:.1f} ns/pt | 1.00x |")
    print(f"| sympy.lambdify numpy cse=True | {t_np * ns:.1f} ns/pt | {rl:.2f}x |")
    if t_se is not None:
        print(f"| SymEngine Lambdify llvm cse=True | {t_se * ns:.1f} ns/pt | {rs:.2f}x |")
    else:
        print("| SymEngine Lambdify llvm cse=True | not available | - |")
    print(f"| codegen: module_source (derive + CSE + print) | {t_src:.2f} s | |")
    print(f"| codegen: generate (CSE + print + write) | {t_gen:.2f} s | |")
    print(f"| cold compile, curvature family (first call) | {t_cold:.2f} s | |")
    print(f"| warm first call (load from Numba cache) | {t_warm_load:.2f} s | |")
    print(f"| warm import + load + first call | {t_warm_import:.2f} s | |")
    print(f"| max relative difference | {worst:.1e} | |")
    print("\nTargets (per core):")
    print(
        f"- >= {TARGET_LAMBDIFY:g}x sympy.lambdify with CSE: {rl:.2f}x -> {'reached' if rl >= TARGET_LAMBDIFY else 'not reached'}"
    )
    if rs is None:
        print(f"- >= {TARGET_SYMENGINE:g}x SymEngine LLVM: not measured (backend unavailable)")
    else:
        print(
            f"- >= {TARGET_SYMENGINE:g}x SymEngine LLVM: {rs:.2f}x -> {'reached' if rs >= TARGET_SYMENGINE else 'not reached'}"
        )
    print(f"\ntotal script time {time.perf_counter() - t_script:.1f} s")
    if not agree:
        print("ERROR: the three evaluations disagree", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
