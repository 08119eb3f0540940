"""The machine: its scalar flop rate, the cost of a libm sin/cos, SIMD width, CPU and package versions.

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

from .common import Config, best_of_interleaved, table, timed

__all__ = ["flop_rate", "per_call_ns", "svml_on", "simd_width", "cpu_model", "versions", "machine_lines"]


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


def per_call_ns(repeats: int) -> dict[str, float]:
    """ns per element of scalar libm sin / cos from Numba, and of NumPy's np.sin / np.cos ufuncs."""
    x = np.random.default_rng(0).uniform(-3.0, 3.0, 1_000_000)
    out = np.empty_like(x)
    fns = {"numba_sin": lambda: _sin_loop(x, out), "numba_cos": lambda: _cos_loop(x, out),
           "numpy_sin": lambda: np.sin(x, out=out), "numpy_cos": lambda: np.cos(x, out=out)}
    timed_ = best_of_interleaved(fns, max(repeats, 3))
    return {k: t * 1e9 / x.size for k, (t, _) in timed_.items()}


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
    return {"Python": platform.python_version(), "NumPy": np.__version__, "SymPy": sympy.__version__,
            "Numba": numba.__version__, "llvmlite": llvmlite.__version__, "SymEngine": se, "SciPy": scipy.__version__}


def machine_lines(cfg: Config, load0: float) -> list[str]:
    """The machine table of docs/benchmarks.md."""
    flags = _cpuinfo()
    simd = [f for f in ("avx512f", "avx2", "fma") if re.search(rf"\b{f}\b", flags)]
    rows = [("date", datetime.datetime.now().isoformat(timespec="seconds")),
            ("platform", platform.platform()),
            ("CPU", f"{cpu_model()} ({', '.join(simd) or 'no AVX'})"),
            ("cores (os.cpu_count)", str(os.cpu_count())),
            *((k, s) for k, s in versions().items()),
            ("load average at start", f"{load0:.2f}"),
            ("mode", "quick (--quick)" if cfg.quick else f"full, best of {cfg.repeats} interleaved rounds")]
    return table(("", ""), rows)
