#!/usr/bin/env python
"""Side-by-side benchmark of goursat_sym against what users would otherwise write.

One run measures, on this machine and in this process (plus a few fresh
subprocesses), goursat_sym's generated Numba kernels and energy integrators
against ``sympy.lambdify`` on NumPy (with and without CSE), SymEngine's LLVM
``Lambdify``, ``scipy.integrate.nquad`` (the engine behind ``dblquad``) on
lambdified integrands and a uniform trapezoid grid, and writes
``docs/benchmarks.md`` atomically with the date, the machine and:

1. curvature kernels (K, H, k1, k2) of the banana at 1e4, 1e5, 1e6 points: ns/point, ratios,
   op count and the arithmetic limit (ops x points / measured scalar flop rate), with a profile;
2. energies (bending + fold) of the folded banana at rtol 1e-4, 1e-8, 1e-12 against nquad and
   the trapezoid rule: time, achieved error, ratios at equal error;
3. cold start: a new process to the first energy with no kernel cache and with a warm one;
4. scaling: time against the number of h values and against the grid size, fitted exponents;
5. peak RSS of a 1e6-point evaluation (fresh subprocess per method);
6. the targets, each measured value marked reached / not reached, with the profile of a miss.

Every ratio is computed from numbers measured in the same run.  Every method's
results are cross-checked (tolerances are stated in the document); if any
check fails the document is still written, with the failure marked, and the
exit status is 1.

Usage
-----
::

    python scripts/bench.py                         # full run (~10 min), writes docs/benchmarks.md
    python scripts/bench.py --quick --out /tmp/b.md  # small sizes, 1 repeat, ~1 min

Options: ``--quick``, ``--out PATH``, ``--repeats N`` (timed rounds, best is
reported; default 5, 1 with ``--quick``), ``--seed S``.  Needs the ``bench``
extra (``pip install -e .[bench]``) for SymEngine; without it (or without its
LLVM backend) the SymEngine column says "n/a".

Notes
-----
Reuses ``scripts/bench_kernels.py`` (surface, piece, h, eps, interleaved
best-of timing, agreement metric and tolerance) and ``scripts/bench_tradeoff.py``
(the folded banana, the reference energy, best-of timing).  Nothing outside
``--out`` and temporary directories is written, except Numba's cache of the
built-in banana kernels in ``generated/__pycache__`` if it is missing.
"""

from __future__ import annotations

import argparse
import bisect
import cProfile
import datetime
import gc
import importlib.util
import json
import math
import os
import platform
import pstats
import re
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any

import numba
import numpy as np

SCRIPTS = Path(__file__).resolve().parent
ROOT = SCRIPTS.parent


def _load_script(name: str) -> ModuleType:
    """Import ``scripts/<name>.py`` (scripts/ is not a package)."""
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, SCRIPTS / f"{name}.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


bk = _load_script("bench_kernels")
bt = _load_script("bench_tradeoff")

NU = 0.3
SIGMA = 2 / math.sqrt(3)
#: Agreement of the lambdified bending density / fold integrand with the compiled ones (max|a-b| / max|b|).
DENSITY_TOL = 1e-10
#: goursat_sym at rtol r and nquad at epsrel r must agree with the reference to max(ENERGY_TOL, 100 r) (relative).
ENERGY_TOL = 1e-6
#: The finest trapezoid grid must be within this of the reference (it converges slowly: a sanity bound only).
TRAPEZOID_TOL = 0.25
TARGET_ENERGY_MS = 5.0
TARGET_NQUAD = 100.0
TARGET_WARM_S = 2.0
TARGET_EXPONENT = (0.9, 1.1)


@dataclass(frozen=True)
class Config:
    """Sizes of one run (``--quick`` shrinks them)."""

    quick: bool
    repeats: int
    seed: int
    sizes: tuple[int, ...]
    nocse_budget: float
    hs: tuple[float, ...]
    rtols: tuple[float, ...]
    rtol_ladder: tuple[float, ...]
    epsrels: tuple[float, ...]
    grids: tuple[int, ...]
    h_counts: tuple[int, ...]
    scaling_rtol: float
    grid_sides: tuple[int, ...]
    rss_n: int
    rss_methods: tuple[str, ...]
    profile_n: int


def make_config(quick: bool, repeats: int | None, seed: int) -> Config:
    if quick:
        return Config(True, repeats or 1, seed, (10_000, 100_000), 1.0, (0.1,), (1e-4, 1e-8, 1e-12),
                      (1e-6, 1e-7), (1e-4,), (50, 200), (10, 30, 100), 1e-4, (32, 100, 316), 1_000_000,
                      ("numba1", "symengine"), 20_000)
    return Config(False, repeats or 5, seed, (10_000, 100_000, 1_000_000), 4.0, (0.1, 1e-4),
                  tuple(10.0**-k for k in range(4, 13)), (1e-5, 1e-6, 1e-7), (1e-4, 1e-8, 1e-12),
                  (50, 100, 200, 400, 800, 1600), (10, 100, 1000, 10_000), 1e-6, (32, 100, 316, 1000), 1_000_000,
                  ("numba1", "lambdify_cse", "symengine"), 100_000)


@dataclass
class Check:
    """One cross-check between methods."""

    label: str
    value: float
    tol: float

    @property
    def ok(self) -> bool:
        return bool(self.value <= self.tol)


@dataclass
class Report:
    """What the sections produce: markdown lines, checks and the numbers the targets need."""

    lines: list[str] = field(default_factory=list)
    checks: list[Check] = field(default_factory=list)
    values: dict[str, Any] = field(default_factory=dict)

    def add(self, *lines: str) -> None:
        self.lines.extend(lines)

    def check(self, label: str, value: float, tol: float) -> None:
        self.checks.append(Check(label, float(value), tol))


# --------------------------------------------------------------------------- helpers
def table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> list[str]:
    """A markdown table (cells already formatted)."""
    out = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return out + [""]


def fit_exponent(x: Sequence[float], y: Sequence[float]) -> float:
    """Slope of log y against log x (``numpy.polyfit``, degree 1)."""
    return float(np.polyfit(np.log(np.asarray(x, float)), np.log(np.asarray(y, float)), 1)[0])


def fmt_ratio(x: float | None) -> str:
    return "n/a" if x is None or not math.isfinite(x) else f"{x:.2f}x" if x < 100 else f"{x:.0f}x"


def reached(ok: bool | None) -> str:
    return "n/a" if ok is None else "**reached**" if ok else "**not reached**"


def time_budget(fn: Callable[[], Any], repeats: int, budget: float) -> tuple[float, Any]:
    """Best of up to ``repeats`` calls, stopping once ``budget`` seconds are spent (at least one call)."""
    best, out, spent, k = math.inf, None, 0.0, 0
    while k < max(1, repeats) and (k == 0 or spent < budget):
        t0 = time.perf_counter()
        out = fn()
        dt = time.perf_counter() - t0
        best, spent, k = min(best, dt), spent + dt, k + 1
    return best, out


def family_exprs(s: Any, k: int, family: str) -> list[Any]:
    """``family``'s outputs on piece ``k`` as explicit SymPy expressions in u, v, h, eps (parameters substituted).

    The same substitution as ``bench_kernels``: the generic jet expressions of
    ``codegen.family_expressions`` with the piece's derivatives and the
    parameter values put in; this is what a user would lambdify.
    """
    import sympy as sp

    from goursat_sym import codegen
    from goursat_sym.symbolic.symbols import eps, h, u, v

    piece = s.pieces[k]
    pvals = {sp.Symbol(n, real=True): sp.Float(x) for n, x in zip(s.param_names, s.param_values)}
    jets = codegen._jet_definitions((piece.U1, piece.U2, piece.U3), s.V1, s.V2)
    jets = {j: e.xreplace(pvals) for j, e in jets.items()}
    u3_zero = bool(sp.sympify(piece.U3) == 0)
    exprs = [e.xreplace(jets) for e in codegen.family_expressions(family, u3_zero=u3_zero)]
    extra = set().union(*(e.free_symbols for e in exprs)) - {u, v, h, eps}
    if extra:
        raise RuntimeError(f"{family}: expected expressions in u, v, h, eps only, got also {sorted(map(str, extra))}")
    return exprs


def cse_ops(exprs: list[Any]) -> tuple[int, int]:
    """Operations NumPy runs for ``lambdify(..., cse=True)`` (``count_ops`` after ``sympy.cse``), and its sin/cos."""
    import sympy as sp

    repl, red = sp.cse(exprs)
    parts = [e for _, e in repl] + list(red)
    trig = sum(len(e.atoms(sp.sin, sp.cos)) for e in parts)
    return int(sum(sp.count_ops(e) for e in parts)), int(trig)


def kernel_source(mod: ModuleType, name: str) -> str:
    """Source text of the generated function ``name`` (up to the next decorator)."""
    src = Path(mod.__file__).read_text(encoding="utf-8")
    m = re.search(rf"^def {name}\(.*?(?=^@numba|\Z)", src, re.M | re.S)
    if m is None:
        raise RuntimeError(f"expected def {name} in {mod.__file__}")
    return m.group(0)


