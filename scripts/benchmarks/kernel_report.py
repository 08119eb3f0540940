"""A stand-alone report on the banana curvature kernel: code generation, compile, load and evaluation.

On piece 0 of the benchmarked banana (:mod:`.cases`; u in its u_range, v in v_range,
h = 0.3, eps = +1, N seeded random points) K, H, k1, k2 are evaluated together by
the public ``s.curvatures(u, v, h)``, the generated Numba kernel alone,
``sympy.lambdify(..., "numpy", cse=True)`` of the same expressions and SymEngine's
``Lambdify(..., backend="llvm", cse=True)`` if available; all single-threaded,
best of ``repeats`` interleaved rounds after a warm-up call.  They must agree,
and agree with an independent derivation through ``derive.derive_geometry``.
Also timed: code generation (derive + CSE + print, and write), the cold compile
of the curvature family in a fresh process with an empty cache, and a second
process's warm-cache import + load.  Everything is
printed; nothing outside a temporary directory is written.
"""

from __future__ import annotations

import json
import os
import platform
import shutil
import sys
import tempfile
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from .cases import AGREE_TOL, EPS_VALUE, H_VALUE, PIECE, SURFACE_ARGS, curvature_surface, param_symbols
from .common import best_of_interleaved, fresh_cache_env, max_rel_diff, run_python
from .expressions import family_exprs, symengine_lambdify

__all__ = ["TARGET_LAMBDIFY", "TARGET_SYMENGINE", "run_kernel_report"]

#: Targets for the public ``s.curvatures`` call (per core, N = 10^6).
TARGET_LAMBDIFY = 10.0
TARGET_SYMENGINE = 4.0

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


def run_kernel_report(n: int = 1_000_000, repeats: int = 7, seed: int = 12345) -> int:
    """Print the report; 1 if the evaluations disagree beyond ``AGREE_TOL``, else 0.

    The kernels are generated into a new temporary ``GOURSAT_SYM_CACHE`` (restored and removed at the end).
    """
    if n < 1 or repeats < 1:
        raise ValueError(f"n and repeats: expected integers >= 1, got n={n!r}, repeats={repeats!r}.")
    t_script = time.perf_counter()
    tmp = tempfile.mkdtemp(prefix="goursat_bench_")
    old = os.environ.get("GOURSAT_SYM_CACHE")
    os.environ["GOURSAT_SYM_CACHE"] = tmp  # this process never touches the user's cache
    try:
        return _report(n, repeats, seed, tmp, t_script)
    finally:
        if old is None:
            os.environ.pop("GOURSAT_SYM_CACHE", None)
        else:
            os.environ["GOURSAT_SYM_CACHE"] = old
        shutil.rmtree(tmp, ignore_errors=True)


def _independent(piece: Any, s: Any, pvals: dict[Any, Any], args: tuple[np.ndarray, ...]) -> np.ndarray:
    """K, H, k1, k2 from ``derive.derive_geometry`` (not via the jets), lambdified, on the points ``args``."""
    import sympy as sp

    from goursat_sym.symbolic import derive
    from goursat_sym.symbolic.symbols import eps, h, u, v

    prof = derive.Profile(piece.U1, piece.U2, sp.Integer(0), s.V1, s.V2)
    g = derive.derive_geometry(prof, derive.deformed_inputs(prof))
    K = (g.det_uu * g.det_vv - g.det_uv**2) / g.W2**2
    H = (g.det_uu * g.G - 2 * g.det_uv * g.F + g.det_vv * g.E) / (2 * g.W2 ** sp.Rational(3, 2))
    root = sp.sqrt(sp.Max(H**2 - K, 0))
    f_ind = sp.lambdify((u, v, h, eps), [e.xreplace(pvals) for e in (K, H, H + root, H - root)], "numpy", cse=True)
    return np.column_stack(f_ind(*args))


