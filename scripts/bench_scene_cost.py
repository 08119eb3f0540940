#!/usr/bin/env python
"""What a scene costs to model: a shape-only scene beside a full one (same surface).

    python scripts/bench_scene_cost.py                        # shape_only vs quickstart
    python scripts/bench_scene_cost.py --scenes shape_only fig3.toml --repeat 3

Generation (derive, CSE + print, write), cold compile and warm load of each scene's
kernels in fresh subprocesses with a fresh ``GOURSAT_SYM_CACHE``, then module and
Numba cache sizes (user-surface scenes only).  The measurement is
:func:`benchmarks.run_scene_cost` (scripts/benchmarks).
"""

from __future__ import annotations

import argparse
import sys

from benchmarks import run_scene_cost


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument(
        "--scenes",
        nargs="+",
        default=["shape_only", "quickstart"],
        help="built-in scene names or .toml paths (user surfaces)",
    )
    ap.add_argument("--repeat", type=int, default=1, help="fresh caches per scene; medians are printed")
    ap.add_argument("--json", action="store_true", help="print the raw measurements as JSON")
    a = ap.parse_args(argv)
    try:
        run_scene_cost(tuple(a.scenes), a.repeat, as_json=a.json)
    except ValueError as exc:
        ap.error(str(exc))
    return 0


if __name__ == "__main__":
    sys.exit(main())