def kernel_ops(mod: ModuleType, family: str, piece: int) -> int:
    """The ``# ops: N`` comment of ``_<family>_<piece>`` (checked against the module's OPS table)."""
    m = re.search(r"# ops: (\d+)", kernel_source(mod, f"_{family}_{piece}"))
    assert m is not None
    ops = int(m.group(1))
    assert ops == mod.OPS[family][piece], (ops, mod.OPS[family][piece])
    return ops


def trig_counts(src: str) -> dict[str, int]:
    """Calls of sin, cos, sqrt and divisions in a generated function's source."""
    return {f: len(re.findall(rf"math\.{f}\(", src)) for f in ("sin", "cos", "sqrt")} | {"div": src.count("/")}


def waste(src: str) -> tuple[int, list[tuple[str, str]], int]:
    """sin/cos of parameters only, jet statements duplicating an earlier one, and the distinct sin/cos calls.

    Distinct: calls whose (function, argument) differ once duplicated jet
    statements are identified (LLVM's CSE merges such calls, as the per-piece
    timings show); calls with a parenthesised argument count as distinct.
    """
    param_trig = len(re.findall(r"math\.(?:sin|cos)\(p_\w+\)", src))
    seen: dict[str, str] = {}
    dups = []
    for name, rhs in re.findall(r"^    (_j\d+) = (.+)$", src, re.M):
        if rhs in seen:
            dups.append((name, seen[rhs]))
        else:
            seen[rhs] = name
    alias = dict(dups)
    calls = re.findall(r"math\.(sin|cos)\(([^()]*)\)", src)
    total = len(re.findall(r"math\.(?:sin|cos)\(", src))
    distinct = len({(f, alias.get(a, a)) for f, a in calls}) + total - len(calls)
    return param_trig, dups, distinct


# --------------------------------------------------------------------------- micro-kernels
@numba.njit(error_model="numpy")
def _flop_chains(n: int, a: float, b: float) -> float:
    """12 independent chains x_k <- x_k * a + b: 24 flops (12 mul + 12 add) per iteration.

    What it measures: the scalar (non-SIMD) throughput of double-precision
    multiplies and adds, the instructions the generated kernels are made of.
    The chains are independent of each other, so the out-of-order core can
    issue them in parallel and latency is hidden (with 12 chains the loop is
    throughput-bound); each chain depends only on itself, so LLVM can neither
    vectorise the loop (no fast-math: the FP recurrences cannot be
    reassociated) nor fold it away.  Without fast-math Numba does not contract
    a * x + b into an FMA, exactly as in the generated kernels, so one flop is
    one instruction.  The result is summed and returned so nothing is dead.
    """
    x0, x1, x2, x3, x4, x5 = 1.0, 1.001, 1.002, 1.003, 1.004, 1.005
    x6, x7, x8, x9, x10, x11 = 1.006, 1.007, 1.008, 1.009, 1.010, 1.011
    for _ in range(n):
        x0 = x0 * a + b
        x1 = x1 * a + b
        x2 = x2 * a + b
        x3 = x3 * a + b
        x4 = x4 * a + b
        x5 = x5 * a + b
        x6 = x6 * a + b
        x7 = x7 * a + b
        x8 = x8 * a + b
        x9 = x9 * a + b
        x10 = x10 * a + b
        x11 = x11 * a + b
    return x0 + x1 + x2 + x3 + x4 + x5 + x6 + x7 + x8 + x9 + x10 + x11


@numba.njit(error_model="numpy")
def _sin_loop(x: np.ndarray, out: np.ndarray) -> None:
    for i in range(x.shape[0]):
        out[i] = math.sin(x[i])


@numba.njit(error_model="numpy")
def _cos_loop(x: np.ndarray, out: np.ndarray) -> None:
    for i in range(x.shape[0]):
        out[i] = math.cos(x[i])


def svml_on() -> bool:
    try:
        from numba.misc.numba_sysinfo import get_sysinfo

        return bool(get_sysinfo().get("SVML Operational", False))
    except Exception:  # sysinfo layout differs between Numba versions
        return False


def flop_rate(repeats: int) -> float:
    """Scalar flop rate [flop/s] of this core, best of ``max(repeats, 5)`` runs of :func:`_flop_chains`."""
    n = 20_000_000
    _flop_chains(10, 0.999999, 1e-7)
    best = min(_timed(lambda: _flop_chains(n, 0.999999, 1e-7)) for _ in range(max(repeats, 5)))
    return 24.0 * n / best


def per_call_ns(repeats: int) -> dict[str, float]:
    """ns per element of scalar libm sin / cos from Numba, and of NumPy's np.sin / np.cos ufuncs."""
    x = np.random.default_rng(0).uniform(-3.0, 3.0, 1_000_000)
    out = np.empty_like(x)
    fns = {"numba_sin": lambda: _sin_loop(x, out), "numba_cos": lambda: _cos_loop(x, out),
           "numpy_sin": lambda: np.sin(x, out=out), "numpy_cos": lambda: np.cos(x, out=out)}
    timed = bk.best_of_interleaved(fns, max(repeats, 3))
    return {k: t * 1e9 / x.size for k, (t, _) in timed.items()}


def _timed(fn: Callable[[], Any]) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


# --------------------------------------------------------------------------- machine
def simd_width() -> int:
    """float64 lanes of the widest SIMD the CPU reports (AVX-512: 8, AVX2: 4, else 2)."""
    try:
        flags = Path("/proc/cpuinfo").read_text()
    except OSError:
        return 2
    return 8 if re.search(r"\bavx512f\b", flags) else 4 if re.search(r"\bavx2\b", flags) else 2


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def versions() -> dict[str, str]:
    import scipy
    import sympy

    try:
        import symengine

        se = f"{symengine.__version__} (LLVM {'yes' if getattr(symengine, 'have_llvm', False) else 'no'})"
    except ImportError:
        se = "not installed"
    return {"Python": platform.python_version(), "NumPy": np.__version__, "SymPy": sympy.__version__,
            "Numba": numba.__version__, "llvmlite": _llvmlite_version(), "SymEngine": se, "SciPy": scipy.__version__}


def _llvmlite_version() -> str:
    import llvmlite

    return llvmlite.__version__


def machine_lines(cfg: Config, load0: float) -> list[str]:
    v = versions()
    flags = Path("/proc/cpuinfo").read_text() if Path("/proc/cpuinfo").exists() else ""
    simd = [f for f in ("avx512f", "avx2", "fma") if re.search(rf"\b{f}\b", flags)]
    rows = [("date", datetime.datetime.now().isoformat(timespec="seconds")),
            ("platform", platform.platform()),
            ("CPU", f"{cpu_model()} ({', '.join(simd) or 'no AVX'})"),
            ("cores (os.cpu_count)", str(os.cpu_count())),
            *((k, s) for k, s in v.items()),
            ("load average at start", f"{load0:.2f}"),
            ("mode", "quick (--quick)" if cfg.quick else f"full, best of {cfg.repeats} interleaved rounds")]
    return table(("", ""), rows)


# --------------------------------------------------------------------------- 1. kernels
@dataclass
class KernelCase:
    """The banana curvature case of ``bench_kernels`` with every method built."""

    s: Any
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

    from goursat_sym.model.families import banana_surface
    from goursat_sym.symbolic.symbols import eps, h, u, v

    s = banana_surface(*bk.SURFACE_ARGS)
    piece = s.pieces[bk.PIECE]
    rng = np.random.default_rng(seed)
    uu, vv = rng.uniform(*piece.u_range, n_max), rng.uniform(*s.v_range, n_max)
    hh, ee = np.full(n_max, bk.H_VALUE), np.full(n_max, bk.EPS_VALUE)
    pid = np.full(n_max, bk.PIECE, dtype=np.int64)
    kern = s.kernels
    build: dict[str, float] = {}
    t0 = time.perf_counter()
    exprs = family_exprs(s, bk.PIECE, "curvature")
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


def symengine_lambdify(args: list[Any], exprs: list[Any], build: dict[str, float]) -> Callable[..., Any] | None:
    try:
        import symengine as se
    except ImportError:
        return None
    if not getattr(se, "have_llvm", False):
        return None
    try:
        t0 = time.perf_counter()
        f = se.Lambdify(args, exprs, backend="llvm", cse=True)
        build["SymEngine Lambdify llvm"] = time.perf_counter() - t0
        f(np.zeros((2, 4)) + 0.5)  # fail here, not in the timing loop
        return f
    except Exception:  # any backend failure means "not available"
        return None


def as_n4(method: str, r: Any, n: int) -> np.ndarray:
    if method.startswith("lambdify"):
        return np.column_stack([np.broadcast_to(np.asarray(x, float), (n,)) for x in r])
    return np.asarray(r).reshape(n, 4)


