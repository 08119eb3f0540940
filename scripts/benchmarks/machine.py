"""The machine: scalar and packed (SIMD) flop rates, the cost of a sin/cos pair, SIMD width, CPU and versions.

>>> simd_width() in (2, 4, 8)
True
"""

from __future__ import annotations

import datetime
import math
import os
import platform
import re
from pathlib import Path

import numba
import numpy as np

from goursat_sym.runtime import vecmath

from .common import Config, best_of_interleaved, table, timed

__all__ = [
    "flop_rate",
    "simd_flop_rate",
    "simd_loop_asm",
    "div_sqrt_ns",
    "sincos_ns",
    "packed_counts",
    "lanes",
    "loop_asm_counts",
    "svml_on",
    "simd_width",
    "cpu_model",
    "versions",
    "machine_lines",
]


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
def _simd_flops(x: np.ndarray, a: float, b: float, reps: int) -> None:
    """55 flops per element, in a loop LLVM vectorises: the packed (SIMD) throughput of mul and add.

    Per element: 3 adds start four independent chains, each chain makes 6
    steps z <- z * a + b (48 flops), 3 adds and a multiply join them.  The elements are
    independent, so LLVM vectorises the loop over i (the generated kernels'
    loops are vectorised the same way: one lane per point) and the four
    chains hide the latency.  No fast-math and no FMA contraction, as in the
    generated kernels.  ``x`` should fit in L1 (1024 elements): the loads
    and stores are then not the limit.
    """
    for _ in range(reps):
        for i in range(x.shape[0]):
            y = x[i]
            z = y + 0.5
            w = y + 0.25
            q = y + 0.125
            y = y * a + b
            z = z * a + b
            w = w * a + b
            q = q * a + b
            y = y * a + b
            z = z * a + b
            w = w * a + b
            q = q * a + b
            y = y * a + b
            z = z * a + b
            w = w * a + b
            q = q * a + b
            y = y * a + b
            z = z * a + b
            w = w * a + b
            q = q * a + b
            y = y * a + b
            z = z * a + b
            w = w * a + b
            q = q * a + b
            y = y * a + b
            z = z * a + b
            w = w * a + b
            q = q * a + b
            x[i] = ((y + z) + (w + q)) * 0.25


@numba.njit(error_model="numpy")
def _simd_div(x: np.ndarray, reps: int) -> None:
    """24 packed divisions per element (4 independent chains of 6 steps z <- 1 / (z + 1.5)), vectorised."""
    for _ in range(reps):
        for i in range(x.shape[0]):
            y = x[i]
            z = y + 0.5
            w = y + 0.25
            q = y + 0.125
            for _k in range(6):
                y = 1.0 / (y + 1.5)
                z = 1.0 / (z + 1.5)
                w = 1.0 / (w + 1.5)
                q = 1.0 / (q + 1.5)
            x[i] = ((y + z) + (w + q)) * 0.25


@numba.njit(error_model="numpy")
def _simd_sqrt(x: np.ndarray, reps: int) -> None:
    """24 packed square roots per element (4 independent chains of 6 steps z <- sqrt(z + 1.5)), vectorised."""
    for _ in range(reps):
        for i in range(x.shape[0]):
            y = x[i]
            z = y + 0.5
            w = y + 0.25
            q = y + 0.125
            for _k in range(6):
                y = math.sqrt(y + 1.5)
                z = math.sqrt(z + 1.5)
                w = math.sqrt(w + 1.5)
                q = math.sqrt(q + 1.5)
            x[i] = ((y + z) + (w + q)) * 0.25


@numba.njit(error_model="numpy")
def _vec_sincos(x: np.ndarray, s: np.ndarray, c: np.ndarray, reps: int) -> None:
    for _ in range(reps):
        for i in range(x.shape[0]):
            s[i], c[i] = vecmath.sincos(x[i])


@numba.njit(error_model="numpy")
def _libm_sincos(x: np.ndarray, s: np.ndarray, c: np.ndarray, reps: int) -> None:
    for _ in range(reps):
        for i in range(x.shape[0]):
            s[i] = math.sin(x[i])
            c[i] = math.cos(x[i])


