#!/usr/bin/env python
"""Write the built-in surfaces' Numba kernels into generated/ (or check them).

    python scripts/generate_kernels.py            # regenerate generated/*.py
    python scripts/generate_kernels.py --check    # exit 1 if generated/ is stale

User surfaces do not need this: their modules are generated on first use in
the cache directory ($GOURSAT_SYM_CACHE or ~/.cache/goursat_sym).
"""

from __future__ import annotations

import argparse
import sys
import time

from goursat_sym.model.families import generate_builtins


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true", help="compare only; exit 1 when a file differs")
    ap.add_argument("--out", default=None, help="target directory (default: the repository's generated/)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    status = generate_builtins(args.out, check=args.check)
    bad = {p: s for p, s in status.items() if s not in ("ok", "written")}
    for path, s in status.items():
        print(f"{s:8s} {path}")
    print(f"({time.perf_counter() - t0:.1f} s)")
    if bad:
        for path, s in bad.items():
            print(f"error: {path} is {s}; run `python scripts/generate_kernels.py` to update it.", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