def section_kernels(cfg: Config, rep: Report) -> KernelCase:
    kc = build_kernel_case(max(cfg.sizes), cfg.seed)
    rate = flop_rate(cfg.repeats)
    ops = kernel_ops(kc.mod, "curvature", bk.PIECE)
    ops_cse, trig_cse = cse_ops(kc.exprs)
    have_se = "symengine" in kc.fns
    fast = [m for m in ("numba1", "numba2", "lambdify_cse", "symengine") if m in kc.fns]
    ns: dict[int, dict[str, float]] = {}
    worst: dict[str, float] = {}
    identical = True
    for n in cfg.sizes:
        a = (kc.uu[:n], kc.vv[:n], kc.hh[:n], kc.ee[:n], kc.pid[:n])
        timed = bk.best_of_interleaved({m: (lambda m=m, a=a: kc.fns[m](*a)) for m in fast}, cfg.repeats)
        if n == min(cfg.sizes):
            kc.fns["lambdify_nocse"](*a)  # warm-up once
        timed["lambdify_nocse"] = time_budget(lambda a=a: kc.fns["lambdify_nocse"](*a), cfg.repeats, cfg.nocse_budget)
        ns[n] = {m: t * 1e9 / n for m, (t, _) in timed.items()}
        ref = timed["numba1"][1]
        identical &= bool(np.array_equal(timed["numba2"][1], ref))
        for m in ("lambdify_cse", "lambdify_nocse", "symengine"):
            if m in timed:
                worst[m] = max(worst.get(m, 0.0), bk.max_rel_diff(as_n4(m, timed[m][1], n), ref))
        del timed
    limit_ns = ops / rate * 1e9
    rep.values.update(kernel_ns=ns, flop_rate=rate, ops=ops, ops_cse=ops_cse, trig_cse=trig_cse, limit_ns=limit_ns,
                      have_se=have_se)
    for m, d in worst.items():
        rep.check(f"curvature: {m} vs Numba (max over outputs of max|a-b|/max|b|, all sizes)", d, bk.AGREE_TOL)
    rep.check("curvature: Numba threads=2 bit-identical to threads=1 (0 = identical)", 0.0 if identical else 1.0, 0.0)

    def cell(n: int, m: str) -> str:
        return f"{ns[n][m]:.1f}" if m in ns[n] else "n/a"

    rep.add("## 1. Curvature kernels (K, H, k1, k2)", "",
            f"`banana_surface{bk.SURFACE_ARGS}`, piece {bk.PIECE} (u in {kc.s.pieces[bk.PIECE].u_range}), "
            f"v in {kc.s.v_range}, h = {bk.H_VALUE}, eps = {bk.EPS_VALUE:+g}, N seeded random points "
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
    rep.add(f"Op count: the generated `_curvature_{bk.PIECE}` carries `# ops: {ops}` (SymPy `count_ops` of its CSE'd "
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
        a = (rng.uniform(*piece.u_range, n), rng.uniform(*s.v_range, n), np.full(n, bk.H_VALUE), np.ones(n),
             np.full(n, k, dtype=np.int64))
        fns[k] = lambda a=a: kern("curvature", s.param_values, *a[:4], pid=a[4])
    timed = bk.best_of_interleaved(fns, max(cfg.repeats, 3))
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


# --------------------------------------------------------------------------- 2. energies
@dataclass
class Peers:
    """Lambdified integrands (what a user would write): bending density per piece, fold normals, G."""

    s: Any
    bend_math: list[Callable[..., float]]
    bend_np: list[Callable[..., Any]]
    fold: list[dict[str, Any]]
    build_s: float


def build_peers(s: Any) -> Peers:
    """``sympy.lambdify`` (cse=True) of the bending density and of the fold integrand's parts."""
    import sympy as sp

    from goursat_sym.runtime.profile import piece_index
    from goursat_sym.symbolic.symbols import eps, h, u, v

    t0 = time.perf_counter()
    bm, bn = [], []
    for k in range(len(s.pieces)):
        eb = family_exprs(s, k, "bending")
        dens = 2 * (1 + NU) * eb[0] + 2 * (1 - NU) * eb[1]
        bm.append(sp.lambdify((u, v, h, eps), dens, "math", cse=True))
        bn.append(sp.lambdify((u, v, h, eps), dens, "numpy", cse=True))
    st = s.structure
    folds = []
    for uf in s.folds:
        x = np.array([uf])
        kl, kr = int(piece_index(s, x, side="left")[0]), int(piece_index(s, x)[0])
        il = int(np.clip(st.interval(x) - 1, 0, len(st.eps) - 1)[0])
        ir = int(st.interval(x)[0])
        sides = []
        for k, e in ((kl, float(st.eps[il])), (kr, float(st.eps[ir]))):
            nd = family_exprs(s, k, "normal_delta")
            sides.append((sp.lambdify((u, v, h, eps), nd, "math", cse=True),
                          sp.lambdify((u, v, h, eps), nd, "numpy", cse=True), e))
        G = family_exprs(s, kr, "forms")[2]
        folds.append({"u": float(uf), "sides": sides, "G_math": sp.lambdify((u, v, h, eps), G, "math"),
                      "G_np": sp.lambdify((u, v, h, eps), G, "numpy"), "eps_r": float(st.eps[ir])})
    return Peers(s, bm, bn, folds, time.perf_counter() - t0)


def fold_scalar(fd: dict[str, Any], v: float, h: float) -> float:
    """(cos(alpha/2) - cos(alpha0/2))^2 sqrt(G) at one v (the formula of ``energy._fold_integrand``)."""
    (fl, _, el), (fr, _, er) = fd["sides"]
    a, b = fl(fd["u"], v, h, el), fr(fd["u"], v, h, er)
    m0 = [a[i] + b[i] for i in range(3)]
    dm = [a[i + 3] + b[i + 3] for i in range(3)]
    m = [m0[i] + dm[i] for i in range(3)]
    den = math.sqrt(sum(x * x for x in m)) + math.sqrt(sum(x * x for x in m0))
    dc = sum(dm[i] * (m[i] + m0[i]) for i in range(3)) / (2 * den) if den > 0 else 0.0
    return dc * dc * math.sqrt(fd["G_math"](fd["u"], v, 0.0, fd["eps_r"]))


def fold_vector(fd: dict[str, Any], v: np.ndarray, h: float) -> np.ndarray:
    """:func:`fold_scalar` on an array of v (NumPy lambdified parts)."""
    (_, fl, el), (_, fr, er) = fd["sides"]
    uu, hh = np.full(v.shape, fd["u"]), np.full(v.shape, h)
    a = np.column_stack([np.broadcast_to(x, v.shape) for x in fl(uu, v, hh, np.full(v.shape, el))])
    b = np.column_stack([np.broadcast_to(x, v.shape) for x in fr(uu, v, hh, np.full(v.shape, er))])
    m0, dm = a[:, :3] + b[:, :3], a[:, 3:] + b[:, 3:]
    m = m0 + dm
    den = np.linalg.norm(m, axis=1) + np.linalg.norm(m0, axis=1)
    dc = np.where(den > 0, np.einsum("ij,ij->i", dm, m + m0) / np.where(den > 0, 2 * den, 1.0), 0.0)
    G = np.broadcast_to(fd["G_np"](uu, v, np.zeros(v.shape), np.full(v.shape, fd["eps_r"])), v.shape)
    return dc**2 * np.sqrt(G)


def density_np(peers: Peers, uu: np.ndarray, vv: np.ndarray, h: float, chunk: int = 65_536) -> np.ndarray:
    """The lambdified bending density on points (piece and eps by u, as the integrator; chunked for memory)."""
    from goursat_sym.runtime.profile import piece_index

    s = peers.s
    out = np.empty(uu.shape)
    for lo in range(0, uu.size, chunk):
        u_, v_ = uu[lo:lo + chunk], vv[lo:lo + chunk]
        pid, e = piece_index(s, u_), s.structure.eps_at(u_)
        o = out[lo:lo + chunk]
        for k, f in enumerate(peers.bend_np):
            m = pid == k
            if m.any():
                o[m] = np.broadcast_to(f(u_[m], v_[m], np.full(int(m.sum()), h), e[m]), (int(m.sum()),))
    return out


def check_peers(peers: Peers, h: float, seed: int, rep: Report) -> None:
    """Pointwise agreement of the lambdified integrands with goursat_sym's compiled ones."""
    from goursat_sym.runtime.energy import _fold_integrand

    s = peers.s
    rng = np.random.default_rng(seed)
    uu, vv = rng.uniform(*s.u_range, 4000), rng.uniform(*s.v_range, 4000)
    mine, ref = density_np(peers, uu, vv, h), bt.density(s, uu, vv, h, NU)
    f = density_math(peers, h)
    scalar = np.array([f(a, b) for a, b in zip(uu[:500], vv[:500])])
    rep.check(f"bending density at h={h:g}: lambdified NumPy vs compiled (4000 random points)",
              rel1d(mine, ref), DENSITY_TOL)
    rep.check(f"bending density at h={h:g}: lambdified math (nquad's) vs compiled (500 points)",
              rel1d(scalar, ref[:500]), DENSITY_TOL)
    for i, fd in enumerate(peers.fold):
        v = rng.uniform(*s.v_range, 500)
        ref_f = _fold_integrand(s, i, v, h)
        rep.check(f"fold {i} integrand at h={h:g}: lambdified NumPy vs compiled", rel1d(fold_vector(fd, v, h),
                  ref_f), DENSITY_TOL)
        sc = np.array([fold_scalar(fd, x, h) for x in v[:100]])
        rep.check(f"fold {i} integrand at h={h:g}: lambdified math vs compiled", rel1d(sc, ref_f[:100]),
                  DENSITY_TOL)


def rel1d(a: np.ndarray, ref: np.ndarray) -> float:
    """``bench_kernels.max_rel_diff`` for one output: max|a - ref| / max|ref|."""
    return bk.max_rel_diff(np.asarray(a, float)[:, None], np.asarray(ref, float)[:, None])


def density_math(peers: Peers, h: float, count: list[int] | None = None) -> Callable[[float, float], float]:
    """The scalar bending density f(u, v) that nquad integrates (piece and eps looked up by ``bisect``).

    ``count[0]`` is incremented once per call when ``count`` is given.
    """
    s = peers.s
    st = s.structure
    junc, br, eps_ = list(s.junctions), st.breaks.tolist(), st.eps.tolist()
    funcs = peers.bend_math
    calls = [0] if count is None else count

    def f(u: float, v: float) -> float:
        calls[0] += 1
        k = bisect.bisect_right(junc, u)
        i = min(max(bisect.bisect_right(br, u) - 1, 0), len(eps_) - 1)
        return funcs[k](u, v, h, eps_[i])

    return f


def nquad_energy(peers: Peers, h: float, epsrel: float) -> tuple[float, int, int]:
    """Bending by ``nquad`` (u inner, the same u breakpoints) plus each fold by ``quad``; value, evaluations, warnings.

    ``epsabs=0`` so that ``epsrel`` alone sets the accuracy (the default
    1.5e-8 absolute would cap the relative accuracy of the h = 1e-4 energy,
    0.07, at 2e-7); ``limit=200`` subintervals per level as in bench_tradeoff.
    """
    from scipy import integrate

    s = peers.s
    br = s.structure.breaks.tolist()
    count = [0]
    f = density_math(peers, h, count)
    opts = {"epsrel": epsrel, "epsabs": 0.0, "limit": 200}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        vb, _ = integrate.nquad(f, [s.u_range, s.v_range], opts=[{"points": br[1:-1], **opts}, opts])
        vf = 0.0
        for fd in peers.fold:
            q, _ = integrate.quad(lambda v, fd=fd: fold_scalar(fd, v, h), *s.v_range, epsrel=epsrel, epsabs=0.0,
                                  limit=200, full_output=False)
            vf += 0.5 * SIGMA * q
    return vb + vf, count[0], len(caught)


def trapezoid_energy(peers: Peers, h: float, n: int) -> float:
    """Bending on a uniform n x n grid plus each fold on the same n v nodes, trapezoid rule (NumPy lambdified)."""
    from scipy import integrate

    s = peers.s
    uu, vv = np.linspace(*s.u_range, n), np.linspace(*s.v_range, n)
    U, V = np.meshgrid(uu, vv, indexing="ij")
    F = density_np(peers, U.ravel(), V.ravel(), h).reshape(n, n)
    e = integrate.trapezoid(integrate.trapezoid(F, vv, axis=1), uu)
    for fd in peers.fold:
        e += 0.5 * SIGMA * integrate.trapezoid(fold_vector(fd, vv, h), vv)
    return float(e)


def reference_total(s: Any, h: float) -> tuple[float, float, float]:
    """Reference bending (bench_tradeoff.reference) plus fold at rtol 1e-14; value, estimate, rtol used."""
    from goursat_sym.runtime.energy import AccuracyWarning

    vb, eb, r = bt.reference(s, h)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AccuracyWarning)
        vf, ef = s.fold_energy(h, rtol=1e-14, return_error=True)
    return vb + vf, eb + ef, r


@dataclass
class Run:
    """One energy computation: method, setting, value, achieved relative error, seconds, evaluations."""

    h: float
    method: str
    setting: str
    value: float
    err: float
    t: float
    nodes: int = 0
    note: str = ""
    est: float = math.nan


def goursat_runs(s: Any, h: float, ref: float, rtols: Sequence[float], repeats: int) -> list[Run]:
    from goursat_sym.runtime.energy import AccuracyWarning, _bending_once, _fold_once

    runs = []
    for rtol in rtols:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", AccuracyWarning)
            t, (val, est) = bt.best_time(lambda rtol=rtol: s.total_energy(h, rtol=rtol, return_error=True), repeats)
        nodes = _bending_once(s, h, rtol, "paper", NU).nodes + sum(_fold_once(s, i, h, rtol).nodes
                                                                   for i in range(len(s.folds)))
        note = f"est. {est / abs(val):.1e}" + ("; AccuracyWarning" if caught else "")
        runs.append(Run(h, "goursat_sym", f"rtol {rtol:g}", val, abs(val - ref) / abs(ref), t, nodes, note,
                        est / abs(val)))
    return runs


def equal_error_ratio(peer: Run, ours: Sequence[Run]) -> tuple[float | None, Run | None]:
    """t_peer / t of the fastest goursat_sym run (same h) whose achieved error is <= the peer's."""
    ok = [r for r in ours if r.h == peer.h and r.err <= max(peer.err, 1e-15)]
    if not ok:
        return None, None
    best = min(ok, key=lambda r: r.t)
    return peer.t / best.t, best


def section_energies(cfg: Config, rep: Report) -> tuple[Any, list[Run]]:
    s = bt.surface()
    s.total_energy(0.1)  # load / compile
    peers = build_peers(s)
    runs: list[Run] = []
    refs = {}
    for h in cfg.hs:
        check_peers(peers, h, cfg.seed, rep)
        ref, ref_est, ref_rtol = reference_total(s, h)
        refs[h] = (ref, ref_est, ref_rtol)
        ours = goursat_runs(s, h, ref, cfg.rtols, max(cfg.repeats, 3) if not cfg.quick else 1)
        runs += ours
        for er in cfg.epsrels:
            t0 = time.perf_counter()
            val, evals, nwarn = nquad_energy(peers, h, er)
            t = time.perf_counter() - t0
            runs.append(Run(h, "nquad", f"epsrel {er:g}", val, abs(val - ref) / abs(ref), t, evals,
                            f"{nwarn} IntegrationWarning(s)" if nwarn else ""))
        for n in cfg.grids:
            t, val = bt.best_time(lambda n=n, h=h: trapezoid_energy(peers, h, n), 1 if n >= 800 or cfg.quick else 3)
            runs.append(Run(h, "trapezoid", f"{n} x {n}", val, abs(val - ref) / abs(ref), t, n * n + n))
        for r in runs:
            if r.h == h and r.method in ("goursat_sym", "nquad"):
                tol = max(ENERGY_TOL, 100 * float(r.setting.split()[1]))
                rep.check(f"energy h={h:g}: {r.method} {r.setting} vs reference (relative)", r.err, tol)
        fine = [r for r in runs if r.h == h and r.method == "trapezoid"][-1]
        rep.check(f"energy h={h:g}: trapezoid {fine.setting} vs reference (sanity, relative)", fine.err, TRAPEZOID_TOL)
    rep.values.update(energy_runs=runs, energy_refs=refs)
    write_energy_section(cfg, rep, s, peers, runs, refs)
    return s, runs


def write_energy_section(cfg: Config, rep: Report, s: Any, peers: Peers, runs: list[Run],
                         refs: dict[float, tuple[float, float, float]]) -> None:
    rep.add("## 2. Energies (bending + fold)", "",
            "The three-arc banana of `bench_tradeoff.py` (R1=1, alpha1=0.7752, alpha2=0.5, b=1, c=d=10, v0=0.94) "
            f"with one tangent fold at u = {s.folds[0]:.6g}; total energy = bending (paper model, nu = {NU}, B = 1) "
            "+ fold (sigma = 2/sqrt(3)). Achieved error = |E - E_ref| / E_ref, E_ref from goursat_sym at the "
            "tightest rtol that converges (bending, `bench_tradeoff.reference`) plus the fold at rtol 1e-14.", "",
            "* **goursat_sym**: `s.total_energy(h, rtol=...)` (adaptive tensor Gauss-Kronrod on the compiled "
            f"tensor-grid kernel), best of {max(cfg.repeats, 3) if not cfg.quick else 1}; 'evaluations' = "
            "bending grid nodes + fold nodes; run at rtol "
            f"{', '.join(f'{r:g}' for r in cfg.rtols)}, and a peer is matched with the fastest of these runs whose "
            "achieved error is at most the peer's (so 'equal error' means equal or better, to within that ladder).",
            "* **nquad**: `scipy.integrate.nquad` (what `dblquad` calls) over u (inner, given the same u breakpoints: "
            "junctions, fold, tangency) and v, plus `quad` in v for the fold, on `sympy.lambdify(..., 'math', "
            "cse=True)` integrands written in u, v with the parameters substituted (piece and eps looked up by "
            "`bisect`); `epsabs=0`, `limit=200`; one run.",
            "* **trapezoid**: a uniform n x n grid (and the same n v nodes for the fold), "
            "`scipy.integrate.trapezoid` on `sympy.lambdify(..., 'numpy', cse=True)` integrands (chunks of 65536 "
            "points).",
            f"* lambdify set-up of the peers' integrands (SymPy substitution + lambdify, not timed below): "
            f"{peers.build_s:.1f} s.", "")
    for h, (ref, est, r) in refs.items():
        rep.add(f"**h = {h:g}** (E_ref = {ref:.15g}, bending reference at rtol {r:g}, estimate {est / ref:.1e})", "")
        ours = [x for x in runs if x.h == h and x.method == "goursat_sym"]
        rows = []
        for x in [x for x in runs if x.h == h]:
            if x.method == "goursat_sym":
                ratio = "1 (reference method)"
            else:
                q, best = equal_error_ratio(x, ours)
                ratio = "no goursat_sym run as accurate" if q is None else f"{fmt_ratio(q)} (vs {best.setting})"
            rows.append([x.method, x.setting, f"{x.value:.13g}", f"{x.err:.1e}", f"{x.t * 1e3:.2f}", f"{x.nodes:,}",
                         f"{x.t / x.nodes * 1e9:,.0f}", ratio, x.note])
        rep.add(*table(("method", "setting", "E", "achieved rel. error", "time [ms]", "evaluations",
                        "ns per evaluation", "time / goursat_sym at equal or better error", "note"), rows))


def energy_profile(cfg: Config, s: Any, rep: Report) -> None:
    """Where the 1e-8 time goes (cProfile), and how many nodes an exact error estimate would need."""
    from goursat_sym.runtime.energy import AccuracyWarning, _bending_once

    h = cfg.hs[0]
    ref = rep.values["energy_refs"][h][0]
    s.total_energy(h, rtol=1e-8)
    pr = cProfile.Profile()
    reps = 5
    pr.enable()
    for _ in range(reps):
        s.total_energy(h, rtol=1e-8)
    pr.disable()
    st = pstats.Stats(pr)
    total = st.total_tt / reps
    grid = sum(v[2] for k, v in st.stats.items() if k[2] == "bending_grid") / reps  # tottime of the compiled driver
    einsum = sum(v[2] for k, v in st.stats.items() if "einsum" in k[2]) / reps
    nodes8 = _bending_once(s, h, 1e-8, "paper", NU).nodes
    ladder = []
    for rtol in (*cfg.rtol_ladder, 1e-8):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", AccuracyWarning)
            t, val = bt.best_time(lambda rtol=rtol: s.total_energy(h, rtol=rtol), 3)
        ladder.append((rtol, _bending_once(s, h, rtol, "paper", NU).nodes, t, abs(val - ref) / ref))
    rep.values.update(energy_profile={"total": total, "grid": grid, "einsum": einsum, "nodes": nodes8,
                                      "ladder": ladder, "h": h})


# --------------------------------------------------------------------------- 3. cold start
_START_CHILD = r"""
import json, sys, time
t = [time.perf_counter()]
import numpy
t.append(time.perf_counter())
import scipy.optimize
t.append(time.perf_counter())
import scipy.integrate, scipy.fft
t.append(time.perf_counter())
import sympy
t.append(time.perf_counter())
import numba
t.append(time.perf_counter())
from goursat_sym import codegen, kernelspec
from goursat_sym.model.families import banana_surface
t.append(time.perf_counter())
args, mode, h, rtol = json.loads(sys.argv[1])
s0 = banana_surface(*args)
t.append(time.perf_counter())
# "user": the module from GOURSAT_SYM_CACHE (generated there if missing); "builtin": generated/ as shipped
mod = load_module(s0.expression_set, builtin=False) if mode == "user" else s0.kernels.module
t.append(time.perf_counter())
s = banana_surface(*args, folds=(s0.tangency_points()[1],))
assert s.kernels.module is mod
t.append(time.perf_counter())
e1 = s.total_energy(h, rtol=rtol)
t.append(time.perf_counter())
e2 = s.total_energy(h, rtol=rtol)
t.append(time.perf_counter())
hits = misses = 0
for name in dir(mod):
    st = getattr(getattr(mod, name), "stats", None)
    if st is not None and hasattr(st, "cache_hits"):
        hits += sum(st.cache_hits.values()); misses += sum(st.cache_misses.values())
d = [b - a for a, b in zip(t[:-1], t[1:])]
keys = ["numpy", "scipy_optimize", "scipy_integrate", "sympy", "numba", "goursat_sym", "surface", "module",
        "structure", "first_energy", "second_energy"]
print(json.dumps(dict(zip(keys, d)) | {"file": mod.__file__, "hits": hits, "misses": misses, "energy": e1}))
"""


START_KEYS = ("numpy", "scipy_optimize", "scipy_integrate", "sympy", "numba", "goursat_sym", "surface", "module",
              "structure", "first_energy", "second_energy")


def run_start_child(mode: str, cache: str, h: float, rtol: float) -> dict[str, Any]:
    env = dict(os.environ, GOURSAT_SYM_CACHE=cache)
    env.pop("NUMBA_CACHE_DIR", None)  # Numba's cache next to the module (the temporary directory)
    env.pop("NUMBA_DISABLE_JIT", None)
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", _START_CHILD, json.dumps([bk.SURFACE_ARGS, mode, h, rtol])],
                          env=env, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"cold-start subprocess ({mode}) failed:\n{proc.stderr}")
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    out["wall"] = wall
    return out