def svml_on() -> bool:
    """Whether Numba reports Intel SVML (vectorised transcendental functions) as operational."""
    try:
        from numba.misc.numba_sysinfo import get_sysinfo

        return bool(get_sysinfo().get("SVML Operational", False))
    except Exception:  # sysinfo layout differs between Numba versions
        return False


def flop_rate(repeats: int) -> float:
    """Scalar flop rate [flop/s] of this core, best of ``max(repeats, 5)`` runs of :func:`_flop_chains`."""
    n = 20_000_000
    _flop_chains(10, 0.999999, 1e-7)
    best = min(timed(lambda: _flop_chains(n, 0.999999, 1e-7)) for _ in range(max(repeats, 5)))
    return 24.0 * n / best


def simd_flop_rate(repeats: int) -> float:
    """Packed flop rate [flop/s] of this core, best of ``max(4 * repeats, 20)`` runs of :func:`_simd_flops` (each
    ~6 ms: many short runs, so that one of them finds the core free on a busy machine)."""
    x = np.ones(1024)
    reps = 4000
    _simd_flops(x, 0.999999, 1e-7, 1)
    best = min(timed(lambda: _simd_flops(x, 0.999999, 1e-7, reps)) for _ in range(max(4 * repeats, 20)))
    return 55.0 * x.size * reps / best


def simd_loop_asm() -> dict[str, int] | None:
    """:func:`packed_counts` of :func:`_simd_flops` (how wide the vectorised loop of the packed rate is)."""
    return loop_asm_counts(_simd_flops, np.ones(64), 0.9, 0.1, 1)


def div_sqrt_ns(repeats: int) -> dict[str, float]:
    """ns per division and per square root of one point (with its add) in loops LLVM vectorises (:func:`_simd_div`,
    :func:`_simd_sqrt`; 1024 points in L1): the throughput of the packed divider, best of ``max(4 * repeats, 20)``
    interleaved rounds (each a few ms)."""
    x = np.ones(1024)
    reps = 400
    _simd_div(x, 1)
    _simd_sqrt(x, 1)
    fns = {"div": lambda: _simd_div(x, reps), "sqrt": lambda: _simd_sqrt(x, reps)}
    timed_ = best_of_interleaved(fns, max(4 * repeats, 20))
    return {k: t * 1e9 / (24 * reps * x.size) for k, (t, _) in timed_.items()}


def sincos_ns(repeats: int) -> dict[str, float]:
    """ns per (sin, cos) pair of one argument: ``runtime.vecmath.sincos`` and libm ``math.sin`` + ``math.cos``
    in a Numba loop, and ``np.sin`` + ``np.cos``.

    Keys ``vecmath``, ``libm``, ``numpy``: 10**6 arguments uniform in [-3, 3]
    (memory-streaming, one pass); ``vecmath_l1``, ``libm_l1``: 1024 arguments
    (one driver block, in L1) 1000 times.  Best of ``max(repeats, 3)``
    interleaved rounds.
    """
    rng = np.random.default_rng(0)
    x, xb = rng.uniform(-3.0, 3.0, 1_000_000), rng.uniform(-3.0, 3.0, 1024)
    s, c, sb, cb = np.empty_like(x), np.empty_like(x), np.empty_like(xb), np.empty_like(xb)
    fns = {
        "vecmath": lambda: _vec_sincos(x, s, c, 1),
        "libm": lambda: _libm_sincos(x, s, c, 1),
        "numpy": lambda: (np.sin(x, out=s), np.cos(x, out=c)),
        "vecmath_l1": lambda: _vec_sincos(xb, sb, cb, 1000),
        "libm_l1": lambda: _libm_sincos(xb, sb, cb, 1000),
    }
    timed_ = best_of_interleaved(fns, max(repeats, 3))
    per = {"vecmath": x.size, "libm": x.size, "numpy": x.size, "vecmath_l1": 1000 * xb.size, "libm_l1": 1000 * xb.size}
    return {k: t * 1e9 / per[k] for k, (t, _) in timed_.items()}


