#!/usr/bin/env python
"""Regenerate the paper's Figures 1-4 (banana-shaped seedpod shells) from the stated parameters.

    python scripts/reproduce_figures.py                 # docs/figures/fig1.png ... fig4.png
    python scripts/reproduce_figures.py --quick --quiet --out /tmp/figs

Writes ``fig1.png`` ... ``fig4.png``, one CSV per plotted curve and ``summary.json``
with the key numbers, atomically.  The figures are drawn by
:func:`goursat_sym.app.figures.render_figures` (one module per figure; their
docstrings note where the drawing departs from the paper).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from goursat_sym.app.figures import describe, render_figures
from goursat_sym.errors import PlotError


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("docs/figures"), help="output folder (default docs/figures)")
    ap.add_argument("--quick", action="store_true", help="coarse grids (for tests)")
    ap.add_argument("--quiet", action="store_true", help="no progress bars")
    ap.add_argument("--only", default=None, help="comma-separated subset, e.g. fig1,fig3 (default: all)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    try:
        written = render_figures(args.only, args.out, quick=args.quick, quiet=args.quiet)
    except PlotError as exc:
        ap.error(str(exc))
    print(describe(written, args.out, time.perf_counter() - t0))
    return 0


if __name__ == "__main__":
    sys.exit(main())