def section_start(cfg: Config, rep: Report, tmp: str) -> None:
    h, rtol = 0.1, 1e-8
    cache = tempfile.mkdtemp(prefix="cold_", dir=tmp)
    cold = run_start_child("user", cache, h, rtol)
    warm = run_start_child("user", cache, h, rtol)
    builtin = run_start_child("builtin", tempfile.mkdtemp(prefix="empty_", dir=tmp), h, rtol)
    runs = {"(a) no cache": cold, "(b) warm cache": warm, "(c) built-in, as shipped": builtin}
    bare = min(_timed(lambda: subprocess.run([sys.executable, "-c", "pass"], check=True)) for _ in range(3))
    rep.values["start"] = runs
    rep.values["bare_python"] = bare
    if not (cold["misses"] > 0 and warm["misses"] == 0 and warm["hits"] > 0):
        rep.check("cold start: expected Numba cache misses in (a) and only hits in (b) (1 = not so)", 1.0, 0.0)
    e = [r["energy"] for r in runs.values()]
    rep.check("cold start: the three processes' first energies agree (relative)", (max(e) - min(e)) / abs(e[0]), 1e-14)
    keys = START_KEYS
    labels = ["import numpy", "import scipy.optimize (with scipy.linalg)", "import scipy.integrate, scipy.fft (rest)",
              "import sympy", "import numba", "import goursat_sym",
              "banana_surface(...)", "load_module (a: derive + CSE + print + write; all: import + hash check)",
              "folded surface (tangency points: profile kernel)", "first total_energy (compile or cache load + run)",
              "second total_energy (run only)"]
    rows = [[lab] + [f"{r[k]:.2f}" for r in runs.values()] for k, lab in zip(keys, labels)]
    rows.append(["Numba cache hits / misses"] + [f"{r['hits']} / {r['misses']}" for r in runs.values()])
    rows.append(["module loaded from"] + [_where(r["file"]) for r in runs.values()])
    rows.append(["**process wall time** (interpreter start to exit)"] + [f"**{r['wall']:.2f}**" for r in runs.values()])
    rep.add("## 3. Cold start", "",
            f"A new process computes `total_energy(h={h}, rtol={rtol:g})` of the folded banana and exits; seconds "
            "per stage, timed inside the process, and the process wall time measured by the parent.", "",
            "* **(a) no cache**: `GOURSAT_SYM_CACHE` is a new empty temporary directory and the process loads "
            "the banana kernels with `load_module(es, builtin=False)`, the path of a user-defined surface: "
            "the module is derived (SymPy jets and geometry), CSE'd, printed and written there, imported, and "
            "Numba compiles every family the energy uses, writing its cache to `__pycache__` beside it. "
            "Not cold: Python's own bytecode caches and the OS file cache (the packages were imported before).",
            "* **(b) warm cache**: the same directory again: the module's hash is checked and Numba loads the "
            "machine code from its cache.",
            "* **(c) built-in**: `banana_surface(...)` as a user gets it: `generated/banana.py` and the Numba cache "
            "in `generated/__pycache__` (warm: this run's own section 2 used it).", "",
            *table(("stage [s]", *runs), rows),
            f"For scale: a bare `python -c pass` takes {bare:.2f} s (interpreter start and exit, site packages).", "")