def _report(n: int, repeats: int, seed: int, tmp: str, t_script: float) -> int:
    t0 = time.perf_counter()
    import numba
    import sympy as sp

    from goursat_sym.codegen.emit import generate, module_source
    from goursat_sym.model.loading import load_module
    from goursat_sym.symbolic.symbols import eps, h, u, v

    t_import = time.perf_counter() - t0
    try:
        import symengine as se

        se_version = se.__version__
    except ImportError:
        se_version = "not installed"

    s = curvature_surface()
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

    print("\n## Code generation (whole banana module, all families)")
    t0 = time.perf_counter()
    src = module_source(es)
    t_src = time.perf_counter() - t0
    t0 = time.perf_counter()
    generate(es, tmp)  # tmp/banana.py: the cache name for builtin=False
    t_gen = time.perf_counter() - t0
    print(f"module_source(es), first call (jet derivation + CSE + print): {t_src:.2f} s  ({len(src):,} chars)")
    print(f"generate(es, tmpdir) (derivation cached; CSE + print + atomic write): {t_gen:.2f} s")

    print("\n## Compile and load (curvature family, fresh processes, GOURSAT_SYM_CACHE = temp dir)")
    cold, warm = (
        run_python(_CHILD, json.dumps(SURFACE_ARGS), env=fresh_cache_env(tmp), what="kernel load") for _ in range(2)
    )
    for label, r in (("cold (empty Numba cache)", cold), ("warm (second process)", warm)):
        print(
            f"{label}: import {r['import']:.2f} s, load module {r['load']:.2f} s, first call {r['first_call']:.2f} s, "
            f"second call {r['second_call'] * 1e3:.2f} ms; cache hits/misses {r['cache_hits']}/{r['cache_misses']}; "
            f"process wall {r['wall']:.2f} s"
        )
    if cold["cache_misses"] == 0 or warm["cache_hits"] == 0:
        print("WARNING: expected a cache miss in the cold process and a hit in the warm one")

    rng = np.random.default_rng(seed)
    pts = (rng.uniform(*piece.u_range, n), rng.uniform(*s.v_range, n), np.full(n, H_VALUE), np.full(n, EPS_VALUE))
    pid = np.full(n, PIECE, dtype=np.int64)
    params = s.param_values
    mod = load_module(es, builtin=False)  # warm, from tmp; s.kernels then finds it loaded
    kern = s.kernels
    if kern.module is not mod:
        raise RuntimeError("expected s.kernels to use the benchmarked module, got another one")
    methods: dict[str, Callable[[], Any]] = {
        "numba": lambda: kern("curvature", params, *pts, pid=pid),
        "public": lambda: s.curvatures(pts[0], pts[1], H_VALUE),
    }
    t0 = time.perf_counter()
    exprs = family_exprs(s, PIECE, "curvature")
    t_subs = time.perf_counter() - t0
    t0 = time.perf_counter()
    f_np = sp.lambdify((u, v, h, eps), exprs, "numpy", cse=True)
    t_lam_build = time.perf_counter() - t0
    methods["lambdify"] = lambda: f_np(*pts)
    build: dict[str, float] = {}
    f_se = symengine_lambdify([u, v, h, eps], exprs, build)
    if f_se is None:
        print("\nSymEngine (with its LLVM backend) is not available: skipping the SymEngine LLVM comparison")
    else:
        X = np.ascontiguousarray(np.column_stack(pts))
        methods["symengine"] = lambda: f_se(X)

    timed = best_of_interleaved(methods, repeats)
    t_nb, r_nb = timed["numba"]
    t_pub, r_pub = timed["public"][0], np.column_stack(timed["public"][1])
    t_np, r_np = timed["lambdify"][0], np.column_stack(timed["lambdify"][1])
    t_se = r_se = None
    if "symengine" in timed:
        t_se, r_se = timed["symengine"][0], np.asarray(timed["symengine"][1]).reshape(n, 4)
    m = min(n, 20_000)
    t0 = time.perf_counter()
    r_ind = _independent(piece, s, param_symbols(s), tuple(a[:m] for a in pts))
    t_ind = time.perf_counter() - t0

    ns = 1e9 / n
    print("\n## Evaluation of K, H, k1, k2 (ns per point, best of runs)")
    print(f"public s.curvatures(u, v, {H_VALUE}) (checks, locates, allocates): {t_pub * ns:8.1f} ns/point")
    print(f"Numba generated kernel (s.kernels, incl. output allocation): {t_nb * ns:8.1f} ns/point")
    print(
        f"sympy.lambdify numpy, cse=True:                            {t_np * ns:8.1f} ns/point  "
        f"-> public {t_np / t_pub:.2f}x, kernel {t_np / t_nb:.2f}x faster  (substitution {t_subs:.2f} s, "
        f"lambdify {t_lam_build:.2f} s)"
    )
    if t_se is not None:
        print(
            f"SymEngine Lambdify llvm, cse=True ((N,4) input):           {t_se * ns:8.1f} ns/point  "
            f"-> public {t_se / t_pub:.2f}x, kernel {t_se / t_nb:.2f}x faster  "
            f"(LLVM build {build['SymEngine Lambdify llvm']:.2f} s)"
        )

    print("\n## Agreement (max over outputs of max|a - b| / max|b|; K changes sign on the arc)")
    checks = [
        ("public curvatures vs Numba kernel", max_rel_diff(r_pub, r_nb)),
        ("lambdify vs Numba", max_rel_diff(r_np, r_nb)),
    ]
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
    _summary(t_pub * ns, t_nb * ns, t_np * ns, None if t_se is None else t_se * ns, t_src, t_gen, cold, warm, worst)
    print(f"\ntotal script time {time.perf_counter() - t_script:.1f} s")
    if not agree:
        print("ERROR: the three evaluations disagree", file=sys.stderr)
        return 1
    return 0


