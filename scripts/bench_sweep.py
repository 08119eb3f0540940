#!/usr/bin/env python
"""Wall time of goursat_sym.app.sweep on 1 and 2 workers: local processes and a Dask LocalCluster.

The Fig. 4 banana family, 40 points (8 shells), total energy at rtol 1e-8; then the
kept pool on 480 points (48 shells) against serial, interleaved rounds, with the ideal
(serial / 2) and the CPU each side got; every parallel table is checked bit for bit
against the serial one.  The measurement is :func:`benchmarks.run_sweep_bench`
(scripts/benchmarks).

    python scripts/bench_sweep.py                 # ~2 min
    python scripts/bench_sweep.py --no-dask --kept-rounds 9
    python scripts/bench_sweep.py --rtol 1e-10    # heavier points
"""

from __future__ import annotations

import argparse
import sys

from benchmarks import run_sweep_bench


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument("--quantity", default="total")
    ap.add_argument("--rtol", type=float, default=1e-8)
    ap.add_argument("--repeat", type=int, default=2, help="best of N timed runs")
    ap.add_argument("--no-dask", action="store_true")
    ap.add_argument(
        "--kept-rounds", type=int, default=5, help="interleaved rounds of the 480-point kept-pool run (0: skip it)"
    )
    a = ap.parse_args(argv)
    run_sweep_bench(a.quantity, a.rtol, a.repeat, dask=not a.no_dask, kept_rounds=a.kept_rounds)
    return 0


if __name__ == "__main__":
    sys.exit(main())