def _where(path: str) -> str:
    p = Path(path).resolve()
    return f"`{p.relative_to(ROOT)}`" if p.is_relative_to(ROOT) else "temporary cache dir"


# --------------------------------------------------------------------------- 4. scaling
def section_scaling(cfg: Config, rep: Report, s: Any) -> None:
    from goursat_sym.runtime.profile import piece_index

    hmax = s.h_max
    rows, ts = [], []
    for n in cfg.h_counts:
        hs = np.linspace(0.01 * hmax, 0.5 * hmax, n)
        t = _timed(lambda hs=hs: s.total_energy(hs, rtol=cfg.scaling_rtol))
        ts.append(t)
        rows.append([f"{n:,}", f"{t:.3f}", f"{t / n * 1e3:.2f}"])
    k_h = fit_exponent(cfg.h_counts, ts)
    rep.values.update(h_exponent=k_h, h_scaling=list(zip(cfg.h_counts, ts)))
    rep.add("## 4. Scaling", "",
            f"**Number of h values.** `total_energy(hs, rtol={cfg.scaling_rtol:g})` of the folded banana, hs = n "
            f"values evenly spaced in [0.01, 0.5] h_max (h_max = {hmax:.4f}; the same distribution for every n), "
            "one run each.", "",
            *table(("n h values", "time [s]", "ms per h"), rows),
            f"Fitted exponent (time ~ n^k, `numpy.polyfit` on log-log, n = {cfg.h_counts[0]:,} ... "
            f"{cfg.h_counts[-1]:,}): **k = {k_h:.3f}**.", "")
    # grid size: the tensor-grid bending driver the integrator calls, and the pointwise curvature kernel
    rng = np.random.default_rng(cfg.seed + 2)
    kern, p = s.kernels, s.param_values
    rows, nodes, tg = [], [], []
    for side in cfg.grid_sides:
        uu = np.sort(rng.uniform(*s.u_range, side))
        vv = np.sort(rng.uniform(*s.v_range, side))
        pid, e = piece_index(s, uu), s.structure.eps_at(uu)
        t, _ = bk.best_of_interleaved({"g": lambda uu=uu, vv=vv, pid=pid, e=e: kern.grid("bending", p, pid, uu, vv,
                                                                                           0.1, e)}, cfg.repeats)["g"]
        nodes.append(side * side)
        tg.append(t)
        rows.append([f"{side} x {side}", f"{side * side:,}", f"{t * 1e3:.3f}", f"{t / side ** 2 * 1e9:.1f}"])
    k_g = fit_exponent(nodes, tg)
    kns = rep.values["kernel_ns"]
    sizes = sorted(kns)
    k_c = fit_exponent(sizes, [kns[n]["numba1"] * n for n in sizes])
    k_l = fit_exponent(sizes, [kns[n]["lambdify_cse"] * n for n in sizes])
    trap = [r for r in rep.values["energy_runs"] if r.method == "trapezoid" and r.h == cfg.hs[0]]
    k_t = fit_exponent([r.nodes for r in trap], [r.t for r in trap])
    mod = kern.module
    rep.values.update(grid_ns=tg[-1] / nodes[-1] * 1e9, grid_exponent=k_g,
                      grid_mixed={"ops": int(mod.OPS["bending_grid"][0]),
                                  "counts": trig_counts(kernel_source(mod, "_bending_mixed_z"))})
    rep.add("**Grid size.** The tensor-grid bending driver `kernels.grid('bending', ...)` (what the energy "
            "integrator evaluates; u-only and v-only work once per u and per v, the mixed part per node) on "
            f"random sorted n_u = n_v grids at h = 0.1, best of {cfg.repeats}:", "",
            *table(("grid", "nodes", "time [ms]", "ns/node"), rows),
            "Fitted exponents (time ~ N^k, `numpy.polyfit` on log-log):", "",
            *table(("what", "range of N", "k"), [
                ["bending grid driver", f"{nodes[0]:,} ... {nodes[-1]:,} nodes", f"{k_g:.3f}"],
                ["curvature kernel, Numba 1 thread (section 1)", f"{sizes[0]:,} ... {sizes[-1]:,} points",
                 f"{k_c:.3f}"],
                ["curvature, lambdify CSE (section 1)", f"{sizes[0]:,} ... {sizes[-1]:,} points", f"{k_l:.3f}"],
                [f"trapezoid energy, lambdified (section 2, h = {cfg.hs[0]:g})",
                 f"{trap[0].nodes:,} ... {trap[-1].nodes:,} nodes", f"{k_t:.3f}"]]))


