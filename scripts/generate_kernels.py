#!/usr/bin/env python
"""Write the built-in surfaces' Numba kernels into generated/ (or check them).

    python scripts/generate_kernels.py            # regenerate generated/*.py
    python scripts/generate_kernels.py --check    # exit 1 if generated/ is stale

User surfaces do not need this: their modules are generated on first use in
the cache directory ($GOURSAT_SYM_CACHE or ~/.cache/goursat_sym).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _installed_python() -> str | None:
    """The checkout's virtual environment (``.venv``, then CI's ``.venv-ci``) when it is not this interpreter."""
    for name in (".venv", ".venv-ci"):
        python = ROOT / name / "bin" / "python"
        if python.is_file() and Path(sys.prefix).resolve() != (ROOT / name).resolve():
            return str(python)
    return None


try:
    from goursat_sym.model.families import generate_builtins
except ModuleNotFoundError as exc:  # run by an interpreter without the package (or its dependencies)
    python = _installed_python()
    if python is not None:
        os.execv(python, [python, __file__, *sys.argv[1:]])
    sys.exit(
        f"generate_kernels: expected goursat_sym and its dependencies importable by {sys.executable}, got "
        f"ModuleNotFoundError: {exc}. Install the checkout first (the README's first command, "
        "`pip install -e .`, in a virtual environment such as .venv), then run the script with its python."
    )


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