def _summary(
    pub: float,
    nb: float,
    lam: float,
    se: float | None,
    t_src: float,
    t_gen: float,
    cold: dict[str, Any],
    warm: dict[str, Any],
    worst: float,
) -> None:
    """The summary table (ns per point) and the targets of the public call."""
    print("\n## Summary\n")
    print("| quantity | value | public call's speed-up | kernel's speed-up |")
    print("|---|---:|---:|---:|")
    print(f"| public s.curvatures | {pub:.1f} ns/pt | 1.00x | |")
    print(f"| Numba generated kernel | {nb:.1f} ns/pt | | 1.00x |")
    print(f"| sympy.lambdify numpy cse=True | {lam:.1f} ns/pt | {lam / pub:.2f}x | {lam / nb:.2f}x |")
    if se is not None:
        print(f"| SymEngine Lambdify llvm cse=True | {se:.1f} ns/pt | {se / pub:.2f}x | {se / nb:.2f}x |")
    else:
        print("| SymEngine Lambdify llvm cse=True | not available | - | - |")
    print(f"| codegen: module_source (derive + CSE + print) | {t_src:.2f} s | | |")
    print(f"| codegen: generate (CSE + print + write) | {t_gen:.2f} s | | |")
    print(f"| cold compile, curvature family (first call) | {cold['first_call']:.2f} s | | |")
    print(f"| warm first call (load from Numba cache) | {warm['first_call']:.2f} s | | |")
    print(f"| warm import + load + first call | {warm['import'] + warm['load'] + warm['first_call']:.2f} s | | |")
    print(f"| max relative difference | {worst:.1e} | | |")
    print("\nTargets (public s.curvatures, per core, at N = 10^6):")
    rl = lam / pub
    print(
        f"- >= {TARGET_LAMBDIFY:g}x sympy.lambdify with CSE: {rl:.2f}x -> "
        f"{'reached' if rl >= TARGET_LAMBDIFY else 'not reached'}"
    )
    if se is None:
        print(f"- >= {TARGET_SYMENGINE:g}x SymEngine LLVM: not measured (backend unavailable)")
    else:
        print(
            f"- >= {TARGET_SYMENGINE:g}x SymEngine LLVM: {se / pub:.2f}x -> "
            f"{'reached' if se / pub >= TARGET_SYMENGINE else 'not reached'}"
        )