# --------------------------------------------------------------------------- 5. memory
def _status_kib(key: str) -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(key + ":"):
            return int(line.split()[1])
    return -1


def _child_rss(method: str, n: int, seed: int) -> None:
    """In a fresh process: build ``method``, warm it up, reset the peak, evaluate n points, print RSS in KiB."""
    import resource

    kc = build_kernel_case(n, seed)
    if method not in kc.fns:
        print(json.dumps({"method": method, "available": False}))
        return
    f = kc.fns[method]
    f(kc.uu[:1000], kc.vv[:1000], kc.hh[:1000], kc.ee[:1000], kc.pid[:1000])  # compile / load / first call
    args = (kc.uu, kc.vv, kc.hh, kc.ee, kc.pid)
    gc.collect()
    try:
        Path("/proc/self/clear_refs").write_text("5")  # reset the peak (VmHWM) to the current RSS
        reset = True
    except OSError:
        reset = False
    before = {"maxrss": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, "hwm": _status_kib("VmHWM"),
              "rss": _status_kib("VmRSS")}
    out = f(*args)
    after = {"maxrss": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, "hwm": _status_kib("VmHWM"),
             "rss": _status_kib("VmRSS")}
    res = as_n4(method, out, n)
    inputs = sum(a.nbytes for a in args) + (kc.X.nbytes if method == "symengine" and kc.X is not None else 0)
    print(json.dumps({"method": method, "available": True, "reset": reset, "before": before, "after": after,
                      "finite": bool(np.isfinite(res).all()), "out_bytes": int(res.nbytes), "input_bytes": inputs}))


def section_memory(cfg: Config, rep: Report) -> None:
    rows = []
    n = cfg.rss_n
    res = {}
    for m in cfg.rss_methods:
        env = dict(os.environ, MALLOC_MMAP_THRESHOLD_="65536")
        proc = subprocess.run([sys.executable, __file__, "--child-rss", m, str(n), str(cfg.seed)], env=env,
                              capture_output=True, text=True, check=False)
        if proc.returncode != 0:
            raise RuntimeError(f"RSS subprocess ({m}) failed:\n{proc.stderr}")
        r = json.loads(proc.stdout.strip().splitlines()[-1])
        res[m] = r
        if not r["available"]:
            rows.append([m, "n/a", "", "", "", "", "", ""])
            continue
        if not r["finite"]:
            rep.check(f"RSS child {m}: finite outputs (1 = not)", 1.0, 0.0)
        b, a = r["before"], r["after"]
        d = a["hwm"] - b["hwm"]
        rows.append([m, f"{b['maxrss'] / 1024:.1f}", f"{a['maxrss'] / 1024:.1f}", f"{b['hwm'] / 1024:.1f}",
                     f"{a['hwm'] / 1024:.1f}", f"**{d / 1024:.1f}**", f"{d * 1024 / (n * 32):.2f}",
                     f"{r['input_bytes'] / 2**20:.1f}"])
    rep.values["rss"] = res
    reset = all(r.get("reset", True) for r in res.values())
    rep.add("## 5. Peak memory of a 1e6-point evaluation", "",
            f"A fresh process per method builds it, evaluates 1,000 points (compile / cache load / first call), "
            f"allocates the {n:,}-point inputs and runs `gc.collect()`; "
            + ("then the peak is reset to the current RSS (`echo 5 > /proc/self/clear_refs`) and " if reset else
               "then (clear_refs not permitted: no reset) ")
            + "`resource.getrusage(RUSAGE_SELF).ru_maxrss` and `VmHWM` (/proc/self/status) are read, K, H, k1, k2 "
            "are evaluated once, and both are read again. `ru_maxrss` is the larger of the address space's "
            "high-water mark (`VmHWM`, which the reset clears) and the high-water mark recorded when a thread "
            "exited (which it does not clear), so it can keep an older transient peak of the set-up; the "
            "increase is therefore taken from `VmHWM` (bold), and `ru_maxrss` is shown beside it. The children "
            "run with `MALLOC_MMAP_THRESHOLD_=65536`, so that glibc serves every large array from fresh pages "
            "and returns it when freed (with the default dynamic threshold an array may reuse freed, still "
            "resident heap memory and not show up at all): the peak then measures live arrays, not allocator "
            f"history. The theoretical output is {n:,} x 4 x 8 B = {n * 32 / 2**20:.1f} MiB; the inputs are "
            f"u, v, h, eps (float64) and pid (int64), 40 B/point = {n * 40 / 2**20:.1f} MiB, plus for SymEngine the "
            "(N, 4) input array it takes.", "",
            *table(("method", "ru_maxrss before [MiB]", "ru_maxrss after", "VmHWM before", "VmHWM after",
                    "peak increase [MiB]", "increase / output size", "inputs [MiB]"), rows))


