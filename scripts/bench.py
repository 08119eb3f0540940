#!/usr/bin/env python
"""Side-by-side benchmark of goursat_sym against what users would otherwise write.

One run measures, on this machine and in this process (plus a few fresh
subprocesses), goursat_sym's generated Numba kernels and energy integrators
against ``sympy.lambdify`` on NumPy (with and without CSE), SymEngine's LLVM
``Lambdify``, ``scipy.integrate.nquad`` (the engine behind ``dblquad``) on
lambdified integrands and a uniform trapezoid grid, and writes
``docs/benchmarks.md`` atomically with the date, the machine and:

1. curvature kernels (K, H, k1, k2) of the banana at 1e4, 1e5, 1e6 points: ns/point, ratios,
   op count and the arithmetic limit (packed flop rate, vecmath sin/cos and divider costs, measured), with a profile;
2. energies (bending + fold) of the folded banana at rtol 1e-4, 1e-8, 1e-12 against nquad and
   the trapezoid rule: time, achieved error, ratios at equal error;
3. cold start: a new process to the first energy with no kernel cache and with a warm one;
4. scaling: time against the number of h values and against the grid size, fitted exponents;
5. peak RSS of a 1e6-point evaluation (fresh subprocess per method);
6. the targets, each measured value marked reached / not reached, with the profile of a miss;
7. start-up: each row a whole-process median (new processes, cold and warm) against its target, per
   stage, and sweeps on local processes against serial (first and second call);
8. gradients (``--only gradients``);
9. design: Fig. 4d's constant-volume, constant-opening solve with exact Jacobians against fsolve on finite
   differences (model calls, wall time, residuals);
10. fold lines evaluated once (rows screened) against the double evaluation they replaced (``--only folds``).

Every ratio is computed from numbers measured in the same run.  Every method's
results are cross-checked (tolerances are stated in the document); if any
check fails the document is still written, with the failure marked, and the
exit status is 1.  The measurements live in ``scripts/benchmarks`` (one module per
section, a package of this checkout that is not installed); this script parses the
options and calls :func:`benchmarks.run_benchmark`.

Usage
-----
::

    python scripts/bench.py                         # full run (~15 min), writes docs/benchmarks.md
    python scripts/bench.py --quick --out /tmp/b.md  # small sizes, 1 repeat, ~2 min
    python scripts/bench.py --only start            # section 7 alone (~5 min), spliced into docs/benchmarks.md
    python scripts/bench.py --only gradients        # section 8 alone (~1 min)
    python scripts/bench.py --only design           # section 9 alone, spliced likewise
    python scripts/bench.py --only folds            # section 10 alone (~1 min), spliced likewise

Options: ``--quick``, ``--out PATH`` (default: docs/benchmarks.md of this checkout),
``--repeats N`` (timed rounds, best is reported; default 5, 1 with ``--quick``),
``--seed S``, ``--cache DIR`` (the kernel cache of the in-process sections, kept; default a new
temporary one, removed), ``--only start|gradients|design|folds`` (measure that section alone and
replace it in ``--out``, keeping the rest of the file; with ``--quick``, one run per row).  Needs the ``bench`` extra
(``pip install -e .[bench]``) for SymEngine; without it (or without its LLVM backend) the SymEngine column says "n/a".
Nothing outside ``--out``, ``--cache`` and temporary directories is written, except Numba's
cache of the built-in banana kernels in ``generated/__pycache__`` if it is missing.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from benchmarks import run_benchmark, run_only
from benchmarks.suite import ONLY

DEFAULT_OUT = Path(__file__).resolve().parents[1] / "docs" / "benchmarks.md"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--quick", action="store_true", help="small sizes, 1 repeat, slow parts shrunk (~1 min)")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output markdown file")
    ap.add_argument("--repeats", type=int, default=None, help="timed rounds, best reported (default 5; quick 1)")
    ap.add_argument("--seed", type=int, default=12345)
    ap.add_argument(
        "--cache",
        type=Path,
        default=None,
        help="kernel cache of the in-process sections, kept (default: a new temporary one, removed); "
        "the cold-start rows use new empty caches either way",
    )
    ap.add_argument(
        "--only",
        choices=tuple(ONLY),
        default=None,
        help="measure only this section and splice it into --out (the rest of the file is kept)",
    )
    a = ap.parse_args(argv)
    if a.repeats is not None and a.repeats < 1:
        ap.error("--repeats must be >= 1")
    if a.only is not None:
        if a.cache is not None:
            ap.error("--cache is for the whole run; --only measures in the current GOURSAT_SYM_CACHE")
        return run_only(a.only, a.out, quick=a.quick)
    return run_benchmark(a.out, quick=a.quick, repeats=a.repeats, seed=a.seed, cache=a.cache)


if __name__ == "__main__":
    sys.exit(main())
