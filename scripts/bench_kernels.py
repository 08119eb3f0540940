#!/usr/bin/env python
"""Benchmark the generated Numba curvature kernel of the banana surface.

K, H, k1, k2 on piece 0 of ``banana_surface(1.0, 0.7752, 0.5, 1.0, 10.0, 10.0, 0.94)``
by the generated kernel, ``sympy.lambdify`` (CSE) and SymEngine's LLVM ``Lambdify``,
cross-checked against an independent derivation; plus code generation, cold compile
and warm load times.  Prints the report; exit status 1 if the methods disagree.
The measurement is :func:`benchmarks.run_kernel_report` (scripts/benchmarks).

Usage::

    python scripts/bench_kernels.py            # N = 1_000_000
    python scripts/bench_kernels.py --quick    # N = 10_000
"""

from __future__ import annotations

import argparse
import sys

from benchmarks import run_kernel_report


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
    a = ap.parse_args(argv)
    n = 10_000 if a.quick else a.n
    if n < 1 or a.repeats < 1:
        ap.error("--n and --repeats must be >= 1")
    return run_kernel_report(n, a.repeats, a.seed)


if __name__ == "__main__":
    sys.exit(main())