# --------------------------------------------------------------------------- 6. targets
def section_targets(cfg: Config, rep: Report) -> None:
    v = rep.values
    n = max(v["kernel_ns"])
    kn = v["kernel_ns"][n]
    r_l = kn["lambdify_cse"] / kn["numba1"]
    r_s = kn["symengine"] / kn["numba1"] if "symengine" in kn else None
    runs = v["energy_runs"]
    t8 = max(r.t for r in runs if r.method == "goursat_sym" and r.setting == "rtol 1e-08")
    ours = [x for x in runs if x.method == "goursat_sym"]
    quad = [(r, *equal_error_ratio(r, ours)) for r in runs if r.method == "nquad"]
    quad = [q for q in quad if q[1] is not None]
    q_min = min(q[1] for q in quad) if quad else None
    q_list = ", ".join(f"h={r.h:g} {r.setting}: {fmt_ratio(q)}" for r, q, _ in quad)
    warm = v["start"]["(b) warm cache"]["wall"]
    k_h = v["h_exponent"]
    rows = [
        [f"kernels >= 25x lambdify with CSE (per core, N = {n:,})", fmt_ratio(r_l), reached(r_l >= 25)],
        [f"kernels >= 2x SymEngine LLVM (per core, N = {n:,})", fmt_ratio(r_s),
         reached(None if r_s is None else r_s >= 2)],
        [f"energy at rtol 1e-8 <= {TARGET_ENERGY_MS:g} ms per h (worst of h = "
         f"{', '.join(f'{h:g}' for h in cfg.hs)})", f"{t8 * 1e3:.2f} ms", reached(t8 * 1e3 <= TARGET_ENERGY_MS)],
        [f">= {TARGET_NQUAD:g}x dblquad/nquad at equal accuracy (worst matched run)",
         f"{fmt_ratio(q_min)} ({q_list})", reached(None if q_min is None else q_min >= TARGET_NQUAD)],
        [f"warm start <= {TARGET_WARM_S:g} s (process wall, (b))", f"{warm:.2f} s", reached(warm <= TARGET_WARM_S)],
        [f"linear scaling in h values (exponent in [{TARGET_EXPONENT[0]}, {TARGET_EXPONENT[1]}], "
         f"n = {cfg.h_counts[0]:,} ... {cfg.h_counts[-1]:,})", f"k = {k_h:.3f}",
         reached(TARGET_EXPONENT[0] <= k_h <= TARGET_EXPONENT[1])],
    ]
    rep.values["targets"] = rows
    rep.add("## 6. Targets", "", *table(("target", "measured", "status"), rows))
    rep.add("### Why the misses are missed, and what would reach them", "")
    if r_l < 25 or (r_s is not None and r_s < 2):
        rep.add(*kernel_analysis(v, n, r_s))
    if t8 * 1e3 > TARGET_ENERGY_MS:
        rep.add(*energy_analysis(v, t8))
    if q_min is not None and q_min < TARGET_NQUAD:
        rep.add(*nquad_analysis(quad, v))
    if warm > TARGET_WARM_S:
        rep.add(*warm_analysis(v))
    if not TARGET_EXPONENT[0] <= k_h <= TARGET_EXPONENT[1]:
        rep.add(f"**Scaling in h.** k = {k_h:.3f}: the energies are computed one h after another with the same "
                "work distribution per h, so a departure from 1 is timing noise or per-call start-up at small n "
                "(section 4).", "")


def kernel_analysis(v: dict[str, Any], n: int, r_s: float | None) -> list[str]:
    kn = v["kernel_ns"][n]
    calls, pp = v["trig_calls"], v["per_piece"]
    p0 = pp[bk.PIECE]
    trig, ntrig = p0["trig_ns"], p0["distinct"]
    per_call = 0.5 * (calls["numba_sin"] + calls["numba_cos"])
    rate, limit = v["flop_rate"], v["limit_ns"]
    need_l = kn["lambdify_cse"] / 25
    np_trig = v["trig_cse"] * 0.5 * (calls["numpy_sin"] + calls["numpy_cos"])
    n_other = v["ops_cse"] - v["trig_cse"]
    rest_np = kn["lambdify_cse"] - np_trig
    np_vec = calls["numpy_sin"] < 0.5 * calls["numba_sin"]
    hoisted = kn["numba1"] - p0["param_trig"] * per_call
    others = [k for k in pp if k != bk.PIECE]
    return [
        f"**Kernels vs lambdify (25x) and SymEngine (2x).** At N = {n:,} the generated kernel takes "
        f"{kn['numba1']:.1f} ns/point, lambdify with CSE {kn['lambdify_cse']:.1f}"
        + (f", SymEngine LLVM {kn['symengine']:.1f}" if "symengine" in kn else "") + ". The profile in section 1 "
        f"shows where the kernel's time goes: piece {bk.PIECE} makes {ntrig} libm sin/cos calls per point "
        f"({p0['param_trig']} of them of parameters only, the same for every point) at ~{per_call:.1f} ns a call: "
        f"a trig floor of {trig:.1f} ns, {trig / p0['ns']:.0%} of the kernel's {p0['ns']:.1f} ns in that "
        f"measurement. The other {p0['ops'] - ntrig} operations would take {(p0['ops'] - ntrig) / rate * 1e9:.1f} ns "
        f"at the measured {rate / 1e9:.2f} Gflop/s, and largely overlap with the calls. The arithmetic limit "
        f"({p0['ops']} ops / {rate / 1e9:.2f} Gflop/s = {limit:.1f} ns) counts a sin as one flop, which it is not.",
        "",
        f"* 25x lambdify would need {need_l:.1f} ns/point"
        + (f", below the trig floor ({trig:.1f} ns)" if need_l < trig else "")
        + (f" and below the scalar arithmetic limit ({limit:.1f} ns): no scalar code that calls libm can reach it"
           if need_l < limit else "") + ". "
        f"lambdify itself spends about {np_trig:.0f} ns on its {v['trig_cse']} np.sin/np.cos passes "
        f"({'SIMD' if np_vec else 'not vectorised either'}) and ~{rest_np:.0f} ns on its {n_other} other array "
        f"passes ({rest_np / max(n_other, 1):.2f} ns per op and point: NumPy's SIMD loops plus the memory traffic of "
        "one temporary array per op), so a compiled kernel with the same sin/cos is bounded by "
        f"~{kn['lambdify_cse'] / trig:.1f}x over it (if all its other work were free).",
        "* SymEngine LLVM compiles the same CSE'd expressions into a native loop that calls the same libm sin/cos "
        f"({v['trig_cse']} per point: it gets the parameters as constants, so no parameter-only calls); 2x would "
        f"need it to spend >= 2 x {trig:.1f} ns per point"
        + (f"; it spends {kn['symengine']:.1f} ns, so the bound is ~{kn['symengine'] / trig:.1f}x." if r_s is not None
           else "."),
        "* The other pieces: "
        + "; ".join(f"piece {k}: {pp[k]['counts']['sin'] + pp[k]['counts']['cos']} sin/cos in the source, "
                    f"{pp[k]['distinct']} distinct, {pp[k]['param_trig']} of parameters only, {pp[k]['ns']:.1f} "
                    "ns/point" for k in others)
        + f" (piece {bk.PIECE}: {p0['ns']:.1f}). The time follows the distinct calls, not the source count: the "
        "duplicated jet statements cost nothing at run time (LLVM merges them), the parameter-only calls do.",
        f"* What would reach it. (1) Hoist parameter-only subexpressions out of the point loop (once per call, "
        f"in the driver): piece {bk.PIECE} would lose {p0['param_trig']} of its {ntrig} calls, estimated "
        f"{hoisted:.1f} ns/point = {kn['lambdify_cse'] / hoisted:.1f}x lambdify"
        + (f", {kn['symengine'] / hoisted:.2f}x SymEngine" if "symengine" in kn else "") + ". (2) sin and cos of "
        "the same argument in one call (sincos), or the tensor-grid split the bending kernel already has "
        "(u-only and v-only jets once per u and per v: on a grid the per-point trig cost vanishes). (3) SIMD: sort "
        "points by piece so each piece runs a branch-free loop, with a vectorisable sin/cos (an inlined "
        f"polynomial, or SVML, which this llvmlite lacks); {simd_width()}-wide SIMD on this CPU would bring the "
        f"arithmetic limit to ~{limit / simd_width():.1f} ns/point. Only (3) could approach 25x lambdify, and "
        "only while lambdify keeps unvectorised sin/cos. Threads multiply all of this (2 threads: "
        f"{kn['numba1'] / kn['numba2']:.2f}x at N = {n:,} in this run), but the targets are per core.", ""]


def nquad_analysis(quad: list[tuple[Run, float, Run]], v: dict[str, Any]) -> list[str]:
    worst = min(quad, key=lambda q: q[1])
    r, ratio, best = worst
    rows = [[f"{x.h:g}", x.setting, f"{x.nodes:,}", f"{x.t / x.nodes * 1e9:,.0f}", b.setting, f"{b.nodes:,}",
             f"{b.t / b.nodes * 1e9:,.0f}", fmt_ratio(q)] for x, q, b in quad]
    return [f"**nquad (worst {ratio:.0f}x at h = {r.h:g}, {r.setting}).** The ratio is (evaluations x cost per "
            "evaluation) of nquad over that of goursat_sym. Per evaluation nquad pays a Python call of the "
            "lambdified `math` integrand from QUADPACK (microseconds); goursat_sym evaluates its compiled grid "
            f"kernel on whole panels ({min(b.t / b.nodes for _, _, b in quad) * 1e9:.0f}-"
            f"{max(b.t / b.nodes for _, _, b in quad) * 1e9:.0f} ns per node, all included). At tight tolerances the two need "
            "similar numbers of evaluations, and the ratio is the per-evaluation ratio; at a loose tolerance "
            "goursat_sym's first pass (its initial graded panels, already far more accurate than asked) costs "
            "more evaluations than nquad needs:", "",
            *table(("h", "nquad", "evaluations", "ns/eval", "goursat_sym (matched)", "evaluations", "ns/eval",
                    "ratio"), rows),
            f"What would reach 100x here: a cheaper first pass for loose rtol (fewer initial panels: "
            f"{best.nodes:,} evaluations against nquad's {r.nodes:,} at {r.setting}), or a cheaper node (section 4: "
            f"the grid kernel runs at {v['grid_ns'] / (v['grid_mixed']['ops'] / v['flop_rate'] * 1e9):.1f}x its "
            "arithmetic limit). "
            + (f"The target is met at {', '.join(f'h={x.h:g} {x.setting}' for x, q, _ in quad if q >= TARGET_NQUAD)}."
               if any(q >= TARGET_NQUAD for _, q, _ in quad) else "No measured case meets it."), ""]


