"""``goursat-sym bench``: a short kernel and energy benchmark on the benchmarked banana.

The full comparisons against peers are scripts outside the package (``python scripts/bench.py``,
``scripts/bench_kernels.py``, ``scripts/bench_tradeoff.py``); they measure the same surface,
:data:`SURFACE_ARGS`.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from ..model.families import banana_surface

__all__ = ["SURFACE_ARGS", "quick_benchmark"]

#: R1, alpha1, alpha2, b, c, d, v0 of the benchmarked banana (three arcs).
SURFACE_ARGS = (1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94)


def _timed(fn: Callable[[], object]) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


def quick_benchmark(n: int) -> list[str]:
    """The lines of ``goursat-sym bench``: the curvature kernel on ``n`` points of one arc, one bending energy."""
    s = banana_surface(*SURFACE_ARGS)
    rng = np.random.default_rng(0)
    u = rng.uniform(0.0, s.junctions[0], n)
    v = rng.uniform(*s.compiled.v_range, n)
    args = (u, v, np.full(n, 0.3), np.ones(n))
    pid = np.zeros(n, dtype=np.int64)
    s.kernels("curvature", s.param_values, *args, pid=pid)  # compile / load
    best = min(_timed(lambda: s.kernels("curvature", s.param_values, *args, pid=pid)) for _ in range(5))
    t = _timed(lambda: s.bending_energy(0.1, rtol=1e-8))
    return [
        f"curvature kernel (K, H, k1, k2), {n} points of one banana arc: {best / n * 1e9:.1f} ns/point",
        f"bending energy, three-arc banana, rtol 1e-8: {t * 1e3:.1f} ms per h value",
        "full comparisons against peers: python scripts/bench_kernels.py, python scripts/bench_tradeoff.py",
    ]
