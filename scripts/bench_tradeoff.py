#!/usr/bin/env python
"""Speed against accuracy of the energy integrators, measured in one run.

Writes docs/tradeoff.md and docs/tradeoff.png (``--out DIR``: elsewhere): goursat_sym's
adaptive Gauss-Kronrod integrator at rtol = 1e-2 ... 1e-12 beside a uniform trapezoid
grid and scipy.integrate.nquad on the same compiled density, for the folded three-arc
banana at h = 0.1 and h = 1e-4.  The measurement is
:func:`benchmarks.run_tradeoff` (scripts/benchmarks).

    python scripts/bench_tradeoff.py            # full run (~2 min)
    python scripts/bench_tradeoff.py --quick    # fewer points
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from benchmarks import run_tradeoff

DEFAULT_DIR = Path(__file__).resolve().parents[1] / "docs"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="two rtol values, two grids, one nquad tolerance")
    ap.add_argument(
        "--out",
        type=Path,
        default=DEFAULT_DIR,
        help="folder of tradeoff.md and tradeoff.png (default: docs/ of this checkout)",
    )
    a = ap.parse_args(argv)
    run_tradeoff(a.out, quick=a.quick)
    return 0


if __name__ == "__main__":
    sys.exit(main())