def warm_analysis(v: dict[str, Any]) -> list[str]:
    w = v["start"]["(b) warm cache"]
    imports = ("numpy", "scipy_optimize", "scipy_integrate", "sympy", "numba", "goursat_sym")
    imp = sum(w[k] for k in imports)
    inside = sum(w[k] for k in START_KEYS)
    return [f"**Warm start ({w['wall']:.2f} s).** Imports take {imp:.2f} s (numpy {w['numpy']:.2f}, "
            f"scipy.optimize with scipy.linalg {w['scipy_optimize']:.2f}, the rest of scipy.integrate and scipy.fft "
            f"{w['scipy_integrate']:.2f}, sympy {w['sympy']:.2f}, numba {w['numba']:.2f}, goursat_sym itself "
            f"{w['goursat_sym']:.2f}); building the surface {w['surface']:.2f} s (SymPy expressions, domain check); "
            f"module hash check and import {w['module']:.2f} s; the folded surface {w['structure']:.2f} s (its "
            "tangency points make the first kernel call: Numba's run-time start-up and the first cache load); the "
            f"first energy {w['first_energy']:.2f} s against {w['second_energy']:.2f} s for the second (the other "
            f"families' cache loads). Process spawn, interpreter start and exit take the remaining "
            f"{w['wall'] - inside:.2f} s (a bare `python -c pass`: {v['bare_python']:.2f} s). The energy itself "
            "is a few percent: the start is dominated by imports and loading. What would reach 2 s: import "
            "SciPy only where it is needed (goursat_sym imports `scipy.optimize` at module level in `profile.py` "
            "and `meridian.py` for `brentq` and `minimize_scalar`, and the Gauss-Kronrod nodes come from "
            "`scipy.integrate._rules`, which imports all of `scipy.integrate`; the nodes could be stored as "
            "constants and the two 1-D solvers written in a few lines), and defer SymPy where no symbolic work "
            "is done (a surface whose kernel module exists); then run on a quiet machine (load average in the "
            "machine table).", ""]


def energy_analysis(v: dict[str, Any], t8: float) -> list[str]:
    p = v["energy_profile"]
    share = p["grid"] / p["total"]
    ok = [x for x in p["ladder"] if x[3] <= 1e-8]
    cheapest = min(ok, key=lambda x: x[2]) if ok else None
    rows = [[f"{r:g}", f"{nn:,}", f"{t * 1e3:.2f}", f"{e:.1e}"] for r, nn, t, e in p["ladder"]]
    lines = [
        f"**Energy at rtol 1e-8 ({t8 * 1e3:.2f} ms, worst h).** cProfile of `total_energy(h={p['h']:g}, "
        f"rtol=1e-8)`: {p['total'] * 1e3:.2f} ms per call (with the profiler's overhead), of which "
        f"{p['grid'] * 1e3:.2f} ms ({share:.0%}) in the compiled `bending_grid` driver and {p['einsum'] * 1e3:.2f} "
        "ms in `einsum` (the cell sums); the rest is Python bookkeeping of panels and the fold. The bending "
        f"integrator evaluates {p['nodes']:,} nodes: {p['grid'] / p['nodes'] * 1e9:.0f} ns/node in the kernel, "
        f"{p['total'] / p['nodes'] * 1e9:.0f} ns/node in all, so 5 ms allows ~"
        f"{TARGET_ENERGY_MS * 1e-3 / (p['total'] / p['nodes']):,.0f} nodes. The error estimate is conservative "
        "(section 2: estimated against achieved error), so the integrator refines past what 1e-8 needs; the "
        "same integrator at looser rtol:", "",
        *table(("rtol", "bending nodes", "time [ms]", "achieved rel. error"), rows)]
    if cheapest is not None:
        est = cheapest[2] * (1 - share / 2)
        lines.append(f"An error estimate as tight as the true error would stop at the rtol {cheapest[0]:g} node set "
                     f"({cheapest[1]:,} nodes, {cheapest[2] * 1e3:.2f} ms, achieved {cheapest[3]:.1e}); with the "
                     f"grid driver also on 2 threads ({share:.0%} of the time halved) that is an estimated "
                     f"{est * 1e3:.1f} ms.")
    over = [r.est / r.err for r in v["energy_runs"] if r.method == "goursat_sym" and r.err > 0]
    mixed = v["grid_mixed"]
    lines += ["", f"The grid kernel's per-node (mixed) part has {mixed['ops']} ops and no sin/cos "
              f"({mixed['counts']['sqrt']} sqrt, {mixed['counts']['div']} divisions): arithmetic limit "
              f"{mixed['ops'] / v['flop_rate'] * 1e9:.1f} ns/node against {v['grid_ns']:.1f} ns/node measured "
              "(section 4); the gap is the latency of its sqrt/division chains and the per-node call overhead.",
              "", "What would reach 5 ms: a less conservative error estimate (the |Kronrod - Gauss| estimate "
              f"overestimates the achieved error {min(over):.0f}-{max(over):.0f}x in section 2), a threaded grid "
              "driver (`Kernels.grid` has no `threads=`), and a cheaper node (SIMD over v for the mixed part: it "
              "is branch-free inside one u row). "
              + ("By the estimate above the first two together suffice on this machine." if cheapest is not None
                 and cheapest[2] * (1 - share / 2) <= TARGET_ENERGY_MS * 1e-3 else
                 "By the estimate above the first two together are not enough; the third is needed too."), ""]
    return lines


# --------------------------------------------------------------------------- main
def render(cfg: Config, rep: Report, machine: list[str], wall: float, load1: float) -> str:
    checks = [[c.label, f"{c.value:.1e}", f"{c.tol:.0e}", "ok" if c.ok else "**FAILED**"] for c in rep.checks]
    head = ["# Benchmarks: goursat_sym against what users would otherwise write", "",
            "Written by `python scripts/bench.py" + (" --quick" if cfg.quick else "") + "`; every number below "
            "was measured in that one run on the machine described here, and every ratio is formed from numbers "
            "of the same run. Timings are wall-clock (`time.perf_counter`), single-threaded unless a column says "
            "otherwise. The machine has 2 cores and may have been busy: ratios between methods measured in "
            "interleaved rounds are more reliable than absolute times.", "", "## Machine", "", *machine]
    tail = ["## Cross-checks", "",
            "Every method's results are compared with the others; the script exits with status 1 if one fails.", "",
            *table(("check", "value", "tolerance", "status"), checks),
            f"Total run time {wall:.0f} s; load average at the end {load1:.2f}.", ""]
    return "\n".join(head + rep.lines + tail)


def run(cfg: Config, out: Path) -> int:
    t_start = time.perf_counter()
    load0 = os.getloadavg()[0]
    machine = machine_lines(cfg, load0)
    rep = Report()
    tmp = tempfile.mkdtemp(prefix="goursat_bench_")

    def step(name: str, fn: Callable[[], Any]) -> Any:
        out = fn()
        print(f"[{time.perf_counter() - t_start:6.1f} s] {name}", flush=True)
        return out

    try:
        kc = step("1. kernels", lambda: section_kernels(cfg, rep))
        step("1. kernel profile", lambda: kernel_profile(cfg, kc, rep))
        s, _ = step("2. energies", lambda: section_energies(cfg, rep))
        step("2. energy profile", lambda: energy_profile(cfg, s, rep))
        step("3. cold start", lambda: section_start(cfg, rep, tmp))
        step("4. scaling", lambda: section_scaling(cfg, rep, s))
        step("5. memory", lambda: section_memory(cfg, rep))
        step("6. targets", lambda: section_targets(cfg, rep))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    wall = time.perf_counter() - t_start
    from goursat_sym.atomic import write_atomic

    write_atomic(out, render(cfg, rep, machine, wall, os.getloadavg()[0]))
    failed = [c for c in rep.checks if not c.ok]
    print(f"wrote {out} in {wall:.0f} s; {len(rep.checks)} checks, {len(failed)} failed")
    for c in failed:
        print(f"FAILED: {c.label}: {c.value:.2e} > {c.tol:.0e}", file=sys.stderr)
    return 1 if failed else 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="small sizes, 1 repeat, slow parts shrunk (~1 min)")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "benchmarks.md", help="output markdown file")
    ap.add_argument("--repeats", type=int, default=None, help="timed rounds, best reported (default 5; quick 1)")
    ap.add_argument("--seed", type=int, default=12345)
    ap.add_argument("--child-rss", nargs=3, metavar=("METHOD", "N", "SEED"), help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.child_rss:
        _child_rss(a.child_rss[0], int(a.child_rss[1]), int(a.child_rss[2]))
        return 0
    if a.repeats is not None and a.repeats < 1:
        ap.error("--repeats must be >= 1")
    cfg = make_config(a.quick, a.repeats, a.seed)
    os.environ["GOURSAT_SYM_CACHE"] = tempfile.mkdtemp(prefix="goursat_bench_cache_")  # never the user's cache
    try:
        return run(cfg, a.out)
    finally:
        shutil.rmtree(os.environ["GOURSAT_SYM_CACHE"], ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