def packed_counts(asm: str) -> dict[str, int]:
    """Packed double arithmetic instructions (add, sub, mul, div, sqrt, fma) by register width, and scalar ones.

    >>> packed_counts("vmulpd %ymm1, %ymm2, %ymm3\\n vaddsd %xmm0, %xmm1, %xmm1\\n vsqrtpd %zmm4, %zmm5")
    {'zmm': 1, 'ymm': 1, 'xmm': 0, 'scalar': 1}
    """
    ops = r"v(?:add|sub|mul|div|sqrt|fmadd\w*|fmsub\w*|fnmadd\w*|fnmsub\w*)"
    out = {w: len(re.findall(rf"\b{ops}pd\s+[^\n]*%{w}", asm)) for w in ("zmm", "ymm", "xmm")}
    out["scalar"] = len(re.findall(rf"\b{ops}sd\b", asm))
    return out


def lanes(counts: dict[str, int]) -> int:
    """float64 lanes of the widest packed arithmetic in :func:`packed_counts` (1: none, scalar code)."""
    return 8 if counts["zmm"] else 4 if counts["ymm"] else 2 if counts["xmm"] else 1


def loop_asm_counts(fn: object, *args: object) -> dict[str, int] | None:
    """:func:`packed_counts` of a fresh, uncached compile of the Numba function ``fn`` (its ``py_func``) on ``args``.

    Numba cannot show the machine code of a function loaded from its cache,
    so the Python source is compiled again (not cached; the same options as
    the generated kernels).  None if that fails.
    """
    try:
        f = numba.njit(error_model="numpy", nogil=True)(fn.py_func)  # type: ignore[attr-defined]
        f(*args)
        return packed_counts(f.inspect_asm(f.signatures[0]))
    except Exception:  # any compile or inspection failure: not measured
        return None


def _cpuinfo() -> str:
    try:
        return Path("/proc/cpuinfo").read_text()
    except OSError:
        return ""


def simd_width() -> int:
    """float64 lanes of the widest SIMD the CPU reports (AVX-512: 8, AVX2: 4, else 2)."""
    flags = _cpuinfo()
    return 8 if re.search(r"\bavx512f\b", flags) else 4 if re.search(r"\bavx2\b", flags) else 2


def cpu_model() -> str:
    for line in _cpuinfo().splitlines():
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return platform.processor() or "unknown"


def versions() -> dict[str, str]:
    """Versions of Python and of every package measured (SymEngine: with or without its LLVM backend)."""
    import llvmlite
    import scipy
    import sympy

    try:
        import symengine

        se = f"{symengine.__version__} (LLVM {'yes' if getattr(symengine, 'have_llvm', False) else 'no'})"
    except ImportError:
        se = "not installed"
    return {
        "Python": platform.python_version(),
        "NumPy": np.__version__,
        "SymPy": sympy.__version__,
        "Numba": numba.__version__,
        "llvmlite": llvmlite.__version__,
        "SymEngine": se,
        "SciPy": scipy.__version__,
    }


def machine_lines(cfg: Config, load0: float) -> list[str]:
    """The machine table of docs/benchmarks.md."""
    flags = _cpuinfo()
    simd = [f for f in ("avx512f", "avx2", "fma") if re.search(rf"\b{f}\b", flags)]
    rows = [
        ("date", datetime.datetime.now().isoformat(timespec="seconds")),
        ("platform", platform.platform()),
        ("CPU", f"{cpu_model()} ({', '.join(simd) or 'no AVX'})"),
        ("cores (os.cpu_count)", str(os.cpu_count())),
        *((k, s) for k, s in versions().items()),
        ("load average at start", f"{load0:.2f}"),
        ("mode", "quick (--quick)" if cfg.quick else f"full, best of {cfg.repeats} interleaved rounds"),
    ]
    return table(("", ""), rows)
